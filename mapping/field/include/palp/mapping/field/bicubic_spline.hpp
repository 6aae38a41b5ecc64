#pragma once
// C2 bicubic spline interpolation of a regular grid: the tensor product of 1-D cubic splines.
//
// End conditions are "not-a-knot" (the third derivative is continuous at the second and the
// second-to-last knot), so every cubic polynomial is reproduced exactly in 1-D and every bicubic
// polynomial p(x, y) = sum a_ij x^i y^j (i, j <= 3) in 2-D; natural ends would bend a cubic
// towards zero curvature at the edges. Axes with 3 knots fall back to the interpolating parabola,
// 2 knots to the line and 1 knot to the constant.
//
// Two ways in: BicubicSpline evaluates the spline (and its derivatives) anywhere, for tests and
// for one-off queries; SplineUpsampler evaluates it on a finer regular grid fast, separably (every
// grid row along x first, then every output column along y), with per-axis weights precomputed
// and no allocation per call once its workspace exists.

#include <vector>

#include "palp/mapping/field/scalar_field.hpp"

namespace palp::field {

// One axis: n uniform knots with spacing step, sampled at 0, r, 2r, ... up to (n - 1) * step.
class CubicSplineAxis {
 public:
  // Hermite form on the knot interval [k0, k1]: s = w0 y[k0] + w1 y[k1] + d0 m[k0] + d1 m[k1],
  // m the knot slopes (per unit of the axis, e.g. per mm).
  struct Sample {
    int k0 = 0;
    int k1 = 0;
    double w0 = 0.0, w1 = 0.0, d0 = 0.0, d1 = 0.0;
  };

  // Throws std::invalid_argument unless n_knots >= 1 and step, resolution are finite and > 0.
  CubicSplineAxis(int n_knots, double step, double resolution);

  [[nodiscard]] int knots() const { return n_; }
  [[nodiscard]] int outputs() const { return static_cast<int>(samples_.size()); }
  [[nodiscard]] double step() const { return step_; }
  [[nodiscard]] double resolution() const { return resolution_; }
  [[nodiscard]] const std::vector<Sample>& samples() const { return samples_; }

  // Knot slopes m[0..n) of the spline through y[0..n) (one tridiagonal solve, factorised once).
  void slopes(const double* y, double* m) const;
  // The same for `width` independent splines stored as rows: y[i * width + c] is knot i of
  // spline c. m has the same layout; y and m may not alias.
  void slopes_rows(const double* y, double* m, int width) const;
  // out[j] for every output sample, from knot values and slopes.
  void evaluate(const double* y, const double* m, double* out) const;

 private:
  int n_;
  double step_;
  double resolution_;
  // Tridiagonal system for the slopes, factorised (Thomas): sub-diagonal a, 1 / pivot, and the
  // eliminated super-diagonal c'.
  std::vector<double> sub_, inv_pivot_, super_;
  std::vector<Sample> samples_;

  // Right-hand side entry i of the slope system, from values spaced `stride` apart.
  [[nodiscard]] double rhs(const double* y, int i, int stride) const;
};

class BicubicSpline {
 public:
  // Fits the spline through every value of grid (knots at the grid's sample positions).
  explicit BicubicSpline(const ScalarField& grid);

  [[nodiscard]] const FieldGeometry& geometry() const { return f_.geometry; }
  // Spline value at (x_mm, y_mm); outside the grid the edge polynomials are extended.
  [[nodiscard]] double value(double x_mm, double y_mm) const { return derivative(x_mm, y_mm, 0, 0); }
  // d^(order_x + order_y) s / dx^order_x dy^order_y, per mm; orders 0..3. At a knot the interval
  // to the right (above) is used.
  [[nodiscard]] double derivative(double x_mm, double y_mm, int order_x, int order_y) const;

 private:
  ScalarField f_, fx_, fy_, fxy_;  // knot values, x slopes, y slopes, cross slopes
};

class SplineUpsampler {
 public:
  // Output samples every resolution_mm from the grid's origin to its far edge (inclusive when the
  // resolution divides the extent). Throws std::invalid_argument for an invalid geometry or
  // resolution.
  SplineUpsampler(const FieldGeometry& grid, double resolution_mm);

  [[nodiscard]] const FieldGeometry& output_geometry() const { return out_; }

  // Fits the spline through grid.values and writes it at the output samples into out (resized
  // only if its geometry differs). Throws std::invalid_argument if grid's size differs from the
  // geometry given at construction.
  void upsample(const ScalarField& grid, ScalarField& out);
  [[nodiscard]] ScalarField upsample(const ScalarField& grid);

 private:
  FieldGeometry grid_;
  FieldGeometry out_;
  CubicSplineAxis ax_;
  CubicSplineAxis ay_;
  std::vector<double> row_slopes_;  // nx
  std::vector<double> rows_;        // ny x mx: every grid row sampled along x
  std::vector<double> row_dy_;      // ny x mx: their slopes along y
};

// Convenience: SplineUpsampler(grid.geometry, resolution_mm).upsample(grid).
[[nodiscard]] ScalarField upsample_bicubic(const ScalarField& grid, double resolution_mm = 0.1);

}  // namespace palp::field
