// The peak finder's default thresholds on the simulator's own phantom model (ground-truth
// stiffness of the paper's strip, sampled on the scan's 1 mm grid, plus white sensor noise), the
// inputs the end-to-end acceptance will see: three balls found within 0.5 mm and ranked by size,
// a uniform strip giving none, a tilted strip behaving like the flat one.

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "palp/devices/sim/phantom.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "scratch_dir.hpp"

namespace palp::scan {
namespace {

using devices::sim::InclusionConfig;
using devices::sim::Phantom;
using devices::sim::PhantomConfig;

constexpr double kTipRadiusM = 1.5e-3;
constexpr double kDepthM = 0.5e-3;

PhantomConfig paper_strip(std::uint64_t seed, bool with_balls, double tilt_x_deg = 0.0,
                          double tilt_y_deg = 0.0) {
  PhantomConfig c;
  c.modulus_field.seed = seed;
  c.tilt_x_deg = tilt_x_deg;
  c.tilt_y_deg = tilt_y_deg;
  if (with_balls) {
    c.inclusions = {InclusionConfig{20.0, 17.5, 6.34, 0.5}, InclusionConfig{45.0, 17.5, 9.51, 0.5},
                    InclusionConfig{70.0, 17.5, 12.69, 0.5}};
  }
  return c;
}

// The fixture's region, K [5, 85] x [5, 30] at 1 mm, with noise_fraction of the median as white
// sensor noise.
field::StiffnessMap scan(const Phantom& phantom, double noise_fraction, unsigned seed) {
  const field::FieldGeometry g{81, 26, 5.0, 5.0, 1.0};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double background = phantom.stiffness_n_per_m(0.0025, 0.0025, kDepthM, kTipRadiusM) / 1000.0;
  std::vector<field::GridRecord> records;
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      const double k =
          phantom.stiffness_n_per_m(g.x_mm(ix) / 1000.0, g.y_mm(iy) / 1000.0, kDepthM, kTipRadiusM) / 1000.0;
      records.push_back({ix, iy, k + noise_fraction * background * noise(rng), false});
    }
  }
  return field::build_stiffness_map(field::StiffnessGrid::from_records(g, records));
}

void expect_three_balls(const field::StiffnessMap& map, const Phantom& phantom, const std::string& what,
                        double tolerance_mm) {
  ASSERT_EQ(map.peaks.size(), 3u) << what;
  std::vector<double> diameters;
  for (const auto& ball : phantom.config().inclusions) {
    double best = 1e9;
    double diameter = 0.0;
    for (const field::Peak& p : map.peaks) {
      const double d = std::hypot(p.x_mm - ball.x_mm, p.y_mm - ball.y_mm);
      if (d < best) best = d, diameter = p.diameter_mm;
    }
    EXPECT_LT(best, tolerance_mm) << what << ": ball of " << ball.diameter_mm << " mm";
    diameters.push_back(diameter);
  }
  EXPECT_LT(diameters[0], diameters[1]) << what;
  EXPECT_LT(diameters[1], diameters[2]) << what;
}

TEST(PeaksOnSimulatedPhantom, PaperStripGivesThreeRankedPeaks) {
  for (const double noise : {0.0, 0.03, 0.08}) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const Phantom phantom(paper_strip(seed, true));
      expect_three_balls(scan(phantom, noise, seed), phantom,
                         "noise " + std::to_string(noise) + " seed " + std::to_string(seed), 0.3);
    }
  }
}

TEST(PeaksOnSimulatedPhantom, MapFilesOfThePaperStrip) {
  const field::StiffnessMap map = scan(Phantom(paper_strip(1, true)), 0.03, 1);
  field::HeatmapOptions options;
  options.title = field::map_title("paper phantom (simulated truth + 3 % noise)", "0", "2026-01-01");
  const ::palp::testing::ScratchDir scratch;
  const field::MapFiles files = field::write_map_files(map, scratch / "palp_paper_strip.png", options);
  const cv::Mat img = cv::imread(files.image.string());
  EXPECT_EQ(img.size(), field::heatmap_layout(map.field.geometry, options).image);
}

TEST(PeaksOnSimulatedPhantom, UniformStripGivesNone) {
  for (const double noise : {0.0, 0.03, 0.08}) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const Phantom phantom(paper_strip(seed, false));
      EXPECT_TRUE(scan(phantom, noise, seed).peaks.empty()) << "noise " << noise << " seed " << seed;
    }
  }
}

TEST(PeaksOnSimulatedPhantom, TiltedStripBehavesLikeTheFlatOne) {
  // The fixture's 3 deg x, 2 deg y. The simulator measures the layer over a ball vertically, so
  // its thinnest point (the stiffness maximum) moves off the ball's axis by R_b tan(tilt), about
  // 0.4 mm for the largest ball: the acceptance's 0.5 mm is the tolerance here.
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Phantom phantom(paper_strip(seed, true, 3.0, 2.0));
    expect_three_balls(scan(phantom, 0.03, seed), phantom, "tilted, seed " + std::to_string(seed), 0.5);
    EXPECT_TRUE(scan(Phantom(paper_strip(seed, false, 3.0, 2.0)), 0.03, seed).peaks.empty())
        << "seed " << seed;
  }
}

}  // namespace
}  // namespace palp::scan
