// The continuous procedure on the in-process simulator, run as a continuous scan through the
// product's path (the scan harness): the paper phantom's map from sliding lines, scored against
// the balls, and its rig time against the raster's.

#include <atomic>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "expect_throws_message.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/compare/compare.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/maps/adaptive_map.hpp"
#include "palp/mapping/scan/maps/continuous_map.hpp"
#include "palp/mapping/scan/session/continuous_scan.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::read_fixture;
using testing::ScanHarness;

// The fixture's config as a continuous scan.
std::string as_continuous(const std::string& text) {
  for (const char* from : {"strategy = \"raster\"", "strategy = \"adaptive\""}) {
    if (text.find(from) != std::string::npos) return testing::edit(text, from, "strategy = \"continuous\"");
  }
  throw std::runtime_error("fixture without a strategy");
}

// What the scan's stored lines say.
struct StoredLines {
  std::vector<storage::LineRecord> lines;
  int tripped = 0;  // flagged safety_limit
};
StoredLines stored_lines(ScanHarness& h) {
  StoredLines out{h.repo().list_lines(h.scan_id()), 0};
  for (const auto& l : out.lines) out.tripped += (l.flags & storage::sample_flags::kSafetyLimit) != 0 ? 1 : 0;
  return out;
}

TEST(ContinuousScan, RowsRunAcrossTheBendingPlane) {
  // theta 60 deg, delta 0 bends the robot in its base's x-z plane; stage x is the base's z.
  const ScanConfig config = parse_scan_config(read_fixture("paper_phantom.toml"), "test");
  const core::Matrix3 R_BS = config.geometry.R_BS();
  const auto& params = config.robot.parameters;
  const core::Configuration psi = *config.robot.configuration;
  EXPECT_EQ(best_row_axis(params, psi, R_BS, core::Vector3::UnitZ()), field::RowAxis::kY);
  const core::Vector3 n_B = R_BS * core::Vector3::UnitZ();
  EXPECT_GT(sliding_noise_gain(params, psi, n_B, R_BS * core::Vector3::UnitX()),
            10.0 * sliding_noise_gain(params, psi, n_B, R_BS * core::Vector3::UnitY()));
  // Bent at delta = 90 deg the plane turns with it: then rows along x are as good.
  const core::Configuration turned{psi.theta_L_rad, core::deg_to_rad(90.0)};
  EXPECT_LT(sliding_noise_gain(params, turned, n_B, R_BS * core::Vector3::UnitX()),
            3.0 * sliding_noise_gain(params, turned, n_B, R_BS * core::Vector3::UnitY()));
}

struct PhantomCase {
  const char* fixture;
  double found_within_mm;  // every ball's peak within this
  double max_rig_s = 0.0;  // the whole procedure within this much rig time (when set)
};

class ContinuousPhantom : public ::testing::TestWithParam<PhantomCase> {};

