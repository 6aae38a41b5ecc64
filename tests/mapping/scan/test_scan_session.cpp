// ScanSession on the in-process simulator with a real scan database: one committed sample
// per grid point, stiffness over the ball, tare policies, the safety policy, stop and
// resume, an injected disconnect.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::expect_one_sample_per_point;
using testing::read_fixture;
using testing::ScanHarness;
namespace flags = storage::sample_flags;

Eigen::Vector2d smallest_ball_xy(devices::sim::World& world) {
  const auto balls = world.inclusion_stage_xy_mm();
  return *std::max_element(balls.begin(), balls.end(),
                           [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() < b.x(); });
}

std::string with_tare(const std::string& policy) {
  return edit(read_fixture("test_one_ball.toml"), "policy = \"every_row\"", "policy = \"" + policy + "\"");
}

TEST(ScanSession, OneCommittedSamplePerGridPoint) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  int callbacks = 0;
  const std::atomic<bool> stop{false};
  const ScanResult r = h.run(stop, [&](const ScanProgress& p) {
    ++callbacks;
    // Committed before the next probe: the database already holds this sample.
    EXPECT_EQ(h.repo().count_samples(h.scan_id()), p.done);
    EXPECT_EQ(p.planned, 24);
  });
  EXPECT_EQ(r.end, ScanEnd::kComplete);
  EXPECT_EQ(r.probed_this_run, 24);
  EXPECT_EQ(r.total_samples, 24);
  EXPECT_EQ(callbacks, 24);
  EXPECT_GT(r.physical_duration_s, 24 * 0.5) << "simulated time passes even on an instant clock";
  EXPECT_EQ(h.status(), storage::ScanStatus::kComplete);
  const auto samples = h.samples();
  expect_one_sample_per_point(samples, h.plan());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    EXPECT_EQ(s.probe_order, static_cast<std::int64_t>(i));
    EXPECT_EQ(s.ix, h.plan().points[i].ix) << "serpentine order";
    EXPECT_EQ(s.iy, h.plan().points[i].iy);
    EXPECT_DOUBLE_EQ(s.x_mm, h.plan().points[i].x_mm);
    EXPECT_EQ(s.flags, 0u);
    EXPECT_TRUE(std::isfinite(s.stiffness_n_per_mm));
    EXPECT_EQ(s.strategy, "raster");
    EXPECT_LE(s.started_s, s.finished_s);
  }
  // Retracted at the end: the tip is off the sample.
  EXPECT_FALSE(h.world().contact().contact.in_contact);
}

TEST(ScanSession, StiffnessOverTheInclusionIsClearlyAboveTheBackground) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  ASSERT_EQ(h.run().end, ScanEnd::kComplete);
  const Eigen::Vector2d ball = smallest_ball_xy(h.world());
  const double radius_mm = 6.34 / 2;
  double over_min = 1e9;
  double background_max = 0.0;
  int n_over = 0;
  int n_background = 0;
  for (const auto& s : h.samples()) {
    const double rho = (Eigen::Vector2d(s.x_mm, s.y_mm) - ball).norm();
    if (rho < 1.5) {
      over_min = std::min(over_min, s.stiffness_n_per_mm);
      ++n_over;
    } else if (rho > radius_mm + 2.0) {
      background_max = std::max(background_max, s.stiffness_n_per_mm);
      ++n_background;
    }
  }
  ASSERT_GE(n_over, 1);
  ASSERT_GE(n_background, 4);
  EXPECT_GT(over_min, 2.0 * background_max)
      << "over " << over_min << " N/mm, background up to " << background_max;
}

