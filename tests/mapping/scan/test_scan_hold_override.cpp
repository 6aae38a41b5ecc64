// A scan on the simulator while the operator presses feed hold and cycle start, or turns
// the feed and rapid overrides: the scan comes through with one sample per point, and the
// samples are those of an undisturbed scan (within the load cells' noise); only the time
// the scan took changes.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using namespace std::chrono_literals;
using testing::edit;
using testing::expect_one_sample_per_point;
using testing::read_fixture;
using testing::ScanHarness;

struct Scan {
  ScanResult result;
  std::map<storage::GridIndex, storage::SampleRecord> samples;
  std::vector<storage::EventRecord> events;
  std::vector<bool> paused;  // ScanProgress::paused of every progress report

  // The messages of events of `kind`.
  std::vector<std::string> said(const std::string& kind) const {
    std::vector<std::string> m;
    for (const auto& e : events)
      if (e.kind == kind) m.push_back(e.message);
    return m;
  }
};

void collect(ScanHarness& h, Scan& s) {
  const auto samples = h.samples();
  expect_one_sample_per_point(samples, h.plan());
  for (const auto& r : samples) s.samples[{r.ix, r.iy}] = r;
  s.events = h.repo().list_events(h.scan_id());
}

// The one-ball scan measured by the threshold method: its indentation, settling and readings
// are the moments a hold is placed at below, and a point measured again after a hold reads the
// same value (a curve measured again reads other noise, and fits to a slightly other number).
std::string threshold_config() {
  return edit(read_fixture("test_one_ball.toml"), "contact_threshold_g = 3",
              "contact_threshold_g = 3\nmethod = \"threshold\"");
}

Scan scan_with(const devices::sim::GrblFaults& stage_faults, const std::string& config = threshold_config()) {
  ScanHarness h(config);
  h.sim().set_faults(devices::sim::kStage, stage_faults);
  Scan s;
  s.result = h.run(std::atomic<bool>{false}, [&](const ScanProgress& p) { s.paused.push_back(p.paused); });
  EXPECT_EQ(s.result.end, ScanEnd::kComplete);
  collect(h, s);
  return s;
}

// A settling long enough (3 s) that a hold pressed 2.5 s after the lateral move to a point
// lands in it: after the move, the search and the indentation, before the readings.
std::string long_settle_config() { return edit(threshold_config(), "settle_s = 0.1", "settle_s = 3"); }

// The operator presses feed hold `delay` after the lateral move to grid point (2, 2)
// (stage X 75, Y 22.5; its first line there) and cycle start `release` later (0: never).
devices::sim::GrblFaults hold_at_point_2_2(std::chrono::milliseconds delay,
                                           std::chrono::milliseconds release) {
  devices::sim::GrblFaults f;
  f.hold_match = devices::sim::LinePattern("X75\\.000 Y22\\.500");
  f.hold_delay = delay;
  f.hold_release = release;
  return f;
}

const Scan& undisturbed() {
  static const Scan s = scan_with({});
  return s;
}

// Same points, same flags, and values within the noise of the readings: the load cells'
// noise depends on when a reading is taken, so a scan that ran at another pace reads other
// noise, and the contact found by the 0.05 mm search steps moves by up to about two steps
// (0.10 mm seen over seeds 1-6 of this world, with and without load-cell latency), which moves
// the stiffness at 0.5 mm depth by up to ~30 %. Their mean stays put.
void expect_same_samples(const Scan& a, const Scan& b) {
  ASSERT_EQ(a.samples.size(), b.samples.size());
  double sum_a = 0.0;
  double sum_b = 0.0;
  for (const auto& [index, x] : a.samples) {
    const auto it = b.samples.find(index);
    ASSERT_NE(it, b.samples.end());
    const auto& y = it->second;
    const std::string where = "(" + std::to_string(index.ix) + ", " + std::to_string(index.iy) + ")";
    EXPECT_EQ(x.flags, y.flags) << where;
    EXPECT_NEAR(x.contact_z_mm, y.contact_z_mm, 0.11) << where;
    EXPECT_NEAR(x.stiffness_n_per_mm, y.stiffness_n_per_mm, 0.3 * std::abs(x.stiffness_n_per_mm)) << where;
    sum_a += x.stiffness_n_per_mm;
    sum_b += y.stiffness_n_per_mm;
  }
  EXPECT_NEAR(sum_b / sum_a, 1.0, 0.04);
}

TEST(ScanOverrides, FeedAt50And150PercentChangeTheDurationNotTheSamples) {
  const Scan& base = undisturbed();
  devices::sim::GrblFaults slow;
  slow.feed_override = 50;
  const Scan half = scan_with(slow);
  expect_same_samples(base, half);
  EXPECT_GT(half.result.physical_duration_s,
            base.result.physical_duration_s + 5.0);  // settles and readings do not slow down

  devices::sim::GrblFaults fast;
  fast.feed_override = 150;
  fast.rapid_override = 50;
  const Scan quick = scan_with(fast);
  expect_same_samples(base, quick);
  EXPECT_NE(quick.result.physical_duration_s, base.result.physical_duration_s);
}

