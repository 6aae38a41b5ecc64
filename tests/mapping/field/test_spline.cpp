#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

#include "palp/mapping/field/bicubic_spline.hpp"

namespace palp::field {
namespace {

ScalarField random_grid(const FieldGeometry& g, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  ScalarField f(g);
  for (double& v : f.values) v = u(rng);
  return f;
}

// p(x, y) = sum a_ij x^i y^j, i, j <= 3.
struct Bicubic {
  std::array<std::array<double, 4>, 4> a{};
  [[nodiscard]] double operator()(double x, double y) const {
    double s = 0.0;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) s += a[i][j] * std::pow(x, i) * std::pow(y, j);
    }
    return s;
  }
};

Bicubic random_bicubic(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Bicubic p;
  for (auto& row : p.a) {
    for (double& c : row) c = u(rng);
  }
  return p;
}

ScalarField sample(const FieldGeometry& g, const Bicubic& p) {
  ScalarField f(g);
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) f.at(ix, iy) = p(g.x_mm(ix), g.y_mm(iy));
  }
  return f;
}

TEST(BicubicSpline, InterpolatesTheGridValuesExactly) {
  const FieldGeometry g{17, 9, 3.0, -4.0, 1.0};
  const ScalarField grid = random_grid(g, 7);
  const BicubicSpline spline(grid);
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix)
      EXPECT_NEAR(spline.value(g.x_mm(ix), g.y_mm(iy)), grid.at(ix, iy), 1e-12);
  }
  // The upsampled field at the knots (every 10th sample at 0.1 mm).
  const ScalarField fine = upsample_bicubic(grid, 0.1);
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) EXPECT_NEAR(fine.at(10 * ix, 10 * iy), grid.at(ix, iy), 1e-12);
  }
}

TEST(BicubicSpline, ReproducesABicubicPolynomial) {
  // Coordinates around 0 keep the polynomial's values O(10^3), so 1e-9 is a relative 1e-12.
  const FieldGeometry g{11, 8, -5.0, -3.0, 1.0};
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Bicubic p = random_bicubic(seed);
    const BicubicSpline spline(sample(g, p));
    std::mt19937 rng(seed + 100);
    std::uniform_real_distribution<double> ux(-5.0, 5.0), uy(-3.0, 4.0);
    for (int k = 0; k < 200; ++k) {
      const double x = ux(rng), y = uy(rng);
      EXPECT_NEAR(spline.value(x, y), p(x, y), 1e-9) << "at " << x << ", " << y;
    }
    const ScalarField fine = upsample_bicubic(sample(g, p), 0.1);
    ASSERT_EQ(fine.geometry.nx, 101);
    ASSERT_EQ(fine.geometry.ny, 71);
    double worst = 0.0;
    for (int iy = 0; iy < fine.geometry.ny; ++iy) {
      for (int ix = 0; ix < fine.geometry.nx; ++ix) {
        worst =
            std::max(worst, std::abs(fine.at(ix, iy) - p(fine.geometry.x_mm(ix), fine.geometry.y_mm(iy))));
      }
    }
    EXPECT_LT(worst, 1e-9);
  }
}

TEST(BicubicSpline, DerivativesOfABicubicAreExact) {
  const FieldGeometry g{6, 5, 0.0, 0.0, 1.0};
  const Bicubic p = random_bicubic(11);
  const BicubicSpline spline(sample(g, p));
  const double x = 2.37, y = 1.61;
  // d2p/dxdy by hand from the coefficients.
  double pxy = 0.0;
  for (int i = 1; i < 4; ++i) {
    for (int j = 1; j < 4; ++j) pxy += p.a[i][j] * i * j * std::pow(x, i - 1) * std::pow(y, j - 1);
  }
  EXPECT_NEAR(spline.derivative(x, y, 1, 1), pxy, 1e-9);
  // d3p/dx3 = 6 sum_j a_3j y^j.
  double pxxx = 0.0;
  for (int j = 0; j < 4; ++j) pxxx += 6.0 * p.a[3][j] * std::pow(y, j);
  EXPECT_NEAR(spline.derivative(x, y, 3, 0), pxxx, 1e-8);
  // First derivative against a central difference.
  const double h = 1e-6;
  EXPECT_NEAR(spline.derivative(x, y, 1, 0), (spline.value(x + h, y) - spline.value(x - h, y)) / (2 * h),
              1e-6);
}

