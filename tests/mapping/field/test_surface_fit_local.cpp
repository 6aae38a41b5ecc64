// FittedSurface on many points: local fits blended into one surface, whose memory grows
// linearly with the points (compared at n and 4n), which reproduces planes exactly, follows a
// curved surface as the single spline does, has the analytic gradient of its blend, and covers
// a hole in the lattice.

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "eigen_testing.hpp"
#include "expect_throws_message.hpp"
#include "palp/mapping/field/surface_fit.hpp"

namespace palp::field {
namespace {

// nx x ny points over [0, 90] x [0, 40] mm.
template <typename F>
std::vector<SurfacePoint> grid(F&& z, int nx, int ny) {
  std::vector<SurfacePoint> pts;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double x = 90.0 * i / (nx - 1);
      const double y = 40.0 * j / (ny - 1);
      pts.push_back({x, y, z(x, y)});
    }
  }
  return pts;
}

double tilted_plane(double x, double y) { return 24.0 + 0.14 * (x - 50.0) - 0.087 * (y - 20.0); }
double tilted_dome(double x, double y) {
  const double dx = (x - 45.0) / 40.0;
  const double dy = (y - 20.0) / 20.0;
  return tilted_plane(x, y) - 0.6 * std::exp(-(dx * dx + dy * dy));
}

// Local fits on a small set, so that the blend is exercised where a test stays quick.
constexpr SurfaceFitOptions kLocal{.single_fit_max_points = 20};

TEST(SurfaceFitLocal, TheFitsMemoryGrowsLinearlyWithThePoints) {
  const FittedSurface n = FittedSurface::fit(grid(tilted_dome, 50, 50));
  // No solve with more than a local fit's points, however many there are.
  ASSERT_LE(n.largest_solve_points(), kPatchMaxPoints);
  const FittedSurface four_n = FittedSurface::fit(grid(tilted_dome, 100, 100));
  ASSERT_LE(four_n.largest_solve_points(), kPatchMaxPoints);
  EXPECT_EQ(n.points(), 2500);
  EXPECT_EQ(four_n.points(), 10000);
  EXPECT_GT(n.patches(), 1);
  // Linear: four times the points keep about four times the numbers (a dense n x n solve
  // would hold sixteen times as much).
  const double ratio = static_cast<double>(four_n.stored_values()) / static_cast<double>(n.stored_values());
  EXPECT_GT(ratio, 3.5);
  EXPECT_LT(ratio, 4.5);
  EXPECT_LT(four_n.stored_values(), 40u * 10000u);
  // And the surface is still the one sampled.
  for (const FittedSurface* s : {&n, &four_n}) {
    double worst = 0.0;
    for (double x = 0.3; x <= 90.0; x += 1.7) {
      for (double y = 0.2; y <= 40.0; y += 1.3)
        worst = std::max(worst, std::abs(s->height_mm(x, y) - tilted_dome(x, y)));
    }
    // A micrometre: far below the contact search's own accuracy (0.08 mm).
    EXPECT_LT(worst, 1e-3) << s->points() << " points";
  }
}

TEST(SurfaceFitLocal, APlaneIsReproducedExactlyBlendedAndBeyondThePoints) {
  std::vector<SurfacePoint> pts = grid(tilted_plane, 14, 8);
  // A hole of 3 x 3 points: its tiles fit the nearest points around it.
  std::erase_if(
      pts, [](const SurfacePoint& p) { return p.x_mm > 30 && p.x_mm < 52 && p.y_mm > 10 && p.y_mm < 30; });
  ASSERT_LT(pts.size(), 112u);
  const FittedSurface s = FittedSurface::fit(pts, kLocal);
  EXPECT_GT(s.patches(), 4);
  EXPECT_EQ(s.kind(), SurfaceKind::kSpline);
  for (double x = -20.0; x <= 110.0; x += 3.3) {
    for (double y = -15.0; y <= 55.0; y += 2.9) {
      EXPECT_NEAR(s.height_mm(x, y), tilted_plane(x, y), 1e-9) << x << "," << y;
      EXPECT_MATRIX_NEAR(s.gradient(x, y), Eigen::Vector2d(0.14, -0.087), 1e-9) << x << "," << y;
    }
  }
  EXPECT_LT(s.residual_max_mm(), 1e-9);
}

