// Whole raster scans on the simulator, their numbers read at the surface through their fitted
// contacts (stiffness_surface.hpp), against the simulated world's truth: the surface against
// the untouched surface, Young's modulus against the local modulus, the stiffness at 0.5 mm
// against Hertz + Dimitriadis there. The uniform phantoms of test_probe_curve.cpp (8 x 4 mm, 45
// points, the paper's noise) widened to 12 x 8 mm, over the 10 seeds, with the default settings.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "median.hpp"
#include "palp/mapping/field/grid_export.hpp"
#include "palp/mapping/scan/maps/scan_map.hpp"
#include "sim_truth.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using ::palp::testing::median;
using testing::ScanHarness;

struct SurfaceStats {
  int read = 0;                  // samples read at the surface
  double surface_rms_mm = 0.0;   // surface_z_mm against the true surface
  double contact_rms_mm = 0.0;   // each curve's own contact against it
  double modulus_ratio = 0.0;    // median E / local E
  double stiffness_ratio = 0.0;  // median stiffness / Hertz + Dimitriadis at 0.5 mm
};

SurfaceStats scan_uniform(double modulus_kpa, double thickness_mm, double tilt_x_deg, int seed,
                          const std::string& region_mm) {
  std::string text = testing::small_uniform_phantom(modulus_kpa, thickness_mm, tilt_x_deg);
  if (region_mm != "[8, 4]") text = testing::edit(text, "size_mm = [8, 4]", "size_mm = " + region_mm);
  ScanHarness h(testing::with_seed(text, seed));
  EXPECT_EQ(h.run().end, ScanEnd::kComplete);
  const devices::sim::World& world = h.world();
  SurfaceStats out;
  std::vector<double> e, k;
  for (const storage::SampleRecord& s : h.samples()) {
    if (s.flags != 0 || !std::isfinite(s.surface_z_mm)) continue;
    ++out.read;
    const Eigen::Vector2d p(s.x_mm, s.y_mm);  // stage coordinates: no registration
    const double truth = world.contact_stage_z_mm(p);
    out.surface_rms_mm += std::pow(s.surface_z_mm - truth, 2);
    out.contact_rms_mm += std::pow(s.contact_z_mm - truth, 2);
    e.push_back(s.modulus_kpa * 1e3 / palp::testing::local_modulus_pa(world, p));
    k.push_back(s.stiffness_n_per_mm / palp::testing::true_stiffness_n_per_mm(world, p, 0.5));
  }
  if (out.read > 0) {
    out.surface_rms_mm = std::sqrt(out.surface_rms_mm / out.read);
    out.contact_rms_mm = std::sqrt(out.contact_rms_mm / out.read);
  }
  out.modulus_ratio = median(e);
  out.stiffness_ratio = median(k);
  std::printf(
      "seed %2d, %g kPa, tilt %g deg: %d read at the surface, %.4f mm rms (own contacts %.4f); E %.4f, "
      "stiffness %.4f\n",
      seed, modulus_kpa, tilt_x_deg, out.read, out.surface_rms_mm, out.contact_rms_mm, out.modulus_ratio,
      out.stiffness_ratio);
  return out;
}

struct Bounds {
  double surface_rms_mm;  // the median over the seeds of each scan's surface RMS
  double median_within;   // |median over the seeds of the scans' median ratio - 1|, E and stiffness
  double each_within;     // |one scan's median ratio - 1|
};

void expect_true_at_the_surface(double modulus_kpa, double thickness_mm, double tilt_x_deg, const Bounds& b,
                                const std::string& region_mm = "[8, 4]") {
  std::vector<double> rms, own, e, k;
  for (const int seed : testing::kSeeds) {
    const SurfaceStats s = scan_uniform(modulus_kpa, thickness_mm, tilt_x_deg, seed, region_mm);
    EXPECT_GE(s.read, 40) << "seed " << seed;
    EXPECT_NEAR(s.modulus_ratio, 1.0, b.each_within) << "seed " << seed;
    EXPECT_NEAR(s.stiffness_ratio, 1.0, b.each_within) << "seed " << seed;
    rms.push_back(s.surface_rms_mm);
    own.push_back(s.contact_rms_mm);
    e.push_back(s.modulus_ratio);
    k.push_back(s.stiffness_ratio);
  }
  std::printf(
      "%g kPa, tilt %g deg, over %zu seeds: surface %.4f mm rms (own contacts %.4f), E %.4f, stiffness "
      "%.4f\n",
      modulus_kpa, tilt_x_deg, rms.size(), median(rms), median(own), median(e), median(k));
  EXPECT_LT(median(rms), b.surface_rms_mm) << "the surface against the untouched one";
  EXPECT_LT(median(rms), median(own)) << "the surface places the contact better than each curve";
  EXPECT_NEAR(median(e), 1.0, b.median_within) << "median Young's modulus against the local truth";
  EXPECT_NEAR(median(k), 1.0, b.median_within) << "median stiffness at 0.5 mm against Hertz + Dimitriadis";
}

