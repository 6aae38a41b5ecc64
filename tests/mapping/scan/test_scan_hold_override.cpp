// A scan on the simulator while the operator presses feed hold and cycle start, or turns
// the feed and rapid overrides: the scan comes through with one sample per point, and the
// samples are those of an undisturbed scan (within the load cells' noise); only the time
// the scan took changes.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "test_scan_session_support.hpp"

namespace palp::mapping {
namespace {

using namespace std::chrono_literals;
using testing::expect_one_sample_per_point;
using testing::read_fixture;
using testing::ScanHarness;

struct Scan {
  ScanResult result;
  std::map<storage::GridIndex, storage::SampleRecord> samples;
};

Scan scan_with(const devices::sim::GrblFaults& stage_faults) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  h.sim().set_faults(devices::sim::kStage, stage_faults);
  Scan s;
  s.result = h.run();
  EXPECT_EQ(s.result.end, ScanEnd::kComplete);
  const auto samples = h.samples();
  expect_one_sample_per_point(samples, h.plan());
  for (const auto& r : samples) s.samples[{r.ix, r.iy}] = r;
  return s;
}

const Scan& undisturbed() {
  static const Scan s = scan_with({});
  return s;
}

// Same points, same flags, and values within the noise of the readings: the load cells'
// noise depends on when a reading is taken, so a scan that ran at another pace reads other
// noise, and the contact found by the 0.05 mm search steps moves by up to about a step
// (which moves the stiffness at 0.5 mm depth by up to ~20 %). Their mean stays put.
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
    EXPECT_NEAR(x.contact_z_mm, y.contact_z_mm, 0.075) << where;
    EXPECT_NEAR(x.stiffness_n_per_mm, y.stiffness_n_per_mm, 0.2 * std::abs(x.stiffness_n_per_mm)) << where;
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

}  // namespace
}  // namespace palp::mapping
