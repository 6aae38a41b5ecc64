// The curve method of the probe cycle on the simulator, against the simulated world's truth:
// the fitted contact point against the untouched surface, Young's modulus against the local
// modulus, the stiffness at the true depth against Hertz + Dimitriadis there. Uniform phantoms
// of 30, 90 and 200 kPa, 10 to 25 mm thick, with the paper's load-cell noise (+-10 g).

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "median.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::ScanHarness;
namespace flags = storage::sample_flags;

using ::palp::testing::median;

struct CurveStats {
  int measured = 0;
  int flagged = 0;
  double contact_rms_mm = 0.0;
  double contact_mean_mm = 0.0;
  double modulus_ratio = 0.0;     // median of fitted E / the simulator's local E
  double stiffness_ratio = 0.0;   // median of stiffness / the simulator's force at 0.5 mm over 0.5 mm
  double contact_sigma_mm = 0.0;  // median stated uncertainty
  double seconds_per_point = 0.0;
};

// A uniform phantom of `modulus_kpa` and `thickness_mm`, tilted by `tilt_x_deg`, probed on an
// 8 x 4 mm grid (45 points) with the default curve settings, [sample] telling its thickness;
// `seed` seeds the simulator (its noise, drift and modulus field).
// `probe_keys` go into its [probe] table.
CurveStats probe_uniform(double modulus_kpa, double thickness_mm, double tilt_x_deg, int seed,
                         const std::string& probe_keys = "") {
  std::string text = testing::small_uniform_phantom(modulus_kpa, thickness_mm, tilt_x_deg);
  if (!probe_keys.empty()) text = edit(text, "depth_mm = 0.5\n", "depth_mm = 0.5\n" + probe_keys + "\n");
  text = testing::with_seed(text, seed);
  ScanHarness h(text);
  ProbeCycle cycle(h.config(), h.rig(), h.psi());
  EXPECT_TRUE(h.rig().robot.set_configuration(h.psi()));
  const devices::sim::World& world = h.world();
  std::vector<double> dz, e_ratio, k_ratio, sigma, seconds;
  CurveStats out;
  for (const auto& p : h.plan().points) {
    auto o = cycle.probe(p.ix, p.iy, p.x_mm, p.y_mm, p.ix == 0);
    EXPECT_TRUE(o) << o.error().describe();
    if (!o) break;
    if (o->sample.flags != 0) {
      ++out.flagged;
      continue;
    }
    const Eigen::Vector2d p_S_mm(p.x_mm, p.y_mm);
    dz.push_back(o->sample.contact_z_mm - world.contact_stage_z_mm(p_S_mm));
    e_ratio.push_back(o->sample.modulus_kpa * 1e3 / palp::testing::local_modulus_pa(world, p_S_mm));
    k_ratio.push_back(o->sample.stiffness_n_per_mm /
                      palp::testing::true_stiffness_n_per_mm(world, p_S_mm, 0.5));
    sigma.push_back(o->sample.contact_sigma_mm);
    seconds.push_back(o->sample.finished_s - o->sample.started_s);
    EXPECT_EQ(o->sample.contact_method, "fit");
    EXPECT_FALSE(o->curve.empty());
  }
  out.measured = static_cast<int>(dz.size());
  for (const double d : dz) {
    out.contact_rms_mm += d * d / dz.size();
    out.contact_mean_mm += d / dz.size();
  }
  out.contact_rms_mm = std::sqrt(out.contact_rms_mm);
  out.modulus_ratio = median(e_ratio);
  out.stiffness_ratio = median(k_ratio);
  out.contact_sigma_mm = median(sigma);
  out.seconds_per_point = median(seconds);
  std::printf(
      "seed %2d, %g kPa, %g mm, tilt %g deg: %d measured, %d flagged; contact rms %.4f mm (mean %+.4f, "
      "stated %.4f); "
      "E ratio %.4f, stiffness ratio %.4f; %.2f s a point\n",
      seed, modulus_kpa, thickness_mm, tilt_x_deg, out.measured, out.flagged, out.contact_rms_mm,
      out.contact_mean_mm, out.contact_sigma_mm, out.modulus_ratio, out.stiffness_ratio,
      out.seconds_per_point);
  return out;
}

// Over testing::kSeeds: one scan's medians scatter as much as the 3 % allows (on 90 kPa
// the stiffness of 2 seeds in 10 lies 4.5 % low, at seed 7 0.973).

struct Tolerances {
  double median_within;  // |median over the seeds of the scans' median ratio - 1|
  double each_within;    // |one scan's median ratio - 1|
  double stiffness_median_within;
  double stiffness_each_within;
  double contact_rms_below_mm;  // the median over the seeds of each scan's contact RMS
};

// The medians over the seeds, as they were measured.
struct SeedMedians {
  double modulus_ratio = 0.0;
  double stiffness_ratio = 0.0;
  double contact_rms_mm = 0.0;
  double seconds_per_point = 0.0;
};

