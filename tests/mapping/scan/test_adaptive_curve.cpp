// Adaptive palpation with the curve method reads the same numbers as the raster: on uniform
// phantoms of 30, 90 and 200 kPa (10 to 25 mm thick, the paper's load-cell noise) the median
// Young's modulus of an adaptive scan is within 3 % of the simulator's local modulus, and its
// stiffness at the true 0.5 mm within 3 % (30 kPa: the median over 10 seeds).

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "median.hpp"
#include "sim_truth.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::read_fixture;
using testing::ScanHarness;

using ::palp::testing::median;

struct AdaptiveCurve {
  int probes = 0;
  int fitted = 0;
  double modulus_ratio = NAN;    // median fitted E / the simulator's local E
  double stiffness_ratio = NAN;  // median stiffness / the simulator's force at 0.5 mm over 0.5 mm
};

// An adaptive scan of a 16 x 8 mm patch (153 candidates, a quarter of them probed).
AdaptiveCurve scan_uniform(double modulus_kpa, double thickness_mm, int seed = 7) {
  std::string text = edit(read_fixture("uniform_phantom.toml"), "size_mm = [80, 25]", "size_mm = [16, 8]");
  text = edit(text, "strategy = \"raster\"", "strategy = \"adaptive\"");
  text = edit(text, "youngs_modulus_kpa = 90", "youngs_modulus_kpa = " + std::to_string(modulus_kpa));
  text = edit(text, "thickness_mm = 15", "thickness_mm = " + std::to_string(thickness_mm));
  text = edit(text, "thickness_mm  = 15", "thickness_mm  = " + std::to_string(thickness_mm));  // [sample]
  text = edit(text, "safe_z_mm = 15", "safe_z_mm = 8");
  text = edit(text, "search_range_mm = 15", "search_range_mm = 25");
  ScanHarness h(testing::with_seed(text, seed));
  EXPECT_EQ(h.run().end, ScanEnd::kComplete);
  // The truth under the tip where it probed: the tip's place depends on the robot's pose, which
  // the scan held at psi.
  EXPECT_TRUE(h.rig().robot.set_configuration(h.psi()));
  AdaptiveCurve out;
  std::vector<double> e, k;
  for (const auto& s : h.samples()) {
    ++out.probes;
    if (s.flags != 0) continue;
    ++out.fitted;
    EXPECT_EQ(s.contact_method, "fit");
    const Eigen::Vector2d stage(s.x_mm, s.y_mm);  // no registration: region coordinates are the stage's
    e.push_back(s.modulus_kpa * 1e3 / palp::testing::local_modulus_pa(h.world(), stage));
    k.push_back(s.stiffness_n_per_mm / palp::testing::true_stiffness_n_per_mm(h.world(), stage, 0.5));
  }
  out.modulus_ratio = median(e);
  out.stiffness_ratio = median(k);
  std::printf("adaptive, %g kPa, %g mm: %d probes, %d fitted; E ratio %.4f, stiffness ratio %.4f\n",
              modulus_kpa, thickness_mm, out.probes, out.fitted, out.modulus_ratio, out.stiffness_ratio);
  return out;
}

// `refused`: how many curves may be refused (too noisy to fit): on 30 kPa the raster refuses 0 to
// 4 of 45 (test_probe_curve.cpp), on the stiffer ones none.
void expect_adaptive_reads_the_sample(const AdaptiveCurve& a, double tolerance, int refused = 2) {
  EXPECT_GE(a.probes, 30) << "a quarter of the 153 candidates";
  EXPECT_GE(a.fitted, a.probes - refused);
  EXPECT_NEAR(a.modulus_ratio, 1.0, tolerance) << "median Young's modulus against the local truth";
  EXPECT_NEAR(a.stiffness_ratio, 1.0, tolerance) << "median stiffness at the true 0.5 mm";
}

// The softest: each point's contact scatters 0.06 mm (the load cells' noise against 2.6 g at
// 0.5 mm), so its numbers are read at the surface through all the scan's contacts
// (stiffness_surface.hpp); but the 35 or so points an adaptive scan probes place that surface only
// to about 0.02 mm, and one scan's median moves with it: over the 10 seeds E 0.936 to 1.047 and
// the stiffness 0.885 to 1.074 (seed 7 the lowest: its contacts lie 0.03 mm high together). So
// the medians over the seeds are held to 3 %, each scan to 10 % and 15 %.
TEST(AdaptiveCurve, SoftThinSilicone) {
  std::vector<double> e, k;
  for (const int seed : testing::kSeeds) {
    const AdaptiveCurve a = scan_uniform(30.0, 10.0, seed);
    EXPECT_GE(a.probes, 30) << "seed " << seed;
    EXPECT_GE(a.fitted, a.probes - 4) << "seed " << seed;
    EXPECT_NEAR(a.modulus_ratio, 1.0, 0.10) << "seed " << seed;
    EXPECT_NEAR(a.stiffness_ratio, 1.0, 0.15) << "seed " << seed;
    e.push_back(a.modulus_ratio);
    k.push_back(a.stiffness_ratio);
  }
  std::printf("adaptive, 30 kPa over %zu seeds: E ratio %.4f, stiffness ratio %.4f\n", e.size(), median(e),
              median(k));
  EXPECT_NEAR(median(e), 1.0, 0.03) << "median Young's modulus against the local truth";
  EXPECT_NEAR(median(k), 1.0, 0.03) << "median stiffness at the true 0.5 mm";
}
TEST(AdaptiveCurve, MediumSilicone) { expect_adaptive_reads_the_sample(scan_uniform(90.0, 15.0), 0.03); }
TEST(AdaptiveCurve, StiffThickSilicone) { expect_adaptive_reads_the_sample(scan_uniform(200.0, 25.0), 0.03); }

}  // namespace
}  // namespace palp::scan
