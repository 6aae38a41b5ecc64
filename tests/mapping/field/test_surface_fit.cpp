// FittedSurface: planes recovered exactly by both kinds, a tilted and curved surface within
// a tolerance, noisy heights smoothed to about their noise, the analytic gradient against
// finite differences, and bad input refused with the offending value.

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "eigen_testing.hpp"
#include "palp/mapping/field/surface_fit.hpp"

namespace palp::field {
namespace {

using ::testing::HasSubstr;

// A 10 x 5 lattice at 10 mm over [20, 110] x [5, 45], the registration's default step.
template <typename F>
std::vector<SurfacePoint> lattice(F&& z, int nx = 10, int ny = 5, double step = 10.0) {
  std::vector<SurfacePoint> pts;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double x = 20.0 + step * i;
      const double y = 5.0 + step * j;
      pts.push_back({x, y, z(x, y)});
    }
  }
  return pts;
}

double tilted_plane(double x, double y) { return 24.0 + 0.14 * (x - 50.0) - 0.087 * (y - 20.0); }
// Tilted, with a gentle dome of 0.6 mm over the lattice (a bulging sample).
double tilted_dome(double x, double y) {
  const double dx = (x - 65.0) / 60.0;
  const double dy = (y - 25.0) / 30.0;
  return tilted_plane(x, y) - 0.6 * std::exp(-(dx * dx + dy * dy));
}

TEST(SurfaceFit, AFewPointsGiveTheirPlaneExactly) {
  const std::vector<SurfacePoint> pts{{0, 0, tilted_plane(0, 0)},
                                      {30, 0, tilted_plane(30, 0)},
                                      {0, 20, tilted_plane(0, 20)},
                                      {30, 20, tilted_plane(30, 20)}};
  const FittedSurface s = FittedSurface::fit(pts);
  EXPECT_EQ(s.kind(), SurfaceKind::kPlane);
  EXPECT_STREQ(to_string(s.kind()), "plane");
  EXPECT_EQ(s.points(), 4);
  EXPECT_NEAR(s.height_mm(12.0, -7.0), tilted_plane(12.0, -7.0), 1e-10);
  EXPECT_MATRIX_NEAR(s.gradient(3.0, 4.0), Eigen::Vector2d(0.14, -0.087), 1e-12);
  EXPECT_LT(s.residual_max_mm(), 1e-12);
}

TEST(SurfaceFit, TheSplineReproducesAPlane) {
  const FittedSurface s = FittedSurface::fit(lattice(tilted_plane));
  EXPECT_EQ(s.kind(), SurfaceKind::kSpline);
  EXPECT_STREQ(to_string(s.kind()), "spline");
  EXPECT_EQ(s.points(), 50);
  for (double x = 15.0; x <= 115.0; x += 3.7) {
    for (double y = 0.0; y <= 50.0; y += 2.9)
      EXPECT_NEAR(s.height_mm(x, y), tilted_plane(x, y), 1e-9) << x << "," << y;
  }
  EXPECT_MATRIX_NEAR(s.gradient(47.0, 13.0), Eigen::Vector2d(0.14, -0.087), 1e-9);
  EXPECT_LT(s.residual_rms_mm(), 1e-9);
}

TEST(SurfaceFit, ATiltedCurvedSurfaceIsFollowedBetweenTheLatticePoints) {
  const FittedSurface s = FittedSurface::fit(lattice(tilted_dome));
  ASSERT_EQ(s.kind(), SurfaceKind::kSpline);
  double worst = 0.0;
  for (double x = 20.0; x <= 110.0; x += 1.0) {
    for (double y = 5.0; y <= 45.0; y += 1.0)
      worst = std::max(worst, std::abs(s.height_mm(x, y) - tilted_dome(x, y)));
  }
  // Between points 10 mm apart the dome's curvature (about 0.6 * 2 / 30^2 per mm) leaves a
  // few micrometres; a plane through the same points is off by a tenth of a millimetre.
  EXPECT_LT(worst, 0.01);
  const std::vector<SurfacePoint> pts = lattice(tilted_dome);
  const FittedSurface plane = FittedSurface::fit(pts, {.min_spline_points = 51});
  EXPECT_EQ(plane.kind(), SurfaceKind::kPlane);
  EXPECT_GT(plane.residual_max_mm(), 0.1) << "the dome must be more than a plane";
}