TEST(ScanSession, TiltedSurfaceIsFollowedAcrossTheGrid) {
  // The search's contact (the threshold method), against the threshold crossing's height.
  const std::string text = edit(::palp::testing::with_threshold_method(read_fixture("test_one_ball.toml")),
                                "poisson_ratio = 0.5", "poisson_ratio = 0.5\ntilt_x_deg = 6\ntilt_y_deg = 4");
  ScanHarness h(text);
  ASSERT_EQ(h.run().end, ScanEnd::kComplete);
  const Eigen::Vector2d ball = smallest_ball_xy(h.world());
  int checked = 0;
  for (const auto& s : h.samples()) {
    ASSERT_EQ(s.flags, 0u);
    const Eigen::Vector2d xy(s.x_mm, s.y_mm);
    if ((xy - ball).norm() < 5.0) continue;  // the ball's thin layer bends the force curve
    EXPECT_NEAR(s.contact_z_mm,
                testing::expected_contact_z_mm(h.world(), xy, h.config().probe.contact_threshold_g), 0.1)
        << "at (" << s.x_mm << ", " << s.y_mm << ")";
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

// How many different tare baselines the stored samples carry.
int distinct_tares(const std::vector<storage::SampleRecord>& samples) {
  std::set<std::array<double, 3>> seen;
  for (const auto& s : samples) {
    if (!std::isnan(s.tau_before_g[0])) seen.insert(s.tau_before_g);
  }
  return static_cast<int>(seen.size());
}

TEST(ScanSession, TarePoliciesTareAsPlanned) {
  for (const char* policy : {"every_point", "every_row", "once"}) {
    SCOPED_TRACE(policy);
    ScanHarness h(with_tare(policy));
    ASSERT_EQ(h.run().end, ScanEnd::kComplete);
    const auto samples = h.samples();
    ASSERT_EQ(samples.size(), 24u);
    // Each tare averages fresh noisy readings, so each gives a different baseline.
    EXPECT_EQ(distinct_tares(samples), h.plan().tares);
    for (const auto& s : samples) EXPECT_FALSE(std::isnan(s.tau_before_g[0]));
  }
  EXPECT_EQ(tare_count(TarePolicy::kEveryPoint, 6, 4), 24);
  EXPECT_EQ(tare_count(TarePolicy::kEveryRow, 6, 4), 4);
  EXPECT_EQ(tare_count(TarePolicy::kOnce, 6, 4), 1);
}

TEST(ScanSession, EveryRowTaresAtTheFirstPointOfEachRow) {
  ScanHarness h(with_tare("every_row"));
  ASSERT_EQ(h.run().end, ScanEnd::kComplete);
  std::map<int, std::set<std::array<double, 3>>> per_row;
  for (const auto& s : h.samples()) per_row[s.iy].insert(s.tau_before_g);
  ASSERT_EQ(per_row.size(), 4u);
  for (const auto& [iy, baselines] : per_row) EXPECT_EQ(baselines.size(), 1u) << "row " << iy;
}

TEST(ScanSession, NeverTarePolicyStoresNoBaseline) {
  ScanHarness h(with_tare("never"));
  ASSERT_EQ(h.run().end, ScanEnd::kComplete);
  const auto samples = h.samples();
  ASSERT_EQ(samples.size(), 24u);
  EXPECT_EQ(distinct_tares(samples), 0);
  for (const auto& s : samples) EXPECT_TRUE(std::isnan(s.tau_before_g[0]));
}

TEST(ScanSession, SafetyLimitSkipFlagsTheBallAndGoesOn) {
  // Above the first point's 25 g: its stroke follows a threshold search and so ends 1.05 mm past
  // the contact (the pre-indent deeper than a stroke around a neighbour's contact).
  ScanHarness h(
      edit(read_fixture("test_one_ball.toml"), "safety_force_limit_g = 400", "safety_force_limit_g = 30"));
  const ScanResult r = h.run();
  EXPECT_EQ(r.end, ScanEnd::kComplete);
  EXPECT_EQ(h.status(), storage::ScanStatus::kComplete);
  const auto samples = h.samples();
  expect_one_sample_per_point(samples, h.plan());
  const Eigen::Vector2d ball = smallest_ball_xy(h.world());
  int flagged = 0;
  for (const auto& s : samples) {
    const double rho = (Eigen::Vector2d(s.x_mm, s.y_mm) - ball).norm();
    if (s.flags & flags::kSafetyLimit) {
      ++flagged;
      EXPECT_TRUE(std::isnan(s.stiffness_n_per_mm));
      EXPECT_LT(rho, 4.0) << "only points near the ball push back that hard";
    }
    if (rho < 1.0) {
      EXPECT_NE(s.flags & flags::kSafetyLimit, 0u) << "the point over the ball must be flagged";
    }
  }
  EXPECT_GE(flagged, 1);
  EXPECT_LT(flagged, 24);
  const auto events = h.repo().list_events(h.scan_id());
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const auto& e) { return e.kind == "flagged"; }));
}

