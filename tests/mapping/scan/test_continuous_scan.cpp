// The continuous procedure on the in-process simulator: the paper phantom's map from sliding
// lines, scored against the balls, and its rig time against the raster's.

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
#include "palp/mapping/scan/session/continuous_scan.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::read_fixture;
using testing::ScanHarness;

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
};

class ContinuousPhantom : public ::testing::TestWithParam<PhantomCase> {};

// Every ball found within the case's distance, no false peak (none at all on a uniform block),
// and the whole procedure in at most a tenth of the raster scan's rig time.
TEST_P(ContinuousPhantom, FindsTheBallsInATenthOfTheRastersRigTime) {
  const PhantomCase c = GetParam();
  ScanHarness h(read_fixture(c.fixture));
  ASSERT_TRUE(h.rig().robot.set_configuration(h.psi()).has_value());
  const ContinuousOptions options;
  auto r = run_continuous(h.config(), h.rig(), h.psi(), options, nullptr);
  ASSERT_TRUE(r) << r.error().describe();
  EXPECT_FALSE(r->stopped);
  for (const auto& line : r->lines) EXPECT_FALSE(line.over_limit) << "line " << line.index;

  const field::FieldGeometry grid = region_geometry(h.config().region);
  const ContinuousBins bins = bin_continuous(*r, grid, options.bin_mm, h.config().probe.depth_mm);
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
      c.fixture, r->duration_s, r->registration_s, r->lines.size(), to_string(r->axis), r->readings(),
      raster.duration_s, 100.0 * r->duration_s / raster.duration_s, score.found, balls.size(),
      score.max_error_mm, score.false_peaks);
  EXPECT_LE(r->duration_s, 0.1 * raster.duration_s);
  // `palpate plan`'s estimate, made before anything moves, is close to the rig time.
  const ContinuousEstimate estimate = estimate_continuous(h.config(), h.psi());
  EXPECT_EQ(estimate.lines, static_cast<int>(r->lines.size()));
  EXPECT_EQ(estimate.axis, r->axis);
  EXPECT_EQ(estimate.lattice_points, static_cast<int>(r->surface.lattice.size()));
  EXPECT_NEAR(estimate.total_s, r->duration_s, 0.15 * r->duration_s)
      << "registration " << estimate.registration_s << " s estimated, " << r->registration_s << " s slid";
}

INSTANTIATE_TEST_SUITE_P(
    Phantoms, ContinuousPhantom,
    ::testing::Values(PhantomCase{"paper_phantom.toml", 0.5}, PhantomCase{"tilted_phantom.toml", 0.5},
                      PhantomCase{"uniform_phantom.toml", 0.5}, PhantomCase{"random_phantom_1.toml", 1.0},
                      PhantomCase{"random_phantom_2.toml", 1.0}, PhantomCase{"random_phantom_3.toml", 1.0},
                      PhantomCase{"random_phantom_4.toml", 1.0}, PhantomCase{"random_phantom_5.toml", 1.0}),
    [](const auto& info) {
      std::string name = info.param.fixture;
      name = name.substr(0, name.find('.'));
      return name;
    });

