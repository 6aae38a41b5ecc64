// A continuous scan with probe.method = "curve" on the simulator (paper noise, the calibrated
// model), judged by the simulated world's truth: the registration's fitted contacts against the
// untouched surface, and the lines' modulus and stiffness, slid at the probe depth below the
// surface through them, against the local modulus and Hertz + Dimitriadis at that depth. On
// the paper phantom the continuous map's moduli against the raster's of the same region.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "median.hpp"
#include "palp/mapping/scan/maps/adaptive_map.hpp"
#include "palp/mapping/scan/maps/continuous_map.hpp"
#include "sim_truth.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::read_fixture;
using testing::ScanHarness;

using ::palp::testing::median;

// The grid points of a finished continuous scan, as a discrete probe would have stored them.
std::vector<storage::SampleRecord> continuous_samples(ScanHarness& h) {
  const ContinuousBins bins = bin_stored(h.config(), load_continuous(h.repo(), h.scan_id()));
  return continuous_grid_samples(h.config(), bins);
}

// The registration's fitted contacts against the simulator's untouched surface.
struct RegistrationTruth {
  int contacts = 0;
  double rms_mm = 0.0;
  double mean_mm = 0.0;
};
RegistrationTruth registration_truth(ScanHarness& h) {
  RegistrationTruth out;
  for (const auto& c : h.repo().list_surface_contacts(h.scan_id())) {
    if (!std::isfinite(c.contact_z_mm)) continue;
    const double dz = c.contact_z_mm - h.world().contact_stage_z_mm({c.stage_x_mm, c.stage_y_mm});
    out.rms_mm += dz * dz;
    out.mean_mm += dz;
    ++out.contacts;
  }
  if (out.contacts > 0) {
    out.rms_mm = std::sqrt(out.rms_mm / out.contacts);
    out.mean_mm /= out.contacts;
  }
  return out;
}

struct UniformCase {
  double modulus_kpa;
  double thickness_mm;
  double median_within;    // |median over the seeds of the scans' median E ratio - 1| (and stiffness's)
  double each_within;      // |one scan's median E ratio - 1|
  double contacts_rms_mm;  // the median over the seeds of the fitted contacts' RMS from the true surface
};

class ContinuousCurveUniform : public ::testing::TestWithParam<UniformCase> {};

struct UniformScan {
  RegistrationTruth reg;
  double true_depth_mm = 0.0;
  double force_ratio = 0.0;
  double e = 0.0;
  double k = 0.0;
};