TEST(SurfaceFitLocal, NoisyHeightsAreFollowedAsTheSingleSplineFollowsThem) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<SurfacePoint> pts = grid(tilted_dome, 19, 9);
  for (auto& p : pts) p.z_mm += noise(rng);
  const FittedSurface single = FittedSurface::fit(pts);
  const FittedSurface local = FittedSurface::fit(pts, kLocal);
  ASSERT_EQ(single.patches(), 1);
  ASSERT_GT(local.patches(), 10);
  const auto rms_error = [&](const FittedSurface& s) {
    double sum2 = 0.0;
    int count = 0;
    for (double x = 2.0; x <= 88.0; x += 2.0) {
      for (double y = 2.0; y <= 38.0; y += 2.0) {
        const double e = s.height_mm(x, y) - tilted_dome(x, y);
        sum2 += e * e;
        ++count;
      }
    }
    return std::sqrt(sum2 / count);
  };
  // Smoothed, not interpolated, and closer to the truth than the noise.
  EXPECT_GT(local.residual_rms_mm(), 0.3 * 0.02);
  EXPECT_LT(local.residual_rms_mm(), 1.2 * 0.02);
  EXPECT_LT(rms_error(local), 0.8 * 0.02);
  EXPECT_LT(rms_error(local), 1.5 * rms_error(single));
}

TEST(SurfaceFitLocal, TheBlendsGradientMatchesFiniteDifferences) {
  std::vector<SurfacePoint> pts = grid(tilted_dome, 19, 9);
  pts[40].z_mm += 0.05;  // a bump, so the local fits differ where they overlap
  const FittedSurface s = FittedSurface::fit(pts, kLocal);
  ASSERT_GT(s.patches(), 10);
  const double h = 1e-5;
  for (double x = -7.0; x <= 97.0; x += 2.3) {
    for (double y = -5.0; y <= 45.0; y += 1.9) {
      const Eigen::Vector2d fd((s.height_mm(x + h, y) - s.height_mm(x - h, y)) / (2 * h),
                               (s.height_mm(x, y + h) - s.height_mm(x, y - h)) / (2 * h));
      EXPECT_MATRIX_NEAR(s.gradient(x, y), fd, 1e-5) << "at " << x << ", " << y;
    }
  }
}

TEST(SurfaceFitLocal, ManyPointsOnOneLineFitTheirLine) {
  std::vector<SurfacePoint> pts;
  pts.reserve(1000);
  for (int i = 0; i < 1000; ++i) pts.push_back({0.1 * i, 30.0, 24.0 + 0.01 * i});
  const FittedSurface s = FittedSurface::fit(pts);
  EXPECT_EQ(s.kind(), SurfaceKind::kPlane);
  EXPECT_LE(s.largest_solve_points(), kPatchMaxPoints);
  EXPECT_NEAR(s.height_mm(55.0, 30.0), 29.5, 1e-9);
  EXPECT_MATRIX_NEAR(s.gradient(55.0, 80.0), Eigen::Vector2d(0.1, 0.0), 1e-9);
}

TEST(SurfaceFitLocal, TheSingleFitsLimitIsCheckedWithItsKey) {
  PALP_EXPECT_THROWS_MESSAGE((void)FittedSurface::fit(grid(tilted_plane, 4, 4), {.single_fit_max_points = 3}),
                             std::invalid_argument,
                             "surface_fit.single_fit_max_points = 3: must be at least 4");
}

}  // namespace
}  // namespace palp::field
