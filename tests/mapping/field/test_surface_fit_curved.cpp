// FittedSurface and segment_line on the curved samples the simulator makes (a cylinder and a
// dome of a few tens of mm): the contact heights of a registration's 10 mm lattice over a
// 28 x 20 mm region, and the surface and the lines' straight segments against the true shape.
// The stage Z at contact of a tip sphere of radius r over a top of radius R is a cylinder or a
// sphere of radius R + r: z = z0 + (R + r) - sqrt((R + r)^2 - rho^2).

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/field/surface_fit.hpp"

namespace palp::field {
namespace {

struct Curved {
  const char* name;
  bool dome;
  double radius_mm;
};

constexpr double kTipMm = 1.5;
constexpr double kX0 = 36.0, kY0 = 15.0, kW = 28.0, kH = 20.0;  // the region
constexpr double kCx = 50.0, kCy = 25.0;                        // the top's highest point

double contact_z(const Curved& c, double x, double y) {
  const double R = c.radius_mm + kTipMm;
  const double u = x - kCx, v = y - kCy;
  return 23.5 + R - std::sqrt(R * R - u * u - (c.dome ? v * v : 0.0));
}

// The registration's lattice: ceil(size / 10) equal intervals a side, edges included.
std::vector<SurfacePoint> lattice(const Curved& c, double noise_mm = 0.0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const int nx = static_cast<int>(std::ceil(kW / 10.0)), ny = static_cast<int>(std::ceil(kH / 10.0));
  std::vector<SurfacePoint> pts;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      const double x = kX0 + kW * i / nx, y = kY0 + kH * j / ny;
      pts.push_back({x, y, contact_z(c, x, y) + noise_mm * g(rng)});
    }
  }
  return pts;
}

class SurfaceFitCurved : public ::testing::TestWithParam<Curved> {};

// Before the quadratic trend the spline flattened towards the lattice's edges: 0.20 (40 mm
// cylinder), 0.30 (40 mm dome) and 0.19 mm (60 mm dome) off, against the 0.05 mm the lines'
// segments are held to.
TEST_P(SurfaceFitCurved, FollowsTheCurvatureOverTheWholeRegion) {
  const Curved c = GetParam();
  const auto pts = lattice(c);
  const FittedSurface f = FittedSurface::fit(pts);
  double worst = 0.0;
  for (double x = kX0; x <= kX0 + kW; x += 0.5)
    for (double y = kY0; y <= kY0 + kH; y += 0.5)
      worst = std::max(worst, std::abs(f.height_mm(x, y) - contact_z(c, x, y)));
  std::printf("%s: %zu lattice points, the fit at most %.4f mm from the true surface\n", c.name, pts.size(),
              worst);
  EXPECT_LT(worst, 0.04);
}

// The lines slid over it (along y, the paper rig's sliding axis, and along x), segmented at
// the default 0.05 mm on the fitted surface: each straight segment's depth below the TRUE
// surface, sampled every 0.1 mm, within 0.05 mm of the tolerance on top of the fit's own error.
TEST_P(SurfaceFitCurved, LinesSegmentedOnItKeepTheirDepthBelowTheTrueSurface) {
  const Curved c = GetParam();
  const FittedSurface f = FittedSurface::fit(lattice(c));
  const double depth = 0.5;
  double worst = 0.0;
  int segments = 0;
  const auto check = [&](double x0, double y0, double x1, double y1) {
    const auto w = segment_line(f, x0, y0, x1, y1, depth);
    segments += static_cast<int>(w.size()) - 1;
    for (std::size_t k = 0; k + 1 < w.size(); ++k) {
      const double len = std::hypot(w[k + 1].x_mm - w[k].x_mm, w[k + 1].y_mm - w[k].y_mm);
      const int steps = std::max(1, static_cast<int>(std::ceil(len / 0.1)));
      for (int s = 0; s <= steps; ++s) {
        const double t = static_cast<double>(s) / steps;
        const double x = w[k].x_mm + t * (w[k + 1].x_mm - w[k].x_mm);
        const double y = w[k].y_mm + t * (w[k + 1].y_mm - w[k].y_mm);
        const double z = w[k].z_mm + t * (w[k + 1].z_mm - w[k].z_mm);
        worst = std::max(worst, std::abs(z - contact_z(c, x, y) - depth));
      }
    }
  };
  for (double x = kX0; x <= kX0 + kW; x += 4.0) check(x, kY0, x, kY0 + kH);
  for (double y = kY0; y <= kY0 + kH; y += 4.0) check(kX0, y, kX0 + kW, y);
  std::printf("%s: %d segments, their depth at most %.4f mm off\n", c.name, segments, worst);
  EXPECT_LT(worst, 0.09);
}

INSTANTIATE_TEST_SUITE_P(Shapes, SurfaceFitCurved,
                         ::testing::Values(Curved{"Cylinder40", false, 40.0}, Curved{"Dome40", true, 40.0},
                                           Curved{"Dome60", true, 60.0}),
                         [](const auto& info) { return std::string(info.param.name); });

// Noisy contacts on a plane keep the linear trend's fit: the quadratic's three free terms
// would follow the noise (cross-validation chooses between the two).
TEST(SurfaceFitCurved, ANoisyPlaneIsFittedAsWellAsWithTheLinearTrend) {
  double sum = 0.0;
  const int trials = 40;
  for (int t = 0; t < trials; ++t) {
    std::mt19937 rng(static_cast<unsigned>(t));
    std::normal_distribution<double> g(0.0, 0.026);
    std::vector<SurfacePoint> pts;
    const auto plane = [](double x, double y) { return 23.5 + 0.03 * x - 0.02 * y; };
    for (int j = 0; j <= 3; ++j)
      for (int i = 0; i <= 8; ++i) pts.push_back({10.0 + 10.0 * i, 10.0 + 25.0 * j / 3, 0.0});
    for (auto& p : pts) p.z_mm = plane(p.x_mm, p.y_mm) + g(rng);
    const FittedSurface f = FittedSurface::fit(pts);
    double worst = 0.0;
    for (double x = 10.0; x <= 90.0; x += 1.0)
      for (double y = 10.0; y <= 35.0; y += 1.0)
        worst = std::max(worst, std::abs(f.height_mm(x, y) - plane(x, y)));
    sum += worst;
  }
  // Measured: 0.0181 mm with the linear trend alone, 0.0277 with the quadratic one always.
  EXPECT_LT(sum / trials, 0.021);
}

}  // namespace
}  // namespace palp::field
