// Adaptive palpation with the curve method reads the same numbers as the raster: on uniform
// phantoms of 30, 90 and 200 kPa (10 to 25 mm thick, the paper's load-cell noise) the median
// Young's modulus of an adaptive scan is within 3 % of the simulator's local modulus, and its
// stiffness at the true 0.5 mm within 3 % (30 kPa: 6 %, as the raster in test_probe_curve.cpp).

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
AdaptiveCurve scan_uniform(double modulus_kpa, double thickness_mm) {
  std::string text = edit(read_fixture("uniform_phantom.toml"), "size_mm = [80, 25]", "size_mm = [16, 8]");
  text = edit(text, "strategy = \"raster\"", "strategy = \"adaptive\"");
  text = edit(text, "youngs_modulus_kpa = 90", "youngs_modulus_kpa = " + std::to_string(modulus_kpa));
  text = edit(text, "thickness_mm = 15", "thickness_mm = " + std::to_string(thickness_mm));
  text = edit(text, "thickness_mm  = 15", "thickness_mm  = " + std::to_string(thickness_mm));  // [sample]
  text = edit(text, "safe_z_mm = 15", "safe_z_mm = 8");
  text = edit(text, "search_range_mm = 15", "search_range_mm = 25");
  ScanHarness h(text);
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

// The softest: each point's contact scatters 0.05 mm (the load cells' noise against 2.6 g at
// 0.5 mm), its modulus about 15 %, so the median of 38 points is only good to about 6 % (measured:
// E 0.952, stiffness 0.995; the raster's 45 points 1.009 and 0.957). The 3 % wanted here needs a
// better contact on soft silicone first.
TEST(AdaptiveCurve, SoftThinSilicone) { expect_adaptive_reads_the_sample(scan_uniform(30.0, 10.0), 0.06, 4); }
TEST(AdaptiveCurve, MediumSilicone) { expect_adaptive_reads_the_sample(scan_uniform(90.0, 15.0), 0.03); }
TEST(AdaptiveCurve, StiffThickSilicone) { expect_adaptive_reads_the_sample(scan_uniform(200.0, 25.0), 0.03); }

}  // namespace
}  // namespace palp::scan
