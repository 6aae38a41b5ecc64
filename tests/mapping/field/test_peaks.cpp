#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "palp/core/config_error.hpp"
#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/peaks.hpp"
#include "synthetic_fields.hpp"

namespace palp::field {
namespace {

using testing::Bump;
using testing::FieldRecipe;
using testing::make_field;
using testing::three_bumps;

// The map a scan would produce: 1 mm samples, spline to 0.1 mm.
ScalarField interpolated(const FieldRecipe& r) { return upsample_bicubic(make_field(r), 0.1); }

TEST(Peaks, FindsThreeBumpsWithLocationAndSizeOrder) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const FieldRecipe r = three_bumps(seed);
    const std::vector<Peak> peaks = find_peaks(interpolated(r));
    ASSERT_EQ(peaks.size(), 3u) << "seed " << seed;
    for (const Bump& b : r.bumps) {
      const Peak* nearest = nullptr;
      double best = 1e9;
      for (const Peak& p : peaks) {
        const double d = std::hypot(p.x_mm - b.x_mm, p.y_mm - b.y_mm);
        if (d < best) best = d, nearest = &p;
      }
      ASSERT_NE(nearest, nullptr);
      EXPECT_LT(best, 0.2) << "bump at " << b.x_mm << ", " << b.y_mm << " seed " << seed;
      // Detection smooths by a Gaussian of s = 1 mm: the bump becomes a Gaussian of variance
      // sigma^2 + s^2 and height A sigma^2 / (sigma^2 + s^2). Its half-height region is the FWHM
      // circle, diameter 2 sqrt(2 ln 2) sqrt(sigma^2 + s^2).
      const double s2 = std::pow(PeakOptions{}.smoothing_mm, 2);
      const double width = std::sqrt(b.sigma_mm * b.sigma_mm + s2);
      EXPECT_NEAR(nearest->diameter_mm, 2.0 * std::sqrt(2.0 * std::log(2.0)) * width, 0.1 * 2.355 * width);
      const double height = b.amplitude_n_per_mm * b.sigma_mm * b.sigma_mm / (width * width);
      EXPECT_NEAR(nearest->prominence_n_per_mm, height, 0.15 * height);
      // The stiffness is the unsmoothed map's: background plus (nearly) the full amplitude.
      EXPECT_NEAR(nearest->stiffness_n_per_mm, 0.2 + b.amplitude_n_per_mm, 0.1);
      EXPECT_NEAR(nearest->area_mm2, std::numbers::pi * std::pow(0.5 * nearest->diameter_mm, 2), 1e-9);
    }
    // Ranked by width: sort the peaks by x (bumps are placed left to right in growing width).
    std::vector<Peak> by_x = peaks;
    std::sort(by_x.begin(), by_x.end(), [](const Peak& a, const Peak& b) { return a.x_mm < b.x_mm; });
    EXPECT_LT(by_x[0].diameter_mm, by_x[1].diameter_mm);
    EXPECT_LT(by_x[1].diameter_mm, by_x[2].diameter_mm);
    // Strongest first.
    EXPECT_GE(peaks[0].prominence_n_per_mm, peaks[1].prominence_n_per_mm);
    EXPECT_GE(peaks[1].prominence_n_per_mm, peaks[2].prominence_n_per_mm);
  }
}

TEST(Peaks, FlatToppedNoisyBumpIsLocatedAtItsCentre) {
  // A saturated inclusion (a plateau 5 mm across) under texture and 3 % sensor noise: the
  // maximum sample lands anywhere on the plateau, the fit over the top finds the centre.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    FieldRecipe r;
    r.seed = seed;
    r.noise_fraction = 0.03;
    ScalarField f = make_field(r);
    const double cx = 41.3, cy = 12.6;
    for (int iy = 0; iy < f.geometry.ny; ++iy) {
      for (int ix = 0; ix < f.geometry.nx; ++ix) {
        const double d2 = std::pow(f.geometry.x_mm(ix) - cx, 2) + std::pow(f.geometry.y_mm(iy) - cy, 2);
        f.at(ix, iy) += 0.6 * std::min(1.0, 1.5 * std::exp(-d2 / (2.0 * 9.0)));
      }
    }
    const std::vector<Peak> peaks = find_peaks(upsample_bicubic(f, 0.1));
    ASSERT_EQ(peaks.size(), 1u) << "seed " << seed;
    EXPECT_LT(std::hypot(peaks[0].x_mm - cx, peaks[0].y_mm - cy), 0.3)
        << "seed " << seed << " at " << peaks[0].x_mm << ", " << peaks[0].y_mm;
  }
}

TEST(Peaks, NoiseAloneGivesNoPeak) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    FieldRecipe r;
    r.seed = seed;
    r.texture_fraction = 0.03 + 0.01 * (seed % 3);
    r.noise_fraction = 0.01 + 0.01 * (seed % 4);
    EXPECT_TRUE(find_peaks(interpolated(r)).empty()) << "seed " << seed;
  }
  // Pure white noise, no texture, at 10 % of the background.
  FieldRecipe white;
  white.texture_fraction = 0.0;
  white.noise_fraction = 0.10;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    white.seed = seed;
    EXPECT_TRUE(find_peaks(interpolated(white)).empty()) << "white noise seed " << seed;
  }
}