TEST(SurfaceFit, NoisyHeightsAreSmoothedToAboutTheirNoise) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<SurfacePoint> pts = lattice(tilted_dome, 14, 8, 7.0);
  for (auto& p : pts) p.z_mm += noise(rng);
  const FittedSurface s = FittedSurface::fit(pts);
  ASSERT_EQ(s.kind(), SurfaceKind::kSpline);
  // Not interpolated (the residual would be 0) and not worse than the noise.
  EXPECT_GT(s.residual_rms_mm(), 0.5 * 0.02);
  EXPECT_LT(s.residual_rms_mm(), 1.2 * 0.02);
  EXPECT_GT(s.residual_max_mm(), s.residual_rms_mm());
  EXPECT_GT(s.smoothing(), 0.0);
  // And the surface is closer to the truth than the noise.
  double sum2 = 0.0;
  int count = 0;
  for (double x = 25.0; x <= 105.0; x += 2.0) {
    for (double y = 10.0; y <= 50.0; y += 2.0) {
      const double e = s.height_mm(x, y) - tilted_dome(x, y);
      sum2 += e * e;
      ++count;
    }
  }
  EXPECT_LT(std::sqrt(sum2 / count), 0.6 * 0.02);
}

TEST(SurfaceFit, TheGradientMatchesFiniteDifferences) {
  std::vector<SurfacePoint> pts = lattice(tilted_dome);
  pts[7].z_mm += 0.05;  // a bump, so the kernel terms carry real weight
  const FittedSurface s = FittedSurface::fit(pts);
  ASSERT_EQ(s.kind(), SurfaceKind::kSpline);
  const double h = 1e-5;
  // Off and on the lattice points (where the kernel's log r term is at its limit).
  for (const auto& [x, y] : {std::pair{33.3, 17.1}, {90.0, 25.0}, {20.0, 5.0}, {112.0, 47.5}, {70.0, 6.0}}) {
    const Eigen::Vector2d fd((s.height_mm(x + h, y) - s.height_mm(x - h, y)) / (2 * h),
                             (s.height_mm(x, y + h) - s.height_mm(x, y - h)) / (2 * h));
    EXPECT_MATRIX_NEAR(s.gradient(x, y), fd, 1e-6) << "at " << x << ", " << y;
    const Eigen::Vector3d n = s.normal_S(x, y);
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);
    EXPECT_MATRIX_NEAR(n, Eigen::Vector3d(-fd(0), -fd(1), 1.0).normalized(), 1e-6);
  }
}

TEST(SurfaceFit, ALevelSampleHasTheNormalAlongZ) {
  const FittedSurface s = FittedSurface::fit(lattice([](double, double) { return 24.0; }));
  EXPECT_MATRIX_NEAR(s.normal_S(50.0, 20.0), Eigen::Vector3d(0, 0, 1), 1e-12);
}

TEST(SurfaceFit, CollinearPointsFitTheirLineLevelAcrossIt) {
  // One lattice row (a region of zero height): the slope along it is known, across it not.
  std::vector<SurfacePoint> pts;
  pts.reserve(10);
  for (int i = 0; i < 10; ++i) pts.push_back({20.0 + 10.0 * i, 30.0, 24.0 + 0.1 * i});
  const FittedSurface s = FittedSurface::fit(pts);
  EXPECT_EQ(s.kind(), SurfaceKind::kPlane);
  EXPECT_NEAR(s.height_mm(55.0, 30.0), 24.35, 1e-9);
  EXPECT_MATRIX_NEAR(s.gradient(55.0, 80.0), Eigen::Vector2d(0.01, 0.0), 1e-9);
  // All points at one place: their mean height.
  const std::vector<SurfacePoint> same{{5, 5, 1.0}, {5, 5, 2.0}, {5, 5, 3.0}};
  const FittedSurface m = FittedSurface::fit(same);
  EXPECT_NEAR(m.height_mm(9.0, -3.0), 2.0, 1e-12);
  EXPECT_NEAR(m.residual_max_mm(), 1.0, 1e-12);
}

std::string message_of(const std::vector<SurfacePoint>& pts, const SurfaceFitOptions& options = {}) {
  try {
    (void)FittedSurface::fit(pts, options);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(SurfaceFit, BadInputIsRefusedWithTheOffendingValue) {
  EXPECT_THAT(message_of({{0, 0, 1}, {1, 0, 1}}), HasSubstr("2 points"))
      << message_of({{0, 0, 1}, {1, 0, 1}});
  EXPECT_THAT(message_of({}), HasSubstr("0 points"));
  std::vector<SurfacePoint> pts = lattice(tilted_plane);
  pts[3].z_mm = std::nan("");
  const std::string nan = message_of(pts);
  EXPECT_THAT(nan, HasSubstr("point 3"));
  EXPECT_THAT(nan, HasSubstr("z_mm = nan"));
  pts[3].z_mm = 1.0;
  pts[5].x_mm = INFINITY;
  const std::string inf = message_of(pts);
  EXPECT_THAT(inf, HasSubstr("point 5: x_mm = inf"));
  const std::string opt = message_of(lattice(tilted_plane), {.min_spline_points = 3});
  EXPECT_THAT(opt, HasSubstr("surface_fit.min_spline_points = 3"));
}

}  // namespace
}  // namespace palp::field