TEST(BicubicSpline, FirstAndSecondDerivativesAreContinuousAcrossKnots) {
  const FieldGeometry g{10, 8, 0.0, 0.0, 1.0};
  const BicubicSpline spline(random_grid(g, 3));
  const double e = 1e-9;
  double third_jump = 0.0;
  for (int k = 1; k + 1 < g.nx; ++k) {
    const double x = k, y = 3.3;
    for (int order = 0; order <= 2; ++order) {
      EXPECT_NEAR(spline.derivative(x - e, y, order, 0), spline.derivative(x + e, y, order, 0), 1e-6)
          << "d^" << order << "/dx^" << order << " at knot x = " << x;
      EXPECT_NEAR(spline.derivative(x - e, y, order, 1), spline.derivative(x + e, y, order, 1), 1e-6);
    }
    third_jump =
        std::max(third_jump, std::abs(spline.derivative(x - e, y, 3, 0) - spline.derivative(x + e, y, 3, 0)));
  }
  for (int k = 1; k + 1 < g.ny; ++k) {
    const double x = 4.7, y = k;
    for (int order = 0; order <= 2; ++order) {
      EXPECT_NEAR(spline.derivative(x, y - e, 0, order), spline.derivative(x, y + e, 0, order), 1e-6)
          << "d^" << order << "/dy^" << order << " at knot y = " << y;
    }
  }
  // A piecewise cubic, not one polynomial: the third derivative does jump at interior knots.
  EXPECT_GT(third_jump, 1e-3);
  // ...except at the not-a-knot knots (second and second-to-last).
  EXPECT_NEAR(spline.derivative(1 - e, 3.3, 3, 0), spline.derivative(1 + e, 3.3, 3, 0), 1e-5);
  EXPECT_NEAR(spline.derivative(8 - e, 3.3, 3, 0), spline.derivative(8 + e, 3.3, 3, 0), 1e-5);
}

TEST(BicubicSpline, UpsamplerAgreesWithPointEvaluation) {
  const FieldGeometry g{13, 7, 100.0, 50.0, 1.0};
  const ScalarField grid = random_grid(g, 5);
  const BicubicSpline spline(grid);
  SplineUpsampler up(g, 0.25);
  ScalarField fine;
  up.upsample(grid, fine);
  ASSERT_EQ(fine.geometry.nx, 49);
  ASSERT_EQ(fine.geometry.ny, 25);
  EXPECT_DOUBLE_EQ(fine.geometry.step_mm, 0.25);
  for (int iy = 0; iy < fine.geometry.ny; iy += 3) {
    for (int ix = 0; ix < fine.geometry.nx; ix += 5) {
      EXPECT_NEAR(fine.at(ix, iy), spline.value(fine.geometry.x_mm(ix), fine.geometry.y_mm(iy)), 1e-12);
    }
  }
  // The same upsampler serves a second map of the same grid.
  ScalarField other = grid;
  for (double& v : other.values) v *= 2.0;
  up.upsample(other, fine);
  EXPECT_NEAR(fine.at(7, 9), 2.0 * spline.value(fine.geometry.x_mm(7), fine.geometry.y_mm(9)), 1e-12);
}

TEST(BicubicSpline, ScanSizedGridGivesTheDocumentedOutputSize) {
  const SplineUpsampler up(FieldGeometry{81, 26, 0.0, 0.0, 1.0}, 0.1);
  EXPECT_EQ(up.output_geometry().nx, 801);
  EXPECT_EQ(up.output_geometry().ny, 251);
}

TEST(CubicSplineAxis, ShortAxesFallBackToLowerDegree) {
  // 3 knots: the interpolating parabola; 2 knots: the line; 1 knot: the constant.
  const double parabola[3] = {1.0, 0.0, 1.0};  // (x - 1)^2
  double m[3];
  const CubicSplineAxis three(3, 1.0, 0.5);
  three.slopes(parabola, m);
  double out[5];
  three.evaluate(parabola, m, out);
  EXPECT_NEAR(out[1], 0.25, 1e-12);
  EXPECT_NEAR(out[3], 0.25, 1e-12);
  const double line[2] = {1.0, 3.0};
  const CubicSplineAxis two(2, 2.0, 0.5);
  two.slopes(line, m);
  two.evaluate(line, m, out);
  EXPECT_NEAR(out[1], 1.5, 1e-12);
  const FieldGeometry g{1, 1, 0.0, 0.0, 1.0};
  ScalarField one(g, 0.7);
  EXPECT_DOUBLE_EQ(upsample_bicubic(one, 0.1).values.at(0), 0.7);
}

TEST(BicubicSpline, RejectsBadArguments) {
  EXPECT_THROW(CubicSplineAxis(0, 1.0, 0.1), std::invalid_argument);
  EXPECT_THROW(CubicSplineAxis(5, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(CubicSplineAxis(5, 1.0, std::nan("")), std::invalid_argument);
  const FieldGeometry g{5, 5, 0.0, 0.0, 1.0};
  SplineUpsampler up(g, 0.1);
  const ScalarField wrong(FieldGeometry{4, 5, 0.0, 0.0, 1.0});
  EXPECT_THROW((void)up.upsample(wrong), std::invalid_argument);
  const BicubicSpline spline{ScalarField(g)};
  EXPECT_THROW((void)spline.derivative(1.0, 1.0, 4, 0), std::invalid_argument);
}

}  // namespace
}  // namespace palp::field