TEST(ScanSession, SafetyLimitAbortEndsTheScanFailed) {
  // The policy, on the threshold method (whose flagged sample keeps the crossing's height; the
  // curve's refusals are in test_probe_curve_refusals.cpp).
  std::string text = edit(::palp::testing::with_threshold_method(read_fixture("test_one_ball.toml")),
                          "safety_force_limit_g = 400", "safety_force_limit_g = 25");
  text = edit(text, "on_safety_limit = \"skip\"", "on_safety_limit = \"abort\"");
  ScanHarness h(text);
  const ScanResult r = h.run();
  EXPECT_EQ(r.end, ScanEnd::kSafetyAbort);
  EXPECT_EQ(h.status(), storage::ScanStatus::kFailed);
  const auto samples = h.samples();
  ASSERT_FALSE(samples.empty());
  EXPECT_LT(samples.size(), 24u);
  EXPECT_NE(samples.back().flags & flags::kSafetyLimit, 0u)
      << "the last sample is the one that hit the limit";
  for (std::size_t i = 0; i + 1 < samples.size(); ++i) EXPECT_EQ(samples[i].flags, 0u);
  EXPECT_LT(h.stage_z_mm(), samples.back().contact_z_mm) << "retracted";
  EXPECT_FALSE(h.world().contact().contact.in_contact);
}

TEST(ScanSession, StopInterruptsAndResumeCompletesWithoutDuplicates) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  std::atomic<bool> stop{false};
  const ScanResult first = h.run(stop, [&](const ScanProgress& p) {
    if (p.done == 9) stop.store(true);
  });
  EXPECT_EQ(first.end, ScanEnd::kInterrupted);
  EXPECT_FALSE(first.error.has_value());
  EXPECT_EQ(first.total_samples, 9);
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  EXPECT_FALSE(h.world().contact().contact.in_contact) << "retracted after the stop";
  const auto before = h.samples();
  ASSERT_EQ(before.size(), 9u);

  h.open();  // a new process: a fresh simulator and rig
  std::set<storage::GridIndex> probed_again;
  const std::atomic<bool> no_stop{false};
  const ScanResult second = h.run(no_stop, [&](const ScanProgress& p) { EXPECT_GT(p.done, 9); });
  EXPECT_EQ(second.end, ScanEnd::kComplete);
  EXPECT_EQ(second.probed_this_run, 15);
  EXPECT_EQ(second.total_samples, 24);
  EXPECT_EQ(h.status(), storage::ScanStatus::kComplete);
  const auto after = h.samples();
  expect_one_sample_per_point(after, h.plan());
  // The same rows, probed once: each keeps its curve's contact, and with the scan complete its
  // numbers are read at the surface through all 24 contacts (stiffness_surface.hpp); a stopped
  // scan's are read at their own contacts.
  for (std::size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(after[i].id, before[i].id);
    EXPECT_DOUBLE_EQ(after[i].contact_z_mm, before[i].contact_z_mm);
    EXPECT_TRUE(std::isnan(before[i].surface_z_mm));
    EXPECT_TRUE(std::isfinite(after[i].surface_z_mm));
  }
  for (std::size_t i = 0; i < after.size(); ++i)
    EXPECT_EQ(after[i].probe_order, static_cast<std::int64_t>(i));
  const auto events = h.repo().list_events(h.scan_id());
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const auto& e) { return e.kind == "resume"; }));
}