TEST(Peaks, RoughInclusionIsOnePeakAtTheDetectionScale) {
  // An inclusion whose top is as rough as the probe spacing (every grid point +-25 % of the
  // bump's height): one peak at the default detection scale, many without smoothing.
  FieldRecipe r = three_bumps(3);
  r.bumps = {{40.0, 12.0, 0.4, 3.0}};
  ScalarField f = make_field(r);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int iy = 0; iy < f.geometry.ny; ++iy) {
    for (int ix = 0; ix < f.geometry.nx; ++ix) {
      if (std::hypot(ix - 40.0, iy - 12.0) < 5.0) f.at(ix, iy) += u(rng);
    }
  }
  const ScalarField map = upsample_bicubic(f, 0.1);
  const std::vector<Peak> peaks = find_peaks(map);
  ASSERT_EQ(peaks.size(), 1u);
  EXPECT_LT(std::hypot(peaks[0].x_mm - 40.0, peaks[0].y_mm - 12.0), 0.5);
  EXPECT_GT(find_peaks(map, PeakOptions{.smoothing_mm = 0.0}).size(), 1u);
}

TEST(Peaks, ConstantFieldGivesNoPeak) {
  const ScalarField flat(FieldGeometry{50, 20, 0.0, 0.0, 0.1}, 0.25);
  EXPECT_TRUE(find_peaks(flat).empty());
}

TEST(Peaks, RampRunningOutOfTheRegionIsNoPeak) {
  FieldRecipe r;
  r.noise_fraction = 0.0;
  r.texture_fraction = 0.0;
  ScalarField f = make_field(r);
  for (int iy = 0; iy < f.geometry.ny; ++iy) {
    // Stiffening steeply towards the right edge (a thinning sample), flat elsewhere.
    for (int ix = 0; ix < f.geometry.nx; ++ix)
      f.at(ix, iy) += 0.3 * std::exp((f.geometry.x_mm(ix) - 80.0) / 3.0);
  }
  EXPECT_TRUE(find_peaks(upsample_bicubic(f, 0.1)).empty());
  PeakOptions keep_edges;
  keep_edges.exclude_edge_peaks = false;
  EXPECT_EQ(find_peaks(upsample_bicubic(f, 0.1), keep_edges).size(), 1u);
}

TEST(Peaks, ProminenceOfAShoulderIsMeasuredFromItsSaddle) {
  // A small bump on the flank of a big one: its prominence is its height above the saddle
  // between them, much less than its height above the background.
  FieldRecipe r;
  r.noise_fraction = 0.0;
  r.texture_fraction = 0.0;
  r.bumps = {{30.0, 12.0, 1.0, 3.0}, {38.0, 12.0, 0.4, 1.5}};
  const std::vector<Peak> all = find_peaks(
      interpolated(r),
      PeakOptions{.smoothing_mm = 0.0, .min_prominence_fraction = 0.0, .min_prominence_n_per_mm = 0.05});
  ASSERT_EQ(all.size(), 2u);
  EXPECT_NEAR(all[0].x_mm, 30.0, 0.2);
  EXPECT_NEAR(all[0].prominence_n_per_mm, 1.0, 0.05);
  EXPECT_NEAR(all[1].x_mm, 38.0, 0.3);
  EXPECT_LT(all[1].prominence_n_per_mm, 0.35);
  EXPECT_GT(all[1].stiffness_n_per_mm - 0.2, 0.4);
}

TEST(Peaks, ThresholdsAreParameters) {
  FieldRecipe r;
  r.noise_fraction = 0.0;
  r.texture_fraction = 0.0;
  r.bumps = {{40.0, 12.0, 0.1, 2.0}};  // +50 % of the background
  EXPECT_EQ(find_peaks(interpolated(r)).size(), 1u);
  EXPECT_TRUE(find_peaks(interpolated(r), PeakOptions{.min_prominence_fraction = 0.6}).empty());
  EXPECT_TRUE(find_peaks(interpolated(r), PeakOptions{.min_prominence_n_per_mm = 0.2}).empty());
  EXPECT_TRUE(find_peaks(interpolated(three_bumps()), PeakOptions{.max_peaks = 0}).empty());
  EXPECT_EQ(find_peaks(interpolated(three_bumps()), PeakOptions{.max_peaks = 2}).size(), 2u);
}

TEST(Peaks, BackgroundIsRobustToInclusions) {
  const ScalarField f = interpolated(three_bumps());
  const Background bg = estimate_background(f, 5.0);
  EXPECT_NEAR(bg.median_n_per_mm, 0.2, 0.02);
  EXPECT_LT(bg.sigma_mad_n_per_mm, 0.02);
  EXPECT_NEAR(bg.threshold_n_per_mm, bg.median_n_per_mm + 5.0 * bg.sigma_mad_n_per_mm, 1e-12);
}

TEST(Peaks, RejectsBadOptionsAndMaps) {
  const ScalarField f = interpolated(three_bumps());
  EXPECT_THROW((void)find_peaks(f, PeakOptions{.smoothing_mm = -1.0}), core::ConfigError);
  EXPECT_THROW((void)find_peaks(f, PeakOptions{.background_k_mad = -1.0}), core::ConfigError);
  EXPECT_THROW((void)find_peaks(f, PeakOptions{.min_prominence_fraction = std::nan("")}), core::ConfigError);
  ScalarField bad = f;
  bad.values[10] = std::nan("");
  EXPECT_THROW((void)find_peaks(bad), std::invalid_argument);
}

}  // namespace
}  // namespace palp::field
