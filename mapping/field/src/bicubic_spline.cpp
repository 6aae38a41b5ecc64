#include "palp/mapping/field/bicubic_spline.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace palp::field {

namespace {

// Cubic Hermite basis on u in [0, 1] and its derivatives: value at the left/right knot (phi0,
// phi1) and slope at the left/right knot (psi0, psi1, per unit u).
struct Hermite {
  double phi0, phi1, psi0, psi1;
};

Hermite hermite(double u, int order) {
  const double u2 = u * u;
  const double u3 = u2 * u;
  switch (order) {
    case 0: return {2 * u3 - 3 * u2 + 1, -2 * u3 + 3 * u2, u3 - 2 * u2 + u, u3 - u2};
    case 1: return {6 * u2 - 6 * u, -6 * u2 + 6 * u, 3 * u2 - 4 * u + 1, 3 * u2 - 2 * u};
    case 2: return {12 * u - 6, -12 * u + 6, 6 * u - 4, 6 * u - 2};
    case 3: return {12, -12, 6, 6};
    default:
      throw std::invalid_argument("spline derivative order must be 0..3, got " + std::to_string(order));
  }
}

// Weights of one axis at coordinate t (in knot units from the first knot) for a derivative of the
// given order, in the Sample layout (slope weights already multiplied by the step).
CubicSplineAxis::Sample axis_weights(int n, double step, double t, int order) {
  CubicSplineAxis::Sample s;
  if (n == 1) {                 // constant along this axis
    (void)hermite(0.0, order);  // rejects a bad order as on other axes
    s.w0 = order == 0 ? 1.0 : 0.0;
    return s;
  }
  const int k = std::clamp(static_cast<int>(std::floor(t)), 0, n - 2);
  const double u = t - k;
  const Hermite h = hermite(u, order);
  const double scale = std::pow(step, -order);
  s.k0 = k;
  s.k1 = k + 1;
  s.w0 = h.phi0 * scale;
  s.w1 = h.phi1 * scale;
  s.d0 = h.psi0 * step * scale;
  s.d1 = h.psi1 * step * scale;
  return s;
}

void require_positive(double v, const char* name) {
  if (!std::isfinite(v) || v <= 0.0) {
    throw std::invalid_argument(std::string(name) + " must be finite and > 0, got " + std::to_string(v));
  }
}

}  // namespace

CubicSplineAxis::CubicSplineAxis(int n_knots, double step, double resolution)
    : n_(n_knots), step_(step), resolution_(resolution) {
  if (n_knots < 1)
    throw std::invalid_argument("spline needs at least 1 knot, got " + std::to_string(n_knots));
  require_positive(step, "spline step");
  require_positive(resolution, "spline resolution");

  // Slope system (uniform knots). Interior rows: m[i-1] + 4 m[i] + m[i+1] = 3 (d[i-1] + d[i]),
  // d[i] the secant slope of interval i (C2 continuity). Not-a-knot first row, already combined
  // with row 1 to stay tridiagonal: m[0] + 2 m[1] = (5 d[0] + d[1]) / 2 (mirrored at the end).
  std::vector<double> diag(n_), sup(n_, 0.0);
  sub_.assign(n_, 0.0);
  if (n_ == 1 || n_ == 2) {
    std::fill(diag.begin(), diag.end(), 1.0);
  } else {
    const bool parabola = n_ == 3;  // both conditions collapse to the interpolating parabola
    diag.front() = 1.0;
    sup.front() = parabola ? 1.0 : 2.0;
    for (int i = 1; i + 1 < n_; ++i) {
      sub_[i] = 1.0;
      diag[i] = 4.0;
      sup[i] = 1.0;
    }
    sub_.back() = parabola ? 1.0 : 2.0;
    diag.back() = 1.0;
  }
  inv_pivot_.assign(n_, 0.0);
  super_.assign(n_, 0.0);
  for (int i = 0; i < n_; ++i) {
    const double pivot = diag[i] - (i > 0 ? sub_[i] * super_[i - 1] : 0.0);
    inv_pivot_[i] = 1.0 / pivot;
    super_[i] = sup[i] * inv_pivot_[i];
  }

  const double extent = (n_ - 1) * step_;
  const int m = static_cast<int>(std::floor(extent / resolution_ + 1e-9)) + 1;
  samples_.reserve(m);
  for (int j = 0; j < m; ++j) samples_.push_back(axis_weights(n_, step_, j * resolution_ / step_, 0));
}