UniformScan slide_uniform(const UniformCase& c, int seed) {
  std::string text =
      edit(read_fixture("uniform_phantom.toml"), "strategy = \"raster\"", "strategy = \"continuous\"");
  text = testing::with_seed(text, seed);
  text = edit(text, "size_mm = [80, 25]", "size_mm = [20, 10]");
  text = edit(text, "youngs_modulus_kpa = 90", "youngs_modulus_kpa = " + std::to_string(c.modulus_kpa));
  text = edit(text, "thickness_mm = 15", "thickness_mm = " + std::to_string(c.thickness_mm));
  text = edit(text, "thickness_mm  = 15", "thickness_mm  = " + std::to_string(c.thickness_mm));  // [sample]
  text = edit(text, "safe_z_mm = 15", "safe_z_mm = 8");
  text = edit(text, "search_range_mm = 15", "search_range_mm = 25");
  // The full lattice: the modulus of the lines is as good as the depth below the registered
  // surface (surface_registration.hpp: an adaptive registration's plane leaves 2 % of E).
  text += "\n[continuous]\nregistration_step_mm = 5\nregistration = \"lattice\"\n";
  ScanHarness h(text);
  const ScanResult r = h.run();
  UniformScan out;
  EXPECT_EQ(r.end, ScanEnd::kComplete) << r.failure;
  if (r.end != ScanEnd::kComplete) return out;

  out.reg = registration_truth(h);
  // On 30 kPa one or two of the 15 curves can be refused as too noisy (13 at one seed in 10).
  EXPECT_GE(out.reg.contacts, 13) << "of 15 lattice points, seed " << seed;
  const devices::sim::World& world = h.world();
  std::vector<double> e_ratio, k_ratio;
  for (const auto& s : continuous_samples(h)) {
    const Eigen::Vector2d p_S_mm(s.x_mm, s.y_mm);
    e_ratio.push_back(s.modulus_kpa * 1e3 / palp::testing::local_modulus_pa(world, p_S_mm));
    k_ratio.push_back(s.stiffness_n_per_mm / palp::testing::true_stiffness_n_per_mm(world, p_S_mm, 0.5));
  }
  // Each reading's depth past the true surface where it was read, and its normal force against
  // the truth at that depth: what the registration decides, and what the sliding sensing does.
  std::vector<double> depth, force_ratio;
  for (const auto& rd : h.repo().list_readings(h.scan_id())) {
    const Eigen::Vector2d p(rd.stage_x_mm, rd.stage_y_mm);
    const double d = rd.stage_z_mm - world.contact_stage_z_mm(p);
    depth.push_back(d);
    if (d > 0.05)
      force_ratio.push_back(rd.normal_force_n / (d * palp::testing::true_stiffness_n_per_mm(world, p, d)));
  }
  EXPECT_EQ(e_ratio.size(), region_geometry(h.config().region).size()) << "every grid point has readings";
  out.true_depth_mm = median(depth);
  out.force_ratio = median(force_ratio);
  out.e = median(e_ratio);
  out.k = median(k_ratio);
  std::printf(
      "seed %2d, continuous, %g kPa, %g mm: registration %.1f s, %d contacts %.4f mm rms from the true "
      "surface "
      "(mean %+.4f); readings at a median true depth of %.4f mm, their force %.4f of the truth there; %zu "
      "grid "
      "points, E ratio %.4f, stiffness ratio %.4f\n",
      seed, c.modulus_kpa, c.thickness_mm, r.registration_s, out.reg.contacts, out.reg.rms_mm,
      out.reg.mean_mm, out.true_depth_mm, out.force_ratio, e_ratio.size(), out.e, out.k);
  return out;
}

// A uniform phantom slid over 20 x 10 mm after a registration on a 5 mm lattice (15 points):
// the readings at the probe depth past the true surface, the grid points' median modulus
// against the local E and their stiffness against Hertz + Dimitriadis at 0.5 mm past the true
// surface, the fitted contacts' RMS from it. With the threshold crossings as the surface the
// lines slid 0.17 (200 kPa) to 0.55 mm (30 kPa) too deep and read E 1.56 to 2 times too high.
//
// What one scan's E is off by is mostly its registration and its baselines: 15 contacts of
// 0.06 mm scatter (30 kPa) put the surface 0.015 mm off (E 4.5 %, as dE / E = 1.5 dz / d), and
// a 64-reading baseline's 0.1 g is 4 % of the 2.6 g read at 0.5 mm. Measured over the 10 seeds
// at 30 mm/s (median, range), the registration's strokes led by 0.5 mm of baseline: 200 kPa E
// 1.006 (0.994 to 1.018), 90 kPa 1.004 (0.953 to 1.052), 30 kPa 0.973 (0.901 to 1.024; the
// median of 10 scans is known to about 1.6 % there, so 30 kPa is held to 4 %). At 38 mm/s with
// baselines every 30 s: 200 kPa 1.007 (0.994 to 1.019), 90 kPa 0.993 (0.940 to 1.093: seed 10's
// 15 contacts lay 0.009 mm deep and scattered 0.026 mm, the surface between them 0.017 mm deep),
// 30 kPa 1.030 (0.884 to 1.118). With 0.25 mm of
// lead (the probe's default) the registration's contacts lay 0.011 mm deep on 30 kPa and 30 kPa
// read 1.074 (0.957 to 1.145), 90 kPa 0.994, 200 kPa 0.989.
TEST_P(ContinuousCurveUniform, SlidesAtTheProbeDepthBelowTheTrueSurface) {
  const UniformCase c = GetParam();
  std::vector<double> e, k, depth, rms;
  for (const int seed : testing::kSeeds) {
    const UniformScan s = slide_uniform(c, seed);
    EXPECT_NEAR(s.e, 1.0, c.each_within) << "seed " << seed << ": median modulus against the local truth";
    EXPECT_NEAR(s.k, 1.0, c.each_within)
        << "seed " << seed << ": median stiffness against Hertz + Dimitriadis";
    e.push_back(s.e);
    k.push_back(s.k);
    depth.push_back(s.true_depth_mm);
    rms.push_back(s.reg.rms_mm);
  }
  std::printf(
      "continuous, %g kPa over %zu seeds: median E ratio %.4f, stiffness ratio %.4f, depth %.4f mm, "
      "contacts rms %.4f mm\n",
      c.modulus_kpa, e.size(), median(e), median(k), median(depth), median(rms));
  EXPECT_NEAR(median(depth), 0.5, 0.02) << "the readings' median depth past the true surface";
  EXPECT_NEAR(median(e), 1.0, c.median_within) << "median modulus against the local truth";
  EXPECT_NEAR(median(k), 1.0, c.median_within) << "median stiffness at 0.5 mm against Hertz + Dimitriadis";
  EXPECT_LT(median(rms), c.contacts_rms_mm) << "fitted contacts against the untouched surface";
}

