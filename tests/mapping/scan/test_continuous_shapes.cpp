// Continuous sliding on curved samples (a cylinder and a dome, simulator.phantom.surface) and on
// a turned one, in stage coordinates: the surface fitted through the registration's contacts
// and the lines segmented on it must follow the curvature, so that the readings are taken at
// the probe depth below the TRUE surface within the depth tolerance, and the balls come out
// within 0.5 mm with no false peak. The scan measures through the devices only; the test
// compares against the simulator's truth.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "median.hpp"
#include "palp/mapping/compare/compare.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "palp/mapping/scan/maps/adaptive_map.hpp"
#include "palp/mapping/scan/maps/continuous_map.hpp"
#include "shaped_phantom.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::read_fixture;
using testing::ScanHarness;

struct CurvedCase {
  const char* name;
  palp::testing::ShapedSample sample;
};

class ContinuousShapes : public ::testing::TestWithParam<CurvedCase> {};

// The shaped sample's centre is under the tip at MPos (50, 25); the region, 28 x 20 mm around
// it in stage coordinates, stays on the block at any turn.
std::string shaped_continuous_config(const palp::testing::ShapedSample& s) {
  std::string text = read_fixture("paper_phantom.toml");
  text = edit(text, "strategy = \"raster\"", "strategy = \"continuous\"");
  text = edit(text, "origin_mm = [10, 10]", "origin_mm = [36, 15]");
  text = edit(text, "size_mm = [80, 25]", "size_mm = [28, 20]");
  return palp::testing::with_shaped_phantom(text, s);
}

TEST_P(ContinuousShapes, SlidesAtTheProbeDepthBelowTheTrueSurfaceAndFindsTheBalls) {
  const CurvedCase c = GetParam();
  ScanHarness h(shaped_continuous_config(c.sample));
  const ScanResult r = h.run();
  ASSERT_EQ(r.end, ScanEnd::kComplete) << r.failure;
  const devices::sim::World& world = h.world();

  // Where the balls are not: over a ball the fitted contact is a different question (the
  // thin layer's curve; on a level sample too, a lattice point next to a ball comes out 0.13 mm
  // deep), and the surface through it bends there as much as it says.
  const auto balls = world.inclusion_stage_xy_mm();
  const auto& inclusions = world.config().phantom.inclusions;
  const auto away_from_balls = [&](double x, double y) {
    for (std::size_t b = 0; b < balls.size(); ++b) {
      if ((Eigen::Vector2d(x, y) - balls[b]).norm() < 0.5 * inclusions[b].diameter_mm + 3.0) return false;
    }
    return true;
  };
  // The fitted contacts against the untouched surface.
  double contacts_max_mm = 0.0;
  int contacts = 0;
  for (const auto& k : h.repo().list_surface_contacts(h.scan_id())) {
    if (!std::isfinite(k.contact_z_mm) || !away_from_balls(k.stage_x_mm, k.stage_y_mm)) continue;
    contacts_max_mm = std::max(
        contacts_max_mm, std::abs(k.contact_z_mm - world.contact_stage_z_mm({k.stage_x_mm, k.stage_y_mm})));
    ++contacts;
  }
  // Each reading's depth past the true surface where it was taken (stage Z, as the scan's
  // depth is): what the fitted surface and the lines' segments decide together.
  std::vector<double> error_mm;
  for (const auto& rd : h.repo().list_readings(h.scan_id())) {
    if (!away_from_balls(rd.stage_x_mm, rd.stage_y_mm)) continue;
    const double d = rd.stage_z_mm - world.contact_stage_z_mm({rd.stage_x_mm, rd.stage_y_mm});
    error_mm.push_back(std::abs(d - h.config().probe.depth_mm));
  }
  ASSERT_FALSE(error_mm.empty());
  std::sort(error_mm.begin(), error_mm.end());
  const double p95 = error_mm[static_cast<std::size_t>(0.95 * static_cast<double>(error_mm.size() - 1))];
  const double worst = error_mm.back();

  const field::FieldGeometry grid = region_geometry(h.config().region);
  const ContinuousBins bins = bin_stored(h.config(), load_continuous(h.repo(), h.scan_id()));
  const field::StiffnessMap map =
      field::build_stiffness_map(field::StiffnessGrid::from_records(grid, bins.stiffness.records()));
  const compare::PeakScore score =
      compare::score_peaks(map.peaks, balls, {.found_within_mm = 0.5, .false_beyond_mm = 3.0});
  std::printf(
      "%s: %d contacts away from the balls, max %.3f mm from the true surface; %zu readings there, their "
      "depth "
      "error median %.3f, 95%% %.3f, max %.3f mm; %d of %zu balls, max error %.2f mm, %d false peaks\n",
      c.name, contacts, contacts_max_mm, error_mm.size(), palp::testing::median(error_mm), p95, worst,
      score.found, balls.size(), score.max_error_mm, score.false_peaks);
  // The depth tolerance: the segments' continuous.max_depth_error_mm (0.05) on top of the
  // fitted contacts' own error, up to 0.086 mm on these slopes (0.058 on the level one).
  // Measured (seed 7), the readings' depth error at the 95th percentile and its largest:
  // cylinder 40 mm 0.085 / 0.086, dome 40 mm 0.053 / 0.119, dome 60 mm turned 25 degrees
  // 0.077 / 0.094, level turned 7 degrees 0.033 / 0.038. With the spline's linear trend alone
  // (before the quadratic one, surface_fit.hpp) the curved ones were 0.21 to 0.28 / 0.24 to
  // 0.37 mm. The balls within 0.25 mm; with the balls' depth measured vertically in the
  // simulator (before the layer along the normal, phantom.hpp) the peaks sat up the slopes,
  // 0.79 and 0.99 mm off on the 40 mm shapes (0.53 on the 60 mm dome).
  EXPECT_LT(contacts_max_mm, 0.1);
  EXPECT_LT(p95, 0.1);
  EXPECT_EQ(score.found, static_cast<int>(balls.size()));
  EXPECT_EQ(score.false_peaks, 0);
}

INSTANTIATE_TEST_SUITE_P(Samples, ContinuousShapes,
                         ::testing::Values(CurvedCase{"Cylinder40", {0.0, "cylinder", 40.0}},
                                           CurvedCase{"Dome40", {0.0, "dome", 40.0}},
                                           CurvedCase{"Dome60Yaw25", {25.0, "dome", 60.0}},
                                           CurvedCase{"PlaneYaw7", {7.0, "plane", 60.0}}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace palp::scan