TEST(ScanHold, AHoldMidScanPausesItAndCycleStartContinuesIt) {
  const Scan& base = undisturbed();
  for (const auto delay : {0ms, 40ms, 400ms}) {  // at a move's start, during it, while reading
    devices::sim::GrblFaults hold;
    hold.hold_match = devices::sim::LinePattern("G1");
    hold.hold_count = 100;  // some way into the scan
    hold.hold_delay = delay;
    hold.hold_release = 20s;
    const Scan held = scan_with(hold);
    expect_same_samples(base, held);
    EXPECT_GT(held.result.physical_duration_s, base.result.physical_duration_s + 19.0)
        << "the hold lasted 20 s";
    // The held probe is the one that took 20 s longer; its value is its undisturbed one.
    const auto longest =
        std::max_element(held.samples.begin(), held.samples.end(), [](const auto& a, const auto& b) {
          return a.second.finished_s - a.second.started_s < b.second.finished_s - b.second.started_s;
        });
    EXPECT_GT(longest->second.finished_s - longest->second.started_s, 20.0);
  }
}

TEST(ScanHold, AHoldDuringTheSettlingIsSaidAndThePointMeasuredAgain) {
  const Scan base = scan_with({}, long_settle_config());
  const Scan held = scan_with(hold_at_point_2_2(2500ms, 20000ms), long_settle_config());
  expect_same_samples(base, held);
  EXPECT_EQ(held.said("hold"),
            (std::vector<std::string>{
                "paused (feed hold)", "resumed after a hold of 20.0 s",
                "point (2, 2) measured again: a feed hold came during its indentation or readings"}));
  // The progress line was told of the hold and of its end.
  ASSERT_GE(std::count(held.paused.begin(), held.paused.end(), true), 1);
  EXPECT_FALSE(held.paused.back());
  EXPECT_TRUE(base.said("hold").empty());
  EXPECT_GT(held.result.physical_duration_s, base.result.physical_duration_s + 20.0)
      << "the hold, and the point measured again";
}

TEST(ScanHold, AHoldDuringTheLateralMoveIsSaidButMeasuresNothingAgain) {
  const Scan held = scan_with(hold_at_point_2_2(0ms, 20000ms), long_settle_config());
  EXPECT_EQ(held.said("hold"),
            (std::vector<std::string>{"paused (feed hold)", "resumed after a hold of 20.0 s"}));
}

TEST(ScanHold, AHoldLongerThanMaxHoldEndsTheScanInterruptedAndAResumeCompletesIt) {
  const std::string config =
      edit(long_settle_config(), "strategy = \"raster\"", "strategy = \"raster\"\nmax_hold_s = 10");
  ScanHarness h(config);
  h.sim().set_faults(devices::sim::kStage, hold_at_point_2_2(2500ms, 20000ms));
  const ScanResult first = h.run();
  EXPECT_EQ(first.end, ScanEnd::kInterrupted);
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  EXPECT_LT(h.stage_z_mm(), 23.0) << "retracted";
  const auto events = h.repo().list_events(h.scan_id());
  bool said = false;
  for (const auto& e : events)
    said = said || e.message.find("longer than scan.max_hold_s = 10 s") != std::string::npos;
  EXPECT_TRUE(said);
  EXPECT_LT(static_cast<std::size_t>(first.total_samples), h.plan().points.size());
  for (const auto& s : h.samples()) EXPECT_FALSE(s.ix == 2 && s.iy == 2) << "the held point is not stored";

  h.sim().set_faults(devices::sim::kStage, {});
  const ScanResult resumed = h.run();
  EXPECT_EQ(resumed.end, ScanEnd::kComplete);
  EXPECT_EQ(h.status(), storage::ScanStatus::kComplete);
  expect_one_sample_per_point(h.samples(), h.plan());
}

TEST(ScanHold, AStopDuringAHoldRetractsWithoutLosingThePositionAndAResumeCompletesIt) {
  ScanHarness h(long_settle_config());
  h.sim().set_faults(devices::sim::kStage, hold_at_point_2_2(2500ms, 0ms));  // never released
  std::atomic<bool> stop{false};
  const ScanResult first = h.run(stop, [&](const ScanProgress& p) {
    if (p.paused) stop = true;  // Ctrl-C while the scan says it is paused
  });
  EXPECT_EQ(first.end, ScanEnd::kInterrupted) << (first.error ? first.error->describe() : "");
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  const auto st = h.world().status(devices::sim::Unit::kStage);
  EXPECT_EQ(st.state, devices::sim::StageState::kIdle) << "the held move was cancelled";
  EXPECT_FALSE(st.position_lost);
  EXPECT_LT(h.stage_z_mm(), 23.0) << "retracted";
  for (const auto& s : h.samples()) EXPECT_FALSE(s.ix == 2 && s.iy == 2) << "the held point is not stored";

  h.sim().set_faults(devices::sim::kStage, {});
  const ScanResult resumed = h.run();
  EXPECT_EQ(resumed.end, ScanEnd::kComplete);
  expect_one_sample_per_point(h.samples(), h.plan());
}

}  // namespace
}  // namespace palp::scan