// A 12 x 8 mm raster (117 points): the surface's uncertainty is about one contact's scatter
// times sqrt(terms / points), so on 30 kPa, whose contacts scatter 0.058 mm, the 45 points of
// the 8 x 4 mm raster leave it 0.021 mm off (median over the seeds) and these 117 points 0.012.
// Measured (surface RMS, each curve's own contact RMS, median E / true, stiffness / true):
//   30 kPa, 10 mm     0.0121 mm  0.058 mm  1.008  0.994
//   90 kPa, 15 mm     0.0043 mm  0.024 mm  0.987  0.990
//   200 kPa, 25 mm    0.0027 mm  0.011 mm  0.989  0.990
//   200 kPa, tilted   0.0130 mm  0.022 mm  0.979  0.990
// On the tilted one the raster's first row strokes vertically (no neighbours yet to give the
// slope) and friction on the slope reads as normal force: those contacts lie 0.03 mm high and
// tilt the surface a little; its modulus is low by the same friction (0.976 with each curve's
// own contact, test_probe_curve.cpp).
constexpr const char* kRegion = "[12, 8]";
TEST(SurfaceContacts, SoftThinSilicone) {
  expect_true_at_the_surface(30.0, 10.0, 0.0, {0.02, 0.03, 0.10}, kRegion);
}
TEST(SurfaceContacts, MediumSilicone) {
  expect_true_at_the_surface(90.0, 15.0, 0.0, {0.02, 0.03, 0.05}, kRegion);
}
TEST(SurfaceContacts, StiffThickSilicone) {
  expect_true_at_the_surface(200.0, 25.0, 0.0, {0.02, 0.03, 0.04}, kRegion);
}
TEST(SurfaceContacts, TiltedSurface) {
  expect_true_at_the_surface(200.0, 25.0, 5.0, {0.02, 0.04, 0.06}, kRegion);
}

// The map's contact topography is the surface where the points were read at it: each curve's own
// contact scatters 0.06 mm on 30 kPa and would draw dips over hard inclusions that the sample does
// not have. Its grid CSV holds surface_z_mm at every read point; the scan's event log says how the
// surface was fitted.
TEST(SurfaceContacts, TheContactTopographyIsTheSurfaceTheNumbersWereReadAt) {
  ScanHarness h(testing::with_seed(testing::small_uniform_phantom(30.0, 10.0, 0.0), 3));
  ASSERT_EQ(h.run().end, ScanEnd::kComplete);
  const auto events = h.repo().list_events(h.scan_id());
  ASSERT_TRUE(std::any_of(events.begin(), events.end(), [](const storage::EventRecord& e) {
    return e.kind == "surface" && e.message.find("polynomial of degree") != std::string::npos;
  }));
  testing::TempFolder dir;
  MapRequest request;
  request.scan_id = h.scan_id();
  request.image = dir / "map.png";
  const MapReport report = make_scan_map(h.repo(), request);
  EXPECT_EQ(report.contact, "surface");
  ASSERT_FALSE(report.contact_image.empty());
  const auto grid = std::find_if(report.data_files.begin(), report.data_files.end(), [](const auto& f) {
    return f.filename().string().find("_contact_grid.csv") != std::string::npos;
  });
  ASSERT_NE(grid, report.data_files.end());
  std::map<std::pair<int, int>, double> height;
  std::ifstream in(*grid);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string ix, iy, x, y, z;
    std::getline(row, ix, ',');
    std::getline(row, iy, ',');
    std::getline(row, x, ',');
    std::getline(row, y, ',');
    std::getline(row, z, ',');
    height[{std::stoi(ix), std::stoi(iy)}] = std::stod(z);
  }
  int read = 0;
  for (const storage::SampleRecord& s : h.samples()) {
    if (!std::isfinite(s.surface_z_mm)) continue;
    ++read;
    ASSERT_TRUE(height.count({s.ix, s.iy}));
    EXPECT_NEAR(height.at({s.ix, s.iy}), s.surface_z_mm, 1e-5);  // written to 0.01 um
    EXPECT_NE(s.surface_z_mm, s.contact_z_mm);
  }
  EXPECT_GE(read, 40);
}

}  // namespace
}  // namespace palp::scan