double CubicSplineAxis::rhs(const double* y, int i, int stride) const {
  // The offsets are multiplied in int and widened after: grids are far below 2^31 values, and
  // a 64-bit product costs the column loop of slopes_rows a fifth of its speed.
  auto d = [&](int k) {
    return (y[static_cast<std::ptrdiff_t>((k + 1) * stride)] - y[static_cast<std::ptrdiff_t>(k * stride)]) /
           step_;
  };
  if (n_ == 1) return 0.0;
  if (n_ == 2) return d(0);
  if (n_ == 3) {
    if (i == 0) return 2.0 * d(0);
    if (i == 2) return 2.0 * d(1);
    return 3.0 * (d(0) + d(1));
  }
  if (i == 0) return 0.5 * (5.0 * d(0) + d(1));
  if (i == n_ - 1) return 0.5 * (d(n_ - 3) + 5.0 * d(n_ - 2));
  return 3.0 * (d(i - 1) + d(i));
}

void CubicSplineAxis::slopes(const double* y, double* m) const {
  for (int i = 0; i < n_; ++i) {
    const double prev = i > 0 ? sub_[i] * m[i - 1] : 0.0;
    m[i] = (rhs(y, i, 1) - prev) * inv_pivot_[i];
  }
  for (int i = n_ - 2; i >= 0; --i) m[i] -= super_[i] * m[i + 1];
}

void CubicSplineAxis::slopes_rows(const double* __restrict y, double* __restrict m, int width) const {
  const auto w = static_cast<std::size_t>(width);
  for (int i = 0; i < n_; ++i) {
    double* __restrict mi = m + i * w;
    const double inv = inv_pivot_[i];
    for (std::size_t c = 0; c < w; ++c) mi[c] = rhs(y + c, i, width) * inv;
    if (i > 0) {
      const double* __restrict prev = m + (i - 1) * w;
      const double a = sub_[i] * inv;
      for (std::size_t c = 0; c < w; ++c) mi[c] -= a * prev[c];
    }
  }
  for (int i = n_ - 2; i >= 0; --i) {
    double* __restrict mi = m + i * w;
    const double* __restrict next = m + (i + 1) * w;
    const double c_i = super_[i];
    for (std::size_t c = 0; c < w; ++c) mi[c] -= c_i * next[c];
  }
}

void CubicSplineAxis::evaluate(const double* y, const double* m, double* out) const {
  const std::size_t count = samples_.size();
  for (std::size_t j = 0; j < count; ++j) {
    const Sample& s = samples_[j];
    out[j] = s.w0 * y[s.k0] + s.w1 * y[s.k1] + s.d0 * m[s.k0] + s.d1 * m[s.k1];
  }
}

BicubicSpline::BicubicSpline(const ScalarField& grid) : f_(grid), fx_(grid), fy_(grid), fxy_(grid) {
  const FieldGeometry& g = grid.geometry;
  g.validate();
  if (grid.values.size() != g.size())
    throw std::invalid_argument("spline grid values do not match its geometry");
  const CubicSplineAxis ax(g.nx, g.step_mm, g.step_mm);
  const CubicSplineAxis ay(g.ny, g.step_mm, g.step_mm);
  for (int iy = 0; iy < g.ny; ++iy) ax.slopes(f_.row(iy), fx_.row(iy));
  ay.slopes_rows(f_.values.data(), fy_.values.data(), g.nx);
  ay.slopes_rows(fx_.values.data(), fxy_.values.data(), g.nx);
}