// Every ball found within the case's distance, no false peak (none at all on a uniform block),
// and the whole procedure in at most a tenth of the raster scan's rig time; the paper phantom's,
// with the fixture's defaults, in at most 2 minutes.
TEST_P(ContinuousPhantom, FindsTheBallsInATenthOfTheRastersRigTime) {
  const PhantomCase c = GetParam();
  ScanHarness h(as_continuous(read_fixture(c.fixture)));
  const ScanResult r = h.run();
  ASSERT_EQ(r.end, ScanEnd::kComplete) << r.failure;
  const StoredLines stored = stored_lines(h);
  EXPECT_EQ(stored.tripped, 0);
  const field::RowAxis axis = load_continuous(h.repo(), h.scan_id()).axis;

  const field::FieldGeometry grid = region_geometry(h.config().region);
  const ContinuousBins bins = bin_stored(h.config(), load_continuous(h.repo(), h.scan_id()));
  const auto records = bins.stiffness.records();
  EXPECT_EQ(records.size(), grid.size()) << "every grid point has readings";
  const field::StiffnessMap map =
      field::build_stiffness_map(field::StiffnessGrid::from_records(grid, records));
  const auto balls = h.world().inclusion_stage_xy_mm();
  const compare::PeakScore score =
      compare::score_peaks(map.peaks, balls, {.found_within_mm = c.found_within_mm, .false_beyond_mm = 3.0});
  EXPECT_EQ(score.found, static_cast<int>(balls.size()));
  EXPECT_EQ(score.false_peaks, 0);
  if (balls.empty()) {
    EXPECT_TRUE(map.peaks.empty());
  }

  // The same config as a raster scan, timed the same way.
  testing::TempFolder folder;
  const compare::StrategyRun raster =
      compare::run_simulated_strategy(h.config(), Strategy::kRaster, (folder.path() / "raster.db").string());
  std::printf(
      "%s: continuous %.1f s (registration %.1f s, %zu lines along %s, %zu readings), raster %.1f s "
      "(%.1f %%); %d of %zu balls, max error %.2f mm, %d false peaks\n",
      c.fixture, r.physical_duration_s, r.registration_s, stored.lines.size(), to_string(axis),
      static_cast<std::size_t>(r.total_samples), raster.duration_s,
      100.0 * r.physical_duration_s / raster.duration_s, score.found, balls.size(), score.max_error_mm,
      score.false_peaks);
  EXPECT_LE(r.physical_duration_s, 0.1 * raster.duration_s);
  if (c.max_rig_s > 0.0) {
    EXPECT_LE(r.physical_duration_s, c.max_rig_s) << "with the default settings";
  }
  // `palpate plan`'s estimate, made before anything moves, is close to the rig time.
  const ContinuousEstimate estimate = estimate_continuous(h.config(), h.psi());
  EXPECT_EQ(estimate.lines, static_cast<int>(stored.lines.size()));
  EXPECT_EQ(estimate.axis, axis);
  EXPECT_EQ(estimate.lattice_points, static_cast<int>(h.repo().list_surface_contacts(h.scan_id()).size()));
  EXPECT_NEAR(estimate.total_s, r.physical_duration_s, 0.15 * r.physical_duration_s)
      << "registration " << estimate.registration_s << " s estimated, " << r.registration_s << " s slid";
}

INSTANTIATE_TEST_SUITE_P(
    Phantoms, ContinuousPhantom,
    ::testing::Values(PhantomCase{"paper_phantom.toml", 0.5, 120.0}, PhantomCase{"tilted_phantom.toml", 0.5},
                      PhantomCase{"uniform_phantom.toml", 0.5}, PhantomCase{"random_phantom_1.toml", 1.0},
                      PhantomCase{"random_phantom_2.toml", 1.0}, PhantomCase{"random_phantom_3.toml", 1.0},
                      PhantomCase{"random_phantom_4.toml", 1.0}, PhantomCase{"random_phantom_5.toml", 1.0}),
    [](const auto& info) {
      std::string name = info.param.fixture;
      name = name.substr(0, name.find('.'));
      return name;
    });

TEST(ContinuousScan, TheForceLimitSkipsTheRestOfALineOrAbortsByPolicy) {
  // Over the one-ball fixture's 6.34 mm ball the lines' readings reach 37 to 42 g (two draws of
  // the registration), the background's 5 to 12 g: a 25 g limit trips on the lines over the ball
  // only.
  const std::string text = testing::edit(as_continuous(read_fixture("test_one_ball.toml")),
                                         "safety_force_limit_g = 400", "safety_force_limit_g = 25");
  {
    ScanHarness h(text);
    const ScanResult r = h.run();
    EXPECT_EQ(r.end, ScanEnd::kComplete);
    const StoredLines stored = stored_lines(h);
    EXPECT_EQ(static_cast<int>(stored.lines.size()), h.config().region.nx()) << "skip: every line is slid";
    EXPECT_GE(stored.tripped, 1);
    EXPECT_LT(stored.tripped, static_cast<int>(stored.lines.size()))
        << "the background lines stay under the limit";
    EXPECT_FALSE(h.world().contact().contact.in_contact) << "lifted clear at the end";
  }
  {
    ScanHarness h(testing::edit(text, "on_safety_limit = \"skip\"", "on_safety_limit = \"abort\""));
    const ScanResult r = h.run();
    EXPECT_EQ(r.end, ScanEnd::kSafetyAbort);
    const StoredLines stored = stored_lines(h);
    ASSERT_FALSE(stored.lines.empty());
    EXPECT_NE(stored.lines.back().flags & storage::sample_flags::kSafetyLimit, 0u)
        << "the scan ends with the line that tripped";
    EXPECT_FALSE(h.world().contact().contact.in_contact);
  }
}