SeedMedians expect_true_to_the_sample(double modulus_kpa, double thickness_mm, double tilt_x_deg,
                                      const Tolerances& t, bool stated_sigma_is_the_scatter = true,
                                      const std::string& probe_keys = "") {
  std::vector<double> e, k, rms, seconds;
  for (const int seed : testing::kSeeds) {
    const CurveStats s = probe_uniform(modulus_kpa, thickness_mm, tilt_x_deg, seed, probe_keys);
    EXPECT_GE(s.measured, 40) << "seed " << seed << ", flagged " << s.flagged;
    EXPECT_NEAR(s.modulus_ratio, 1.0, t.each_within) << "seed " << seed;
    EXPECT_NEAR(s.stiffness_ratio, 1.0, t.stiffness_each_within) << "seed " << seed;
    if (stated_sigma_is_the_scatter) {
      EXPECT_GT(s.contact_sigma_mm, 0.5 * s.contact_rms_mm) << "seed " << seed;
      EXPECT_LT(s.contact_sigma_mm, 2.0 * s.contact_rms_mm) << "seed " << seed;
    }
    e.push_back(s.modulus_ratio);
    k.push_back(s.stiffness_ratio);
    rms.push_back(s.contact_rms_mm);
    seconds.push_back(s.seconds_per_point);
  }
  std::printf(
      "%g kPa, tilt %g deg, over %zu seeds: median E ratio %.4f, stiffness ratio %.4f, contact rms %.4f mm, "
      "%.2f s a point\n",
      modulus_kpa, tilt_x_deg, e.size(), median(e), median(k), median(rms), median(seconds));
  EXPECT_NEAR(median(e), 1.0, t.median_within) << "median Young's modulus against the local truth";
  EXPECT_NEAR(median(k), 1.0, t.stiffness_median_within)
      << "median stiffness at 0.5 mm against Hertz + Dimitriadis";
  EXPECT_LT(median(rms), t.contact_rms_below_mm) << "fitted contacts against the untouched surface";
  return {median(e), median(k), median(rms), median(seconds)};
}

// On 30 kPa the force at 0.5 mm is 2.6 g against about 1 g of noise a reading: the contact
// scatters about 0.05 mm, the stiffness read at depth with it. Measured over the 10 seeds:
// E 1.004 (0.985 to 1.033), stiffness 1.023 (0.953 to 1.060), contact rms 0.057 mm; with the
// first point's stroke around a coarse crossing (probe_cycle.cpp) E 1.006 (0.987 to 1.019),
// stiffness 1.023 (0.957 to 1.071), contact rms 0.058 mm.
TEST(ProbeCurve, SoftThinSilicone) {
  expect_true_to_the_sample(30.0, 10.0, 0.0, {0.03, 0.05, 0.03, 0.08, 0.08});
}

// Measured: E 0.989 (0.975 to 0.998), stiffness 0.983 (0.954 to 1.014), contact rms 0.0234 mm.
TEST(ProbeCurve, MediumSilicone) {
  expect_true_to_the_sample(90.0, 15.0, 0.0, {0.03, 0.04, 0.03, 0.06, 0.03});
}

// Measured: E 0.988 (0.979 to 0.992), stiffness 0.988 (0.981 to 1.002), contact rms 0.0114 mm.
TEST(ProbeCurve, StiffThickSilicone) {
  expect_true_to_the_sample(200.0, 25.0, 0.0, {0.03, 0.04, 0.03, 0.04, 0.02});
}

// 5 degrees along x: 0.09 mm from one point to the next. The surface is followed, and once 5
// contacts lie around a point its stroke runs along the normal of the plane through them and is
// sensed along it (contact_slope.hpp). Measured over the seeds: E 0.976 (0.970 to 0.990),
// stiffness 0.989 (0.968 to 1.005), contact rms 0.023 mm (0.020 to 0.027; its mean -0.014 mm,
// the first strokes' vertical ones 0.04 mm high). Vertical strokes sensed along the configured
// normal gave 0.949, 0.970 and 0.041 mm, which these bounds refuse: the stroke's friction
// against the slope reads as normal force (simulator without friction: 0.012 mm). The stated
// uncertainty is the scatter's, not the first strokes' bias.
TEST(ProbeCurve, TiltedSurfaceIsFollowed) {
  expect_true_to_the_sample(200.0, 25.0, 5.0, {0.04, 0.05, 0.025, 0.05, 0.03},
                            /*stated_sigma_is_the_scatter=*/false);
}