// On a slope a probe strokes along the normal of the contacts fitted around it (contact_slope.hpp),
// and a resumed scan's first probes have the stored ones: without them its first five strokes
// went vertically and their contacts came out 0.029 mm high on average, as a scan's very first
// do (with them 0.001 mm).
TEST(ScanSession, AResumedScanOnASlopeStrokesAlongItFromItsFirstProbe) {
  ScanHarness h(testing::small_uniform_phantom(200.0, 25.0, 5.0));
  std::atomic<bool> stop{false};
  const ScanResult first = h.run(stop, [&](const ScanProgress& p) {
    if (p.done == 22) stop.store(true);
  });
  ASSERT_EQ(first.end, ScanEnd::kInterrupted);
  h.open();
  const std::atomic<bool> no_stop{false};
  ASSERT_EQ(h.run(no_stop).end, ScanEnd::kComplete);
  const auto samples = h.samples();
  ASSERT_EQ(samples.size(), 45u);
  double mean_mm = 0.0;
  int n = 0;
  for (const auto& s : samples) {
    if (s.probe_order < 22 || s.probe_order >= 27) continue;  // the resumed run's first five
    ASSERT_EQ(s.flags, 0u);
    mean_mm += s.contact_z_mm - h.world().contact_stage_z_mm({s.x_mm, s.y_mm});
    ++n;
  }
  ASSERT_EQ(n, 5);
  mean_mm /= n;
  std::printf("the resumed run's first five contacts: %+.4f mm from the true surface on average\n", mean_mm);
  EXPECT_NEAR(mean_mm, 0.0, 0.02);
}

TEST(ScanSession, ResumingACompleteScanProbesNothing) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  ASSERT_EQ(h.run().end, ScanEnd::kComplete);
  const ScanResult again = h.run();
  EXPECT_EQ(again.end, ScanEnd::kComplete);
  EXPECT_EQ(again.probed_this_run, 0);
  EXPECT_EQ(h.samples().size(), 24u);
}

TEST(ScanSession, StageDisconnectInterruptsWithADeviceErrorThenResumes) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  devices::sim::GrblFaults drop;
  drop.drop_after_lines = 150;  // some way into the scan (a curve point is 5 or 6 lines)
  h.sim().set_faults(devices::sim::kStage, drop);
  const ScanResult first = h.run();
  ASSERT_EQ(first.end, ScanEnd::kDeviceFailure);
  ASSERT_TRUE(first.error.has_value());
  EXPECT_EQ(first.error->device, "stage") << first.error->describe();
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  const auto before = h.samples();
  EXPECT_GT(before.size(), 0u);
  EXPECT_LT(before.size(), 24u);
  const auto events = h.repo().list_events(h.scan_id());
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const auto& e) {
    return e.kind == "device" && e.level == storage::EventLevel::kError;
  }));

  h.open();  // reconnect (the new simulator has no fault)
  const ScanResult second = h.run();
  EXPECT_EQ(second.end, ScanEnd::kComplete);
  EXPECT_EQ(second.probed_this_run, 24 - static_cast<int>(before.size()));
  expect_one_sample_per_point(h.samples(), h.plan());
  EXPECT_EQ(h.status(), storage::ScanStatus::kComplete);
}

TEST(ScanSession, LoadCellDisconnectInterruptsWithADeviceError) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  devices::sim::LoadCellFaults drop;
  drop.drop_after_lines = 600;
  h.sim().set_load_cell_faults(drop);
  const ScanResult first = h.run();
  ASSERT_EQ(first.end, ScanEnd::kDeviceFailure);
  ASSERT_TRUE(first.error.has_value());
  EXPECT_EQ(first.error->device, "loadcells") << first.error->describe();
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
  EXPECT_LT(h.samples().size(), 24u);
  // The stage still answers: the session retracted it.
  EXPECT_FALSE(h.world().contact().contact.in_contact);
}

}  // namespace
}  // namespace palp::scan