TEST(ContinuousScan, ARegisteredSampleIsSlidAlongItsOwnAxesAndMappedInItsCoordinates) {
  // The one-ball strip as a sample turned 90 deg on the stage: stage = (81, 18.5) + R(90 deg) k,
  // so the sample's region [0, 6] x [0, 10] mm covers the same stage rectangle, and the ball
  // (stage 75, 22.5) lies at sample (4, 6), grid point (2, 3).
  std::string text = as_continuous(read_fixture("test_one_ball.toml"));
  text = testing::edit(text, "origin_mm = [71, 18.5]", "origin_mm = [0, 0]");
  text = testing::edit(text, "size_mm = [10, 6]", "size_mm = [6, 10]");
  ScanConfig config = parse_scan_config(text, "test");
  core::SampleRegistration turned;
  turned.theta_rad = core::deg_to_rad(90.0);
  turned.p_origin_S_m = core::mm_to_m(Eigen::Vector2d(81.0, 18.5));
  config.calibration.sample_frame = turned;
  ScanHarness h(config);
  ASSERT_EQ(h.run().end, ScanEnd::kComplete);
  const StoredContinuous stored = load_continuous(h.repo(), h.scan_id());
  // Sliding along stage y resolves the friction; stage y is the sample's x.
  EXPECT_EQ(stored.axis, field::RowAxis::kX);
  ASSERT_EQ(static_cast<int>(stored.lines.size()), config.region.ny());
  ASSERT_FALSE(stored.readings.empty());
  for (const auto& rec : stored.readings) {
    EXPECT_NEAR(rec.y_mm, rec.line_index * config.region.step_mm, 0.05)
        << "on its line, in sample coordinates";
    const Array2 back = stage_xy_mm(config.calibration, rec.x_mm, rec.y_mm);
    EXPECT_NEAR(back[0], rec.stage_x_mm, 1e-6);
    EXPECT_NEAR(back[1], rec.stage_y_mm, 1e-6);
  }
  const ContinuousBins bins = bin_stored(config, stored);
  int best_ix = -1, best_iy = -1;
  double best = -1.0;
  for (const auto& g : bins.stiffness.records()) {
    if (g.stiffness_n_per_mm > best) {
      best = g.stiffness_n_per_mm;
      best_ix = g.ix;
      best_iy = g.iy;
    }
  }
  EXPECT_EQ(best_ix, 2);
  EXPECT_EQ(best_iy, 3);
  EXPECT_EQ(bins.stiffness.records().size(), region_geometry(config.region).size());
}

TEST(ContinuousScan, AStopRequestEndsItLiftedClear) {
  ScanHarness h(as_continuous(read_fixture("test_one_ball.toml")));
  std::atomic<bool> stop{true};
  const ScanResult r = h.run(stop);
  EXPECT_EQ(r.end, ScanEnd::kInterrupted) << "stopped during the registration: nothing fitted";
  EXPECT_TRUE(h.repo().list_lines(h.scan_id()).empty());
  EXPECT_FALSE(h.world().contact().contact.in_contact);
}

TEST(ContinuousScan, OptionsAreCheckedWithTheirKey) {
  ContinuousOptions o;
  o.speed_mm_per_s = 0.0;
  PALP_EXPECT_THROWS_MESSAGE(o.validate(), std::invalid_argument, "continuous.speed_mm_per_s");
  o = ContinuousOptions{};
  o.bin_mm = -1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace palp::scan