// probe.curve_contact_sigma_mm: the strokes slow until the fitted contacts are known to 0.01 mm
// (stroke_feed.hpp), and every phantom's contacts come within 0.02 mm RMS of the surface, where
// the default feed leaves 30 kPa at 0.058, 90 kPa at 0.023 and the tilted one at 0.023 mm.
// Measured over the 10 seeds (contact RMS, E / true, stiffness / true, rig time a point):
//   30 kPa    0.0159 mm  1.000  1.000  21.6 s (the slowest feed, 3 mm/min; 1.6 s by default)
//   90 kPa    0.0106 mm  1.002  1.000   6.2 s
//   200 kPa   0.0105 mm  1.002  1.004   1.8 s
//   tilted    0.0135 mm  0.999  1.013   2.0 s
// On the tilted one a slower stroke also slides less along the slope where its normal is aimed
// a fraction of a degree off, so less friction reads as force (E 0.976 by default).
TEST(ProbeCurve, AContactTargetBringsEveryPhantomsContactsWithinTwoHundredthsOfAMillimetre) {
  const std::string target = "curve_contact_sigma_mm = 0.01";
  const SeedMedians soft =
      expect_true_to_the_sample(30.0, 10.0, 0.0, {0.03, 0.05, 0.03, 0.06, 0.02}, true, target);
  const SeedMedians medium =
      expect_true_to_the_sample(90.0, 15.0, 0.0, {0.03, 0.04, 0.03, 0.05, 0.02}, true, target);
  const SeedMedians stiff =
      expect_true_to_the_sample(200.0, 25.0, 0.0, {0.03, 0.04, 0.03, 0.04, 0.02}, true, target);
  const SeedMedians tilted = expect_true_to_the_sample(200.0, 25.0, 5.0, {0.03, 0.04, 0.03, 0.05, 0.02},
                                                       /*stated_sigma_is_the_scatter=*/false, target);
  // Slower where the sample is softer.
  EXPECT_GT(soft.seconds_per_point, 2.0 * medium.seconds_per_point);
  EXPECT_GT(medium.seconds_per_point, 2.0 * stiff.seconds_per_point);
  EXPECT_GT(tilted.seconds_per_point, 0.0);
}

// The same through a whole raster scan, stored: its session keeps one feed across the points,
// each stored curve holds the readings its slower stroke took, and the scan takes the time.
TEST(ProbeCurve, AScanWithAContactTargetStoresItsSlowerCurves) {
  const std::string text = testing::small_uniform_phantom(30.0, 10.0, 0.0);
  struct Stored {
    double stated_sigma_mm = 0.0;
    double readings_per_curve = 0.0;
    double duration_s = 0.0;
  };
  const auto scan = [](const std::string& config) {
    ScanHarness h(config);
    const ScanResult r = h.run();
    EXPECT_EQ(r.end, ScanEnd::kComplete) << r.failure;
    std::vector<double> sigma, readings;
    for (const auto& s : h.samples()) {
      if (s.flags != 0) continue;
      sigma.push_back(s.contact_sigma_mm);
      readings.push_back(static_cast<double>(h.repo().list_curve(s.id).size()));
    }
    EXPECT_GE(sigma.size(), 40u);
    return Stored{median(sigma), median(readings), r.physical_duration_s};
  };
  const Stored fast = scan(text);
  const Stored slow =
      scan(edit(text, "depth_mm = 0.5\n", "depth_mm = 0.5\ncurve_contact_sigma_mm = 0.015\n"));
  std::printf(
      "30 kPa, 45 points: stated contact %.4f -> %.4f mm, %.0f -> %.0f readings a curve, %.0f -> %.0f s\n",
      fast.stated_sigma_mm, slow.stated_sigma_mm, fast.readings_per_curve, slow.readings_per_curve,
      fast.duration_s, slow.duration_s);
  EXPECT_GT(fast.stated_sigma_mm, 0.04);
  EXPECT_LT(slow.stated_sigma_mm, 0.018);
  EXPECT_GT(slow.readings_per_curve, 8.0 * fast.readings_per_curve);
  EXPECT_GT(slow.duration_s, 5.0 * fast.duration_s);
}

// A sloped stroke moves sideways by its length times the slope: at the edge of the stage's
// travel it would leave it, and the stage would refuse the move. There it strokes vertically.
TEST(ProbeCurve, AStrokeAtTheEdgeOfTheTravelStaysInside) {
  std::string text = testing::small_uniform_phantom(200.0, 25.0, 5.0);
  text = edit(text, "origin_mm = [10, 10]", "origin_mm = [92, 10]");      // the last column at x = 100
  text = edit(text, "origin_mm = [0, 0, 0]", "origin_mm = [-10, 0, 0]");  // the block under it
  ScanHarness h(text);
  ProbeCycle cycle(h.config(), h.rig(), h.psi());
  EXPECT_TRUE(h.rig().robot.set_configuration(h.psi()));
  int measured_at_edge = 0;
  for (const auto& p : h.plan().points) {
    auto o = cycle.probe(p.ix, p.iy, p.x_mm, p.y_mm, p.ix == 0);
    ASSERT_TRUE(o) << "(" << p.x_mm << ", " << p.y_mm << "): " << o.error().describe();
    if (p.x_mm >= 100.0 - 1e-9 && o->sample.flags == 0) ++measured_at_edge;
  }
  EXPECT_EQ(measured_at_edge, 5) << "the column at the travel's end";
}

}  // namespace
}  // namespace palp::scan