INSTANTIATE_TEST_SUITE_P(Silicones, ContinuousCurveUniform,
                         ::testing::Values(UniformCase{30.0, 10.0, 0.04, 0.14, 0.07},
                                           UniformCase{90.0, 15.0, 0.03, 0.10, 0.025},
                                           UniformCase{200.0, 25.0, 0.03, 0.04, 0.015}),
                         [](const auto& info) {
                           return "E" + std::to_string(static_cast<int>(info.param.modulus_kpa)) + "kPa";
                         });

// The paper phantom, raster and continuous with the default settings (the raster's 2,106 probes
// take about a second of host time): the peak modulus over each ball (the largest grid point
// within 1.5 mm of its centre) and the background (the median of the grid points at least 4 mm
// beyond every ball's edge).
struct PaperModuli {
  std::vector<double> ball_ratio;  // continuous / raster peak, per ball
  double background_ratio = NAN;
};

PaperModuli paper_moduli(int seed) {
  std::string text = read_fixture("paper_phantom.toml");
  text = testing::with_seed(text, seed);
  ScanHarness raster(text);
  PaperModuli out;
  EXPECT_EQ(raster.run().end, ScanEnd::kComplete) << "seed " << seed;
  // The default registration (adaptive: a plane through a coarse lattice's edges and corner).
  ScanHarness continuous(edit(text, "strategy = \"raster\"", "strategy = \"continuous\""));
  const ScanResult rc = continuous.run();
  EXPECT_EQ(rc.end, ScanEnd::kComplete) << "seed " << seed << ": " << rc.failure;
  const RegistrationTruth reg = registration_truth(continuous);

  const auto balls = raster.world().inclusion_stage_xy_mm();
  const auto& inclusions = raster.world().config().phantom.inclusions;
  EXPECT_EQ(balls.size(), 3u);
  const auto score = [&](const std::vector<storage::SampleRecord>& samples) {
    struct Score {
      std::vector<double> peak_kpa;
      double background_kpa = NAN;
    } sc;
    sc.peak_kpa.assign(balls.size(), 0.0);
    std::vector<double> background;
    for (const auto& s : samples) {
      if (s.flags != 0 || !std::isfinite(s.modulus_kpa)) continue;
      bool far = true;
      for (std::size_t b = 0; b < balls.size(); ++b) {
        const double d = (Eigen::Vector2d(s.x_mm, s.y_mm) - balls[b]).norm();
        if (d <= 1.5) sc.peak_kpa[b] = std::max(sc.peak_kpa[b], s.modulus_kpa);
        if (d < 0.5 * inclusions[b].diameter_mm + 4.0) far = false;
      }
      if (far) background.push_back(s.modulus_kpa);
    }
    sc.background_kpa = median(background);
    return sc;
  };
  const auto r = score(raster.samples());
  const auto c = score(continuous_samples(continuous));
  std::printf(
      "seed %2d, paper phantom: registration %.1f s, %d contacts %.4f mm rms from the true surface (mean "
      "%+.4f)",
      seed, rc.registration_s, reg.contacts, reg.rms_mm, reg.mean_mm);
  for (std::size_t b = 0; b < balls.size(); ++b) {
    out.ball_ratio.push_back(c.peak_kpa[b] / r.peak_kpa[b]);
    std::printf("; ball %.2f mm %.1f / %.1f kPa (%.3f)", inclusions[b].diameter_mm, c.peak_kpa[b],
                r.peak_kpa[b], out.ball_ratio.back());
  }
  out.background_ratio = c.background_kpa / r.background_kpa;
  std::printf("; background %.1f / %.1f kPa (%.3f)\n", c.background_kpa, r.background_kpa,
              out.background_ratio);
  return out;
}