TEST(ContinuousScan, TheForceLimitSkipsTheRestOfALineOrAbortsByPolicy) {
  // Over the one-ball fixture's 6.34 mm ball the tip meets about 66 g at the probe depth, the
  // background about 23 g: a 40 g limit trips on the lines over the ball only.
  const std::string text = testing::edit(read_fixture("test_one_ball.toml"), "safety_force_limit_g = 400",
                                         "safety_force_limit_g = 40");
  {
    ScanHarness h(text);
    ASSERT_TRUE(h.rig().robot.set_configuration(h.psi()).has_value());
    auto r = run_continuous(h.config(), h.rig(), h.psi(), ContinuousOptions{}, nullptr);
    ASSERT_TRUE(r) << r.error().describe();
    EXPECT_FALSE(r->aborted);
    EXPECT_EQ(static_cast<int>(r->lines.size()), h.config().region.nx()) << "skip: every line is slid";
    int tripped = 0;
    for (const auto& line : r->lines) tripped += line.over_limit ? 1 : 0;
    EXPECT_GE(tripped, 1);
    EXPECT_LT(tripped, static_cast<int>(r->lines.size())) << "the background lines stay under the limit";
    EXPECT_FALSE(h.world().contact().contact.in_contact) << "lifted clear at the end";
  }
  {
    ScanHarness h(testing::edit(text, "on_safety_limit = \"skip\"", "on_safety_limit = \"abort\""));
    ASSERT_TRUE(h.rig().robot.set_configuration(h.psi()).has_value());
    auto r = run_continuous(h.config(), h.rig(), h.psi(), ContinuousOptions{}, nullptr);
    ASSERT_TRUE(r) << r.error().describe();
    EXPECT_TRUE(r->aborted);
    ASSERT_FALSE(r->lines.empty());
    EXPECT_TRUE(r->lines.back().over_limit) << "the scan ends with the line that tripped";
    EXPECT_FALSE(h.world().contact().contact.in_contact);
  }
}

TEST(ContinuousScan, ARegisteredSampleIsSlidAlongItsOwnAxesAndMappedInItsCoordinates) {
  // The one-ball strip as a sample turned 90 deg on the stage: stage = (81, 18.5) + R(90 deg) k,
  // so the sample's region [0, 6] x [0, 10] mm covers the same stage rectangle, and the ball
  // (stage 75, 22.5) lies at sample (4, 6), grid point (2, 3).
  std::string text = read_fixture("test_one_ball.toml");
  text = testing::edit(text, "origin_mm = [71, 18.5]", "origin_mm = [0, 0]");
  text = testing::edit(text, "size_mm = [10, 6]", "size_mm = [6, 10]");
  ScanConfig config = parse_scan_config(text, "test");
  core::SampleRegistration turned;
  turned.theta_rad = core::deg_to_rad(90.0);
  turned.p_origin_S_m = core::mm_to_m(Eigen::Vector2d(81.0, 18.5));
  config.calibration.sample_frame = turned;
  auto opened = rig::open_rig(config);
  ASSERT_TRUE(opened) << opened.error().describe();
  const core::Configuration psi = *config.robot.configuration;
  ASSERT_TRUE(opened->rig().robot.set_configuration(psi).has_value());
  auto r = run_continuous(config, opened->rig(), psi, continuous_options(config), nullptr);
  ASSERT_TRUE(r) << r.error().describe();
  // Sliding along stage y resolves the friction; stage y is the sample's x.
  EXPECT_EQ(r->axis, field::RowAxis::kX);
  ASSERT_EQ(static_cast<int>(r->lines.size()), config.region.ny());
  for (const ContinuousLine& line : r->lines) {
    for (const auto& rec : reading_records(line, config.calibration)) {
      EXPECT_NEAR(rec.y_mm, line.index * config.region.step_mm, 0.05) << "on its line, in sample coordinates";
      const Array2 back = stage_xy_mm(config.calibration, rec.x_mm, rec.y_mm);
      EXPECT_NEAR(back[0], rec.stage_x_mm, 1e-9);
      EXPECT_NEAR(back[1], rec.stage_y_mm, 1e-9);
    }
  }
  const ContinuousBins bins = bin_continuous(*r, region_geometry(config.region), config.continuous.bin_mm,
                                             config.probe.depth_mm, config.calibration);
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
  ScanHarness h(read_fixture("test_one_ball.toml"));
  ASSERT_TRUE(h.rig().robot.set_configuration(h.psi()).has_value());
  std::atomic<bool> stop{true};
  auto r = run_continuous(h.config(), h.rig(), h.psi(), ContinuousOptions{}, &stop);
  ASSERT_FALSE(r) << "stopped during the registration: nothing fitted";
  EXPECT_EQ(r.error().kind, devices::DeviceErrorKind::kInterrupted);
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