double BicubicSpline::derivative(double x_mm, double y_mm, int order_x, int order_y) const {
  const FieldGeometry& g = f_.geometry;
  const auto wx = axis_weights(g.nx, g.step_mm, (x_mm - g.x0_mm) / g.step_mm, order_x);
  const auto wy = axis_weights(g.ny, g.step_mm, (y_mm - g.y0_mm) / g.step_mm, order_y);
  const int kx[2] = {wx.k0, wx.k1};
  const int ky[2] = {wy.k0, wy.k1};
  const double vx[2] = {wx.w0, wx.w1}, sx[2] = {wx.d0, wx.d1};
  const double vy[2] = {wy.w0, wy.w1}, sy[2] = {wy.d0, wy.d1};
  double sum = 0.0;
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      const std::size_t i = f_.index(kx[a], ky[b]);
      sum += vx[a] * vy[b] * f_.values[i] + sx[a] * vy[b] * fx_.values[i] + vx[a] * sy[b] * fy_.values[i] +
             sx[a] * sy[b] * fxy_.values[i];
    }
  }
  return sum;
}

SplineUpsampler::SplineUpsampler(const FieldGeometry& grid, double resolution_mm)
    : grid_((grid.validate(), grid)),
      ax_(grid.nx, grid.step_mm, resolution_mm),
      ay_(grid.ny, grid.step_mm, resolution_mm) {
  out_ = FieldGeometry{ax_.outputs(), ay_.outputs(), grid.x0_mm, grid.y0_mm, resolution_mm};
  const std::size_t mx = static_cast<std::size_t>(out_.nx);
  row_slopes_.assign(static_cast<std::size_t>(grid.nx), 0.0);
  rows_.assign(static_cast<std::size_t>(grid.ny) * mx, 0.0);
  row_dy_.assign(static_cast<std::size_t>(grid.ny) * mx, 0.0);
}

void SplineUpsampler::upsample(const ScalarField& grid, ScalarField& out) {
  if (grid.geometry.nx != grid_.nx || grid.geometry.ny != grid_.ny || grid.values.size() != grid_.size()) {
    throw std::invalid_argument("upsample: grid is " + std::to_string(grid.geometry.nx) + " x " +
                                std::to_string(grid.geometry.ny) + ", the upsampler was built for " +
                                std::to_string(grid_.nx) + " x " + std::to_string(grid_.ny));
  }
  if (out.geometry.nx != out_.nx || out.geometry.ny != out_.ny || out.values.size() != out_.size()) {
    out = ScalarField(out_);
  }
  out.geometry = out_;
  const std::size_t mx = static_cast<std::size_t>(out_.nx);
  // Along x: every grid row at the output x positions.
  for (int iy = 0; iy < grid_.ny; ++iy) {
    ax_.slopes(grid.row(iy), row_slopes_.data());
    ax_.evaluate(grid.row(iy), row_slopes_.data(), rows_.data() + iy * mx);
  }
  // Along y: the slopes of all output columns at once, then each output row as a combination of
  // four sampled rows.
  ay_.slopes_rows(rows_.data(), row_dy_.data(), out_.nx);
  for (int jy = 0; jy < out_.ny; ++jy) {
    const CubicSplineAxis::Sample& s = ay_.samples()[static_cast<std::size_t>(jy)];
    const double* __restrict y0 = rows_.data() + s.k0 * mx;
    const double* __restrict y1 = rows_.data() + s.k1 * mx;
    const double* __restrict m0 = row_dy_.data() + s.k0 * mx;
    const double* __restrict m1 = row_dy_.data() + s.k1 * mx;
    double* __restrict o = out.row(jy);
    for (std::size_t c = 0; c < mx; ++c) o[c] = s.w0 * y0[c] + s.w1 * y1[c] + s.d0 * m0[c] + s.d1 * m1[c];
  }
}

ScalarField SplineUpsampler::upsample(const ScalarField& grid) {
  ScalarField out;
  upsample(grid, out);
  return out;
}

ScalarField upsample_bicubic(const ScalarField& grid, double resolution_mm) {
  return SplineUpsampler(grid.geometry, resolution_mm).upsample(grid);
}

}  // namespace palp::field