// Over a ball the two are different estimates of a non-Hertzian contact (the raster's E is
// fitted to the curve's shape over its stroke at the surface through its contacts,
// stiffness_surface.hpp; the line's is the one that gives its force at the one depth below its
// registered plane); one scan's draw moves its ratios by several per cent, so the test holds the
// median over 10 seeds to the 10 % (balls) and 3 % (background), and each seed to 20 %
// and 8 %.
//
// Measured (median over the seeds, range): the continuous peaks 0.955 (0.904 to 1.016), 0.972
// (0.874 to 1.027) and 0.957 (0.837 to 1.066) of the raster's for the 6.34, 9.51 and 12.69 mm
// balls, the background 1.014 (0.952 to 1.067). What moves a seed is the registration's plane,
// through 8 contacts: its mean error against the true surface goes with the ratios (seed 2: 0.014
// mm high, the lines shallower, 0.84 to 0.95; seed 4: 0.016 mm deep, 1.02 to 1.07). With the
// raster's curves read each at its own contact the continuous peaks of seed 7 read 0.85 to 0.87
// of the raster's (those contacts lie 0.06 to 0.11 mm deep over the balls); with the threshold
// crossings as the surface 1.63 to 1.99.
TEST(ContinuousCurvePaper, ModuliAgreeWithTheRastersOverTheBallsAndTheBackground) {
  std::vector<std::vector<double>> per_ball(3);
  std::vector<double> background;
  for (const int seed : testing::kSeeds) {
    const PaperModuli m = paper_moduli(seed);
    ASSERT_EQ(m.ball_ratio.size(), per_ball.size());
    for (std::size_t b = 0; b < per_ball.size(); ++b) {
      EXPECT_NEAR(m.ball_ratio[b], 1.0, 0.20) << "seed " << seed << ", ball " << b;
      per_ball[b].push_back(m.ball_ratio[b]);
    }
    EXPECT_NEAR(m.background_ratio, 1.0, 0.08) << "seed " << seed;
    background.push_back(m.background_ratio);
  }
  for (std::size_t b = 0; b < per_ball.size(); ++b) {
    std::printf("ball %zu over %zu seeds: continuous / raster peak modulus %.3f\n", b, per_ball[b].size(),
                median(per_ball[b]));
    EXPECT_NEAR(median(per_ball[b]), 1.0, 0.10) << "ball " << b;
  }
  std::printf("background over %zu seeds: %.3f\n", background.size(), median(background));
  EXPECT_NEAR(median(background), 1.0, 0.03);
}

}  // namespace
}  // namespace palp::scan
