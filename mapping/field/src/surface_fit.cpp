#include "palp/mapping/field/surface_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

namespace palp::field {
namespace {

// GCV candidates for n * lambda, relative to the kernel's largest eigenvalue: from practically
// interpolating (1e-10) to practically the plane (1e2), four per decade.
constexpr double kSmoothingLowestDecade = -10.0;
constexpr double kSmoothingHighestDecade = 2.0;
constexpr int kSmoothingCandidatesPerDecade = 4;
// A plane's third column (the spread across the points' line) below this fraction of the
// largest counts as collinear.
constexpr double kRankThreshold = 1e-9;
// A spline through fewer points than this keeps a linear trend: twice the quadratic's six
// terms, so that the spline is still left as many degrees of freedom as the trend takes.
constexpr Eigen::Index kQuadraticTrendMinPoints = 12;

// The thin-plate kernel r^2 log r, written with r^2 (no square root).
double kernel(double r2) { return r2 > 0.0 ? 0.5 * r2 * std::log(r2) : 0.0; }
// d kernel / du_k = du_k * (2 log r + 1) = du_k * (log r^2 + 1).
double kernel_slope_factor(double r2) { return r2 > 0.0 ? std::log(r2) + 1.0 : 0.0; }

// A local fit with fewer points than this (a tile in a hole of the lattice) takes this many
// nearest points instead: enough for a spline to bend.
constexpr int kPatchMinPoints = 12;

// The blend's bump: 1 at its centre, 0 with a zero slope at s = 1 and beyond.
double bump(double s) { return s < 1.0 ? (1.0 - s * s) * (1.0 - s * s) : 0.0; }
double bump_slope(double s) { return s < 1.0 ? -4.0 * s * (1.0 - s * s) : 0.0; }

void check_point(const SurfacePoint& p, std::size_t index) {
  const auto check = [&](const char* name, double v) {
    if (!std::isfinite(v)) {
      throw std::invalid_argument(
          fmt::format("surface fit: point {}: {} = {} is not finite", index, name, v));
    }
  };
  check("x_mm", p.x_mm);
  check("y_mm", p.y_mm);
  check("z_mm", p.z_mm);
}

// A smoothing spline over the trend whose terms are P's columns (n x p, full rank), kernel K:
// the GCV-chosen mu = n lambda, its GCV score, the kernel weights and the trend's coefficients.
struct SplineSolve {
  double score = std::numeric_limits<double>::infinity();
  double mu = 0.0;
  Eigen::VectorXd weights;
  Eigen::VectorXd trend;
};

SplineSolve solve_spline(const Eigen::MatrixXd& P, const Eigen::MatrixXd& K, const Eigen::VectorXd& z) {
  const Eigen::Index n = P.rows();
  const Eigen::Index p = P.cols();
  // The kernel on the complement of the polynomials (P^T w = 0): w = Q2 c.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(P);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd Q2 = Q.rightCols(n - p);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Q2.transpose() * K * Q2);
  // The thin-plate kernel is conditionally positive definite: negative eigenvalues are
  // rounding only.
  const Eigen::VectorXd d = eig.eigenvalues().cwiseMax(0.0);
  const Eigen::VectorXd y = eig.eigenvectors().transpose() * (Q2.transpose() * z);
  const double d_max = std::max(d.maxCoeff(), std::numeric_limits<double>::min());

  // Generalised cross-validation: residual z - f = mu Q2 V (D + mu)^-1 y, trace(I - A) =
  // sum mu / (d + mu), mu = n lambda. Largest mu first, so ties keep the smoother fit.
  SplineSolve out;
  const int candidates =
      static_cast<int>((kSmoothingHighestDecade - kSmoothingLowestDecade) * kSmoothingCandidatesPerDecade) +
      1;
  for (int k = candidates - 1; k >= 0; --k) {
    const double mu = d_max * std::pow(10.0, kSmoothingLowestDecade +
                                                 static_cast<double>(k) / kSmoothingCandidatesPerDecade);
    const Eigen::ArrayXd shrink = mu / (d.array() + mu);
    const double residual2 = (shrink * y.array()).square().sum();
    const double trace = shrink.sum();
    const double score = static_cast<double>(n) * residual2 / (trace * trace);
    if (score < out.score) {
      out.score = score;
      out.mu = mu;
    }
  }
  const Eigen::VectorXd c = y.array() / (d.array() + out.mu);
  out.weights = Q2 * (eig.eigenvectors() * c);
  // (K + mu I) w + P a = z.
  out.trend = qr.solve(z - K * out.weights - out.mu * out.weights);
  return out;
}

}  // namespace

const char* to_string(SurfaceKind kind) { return kind == SurfaceKind::kPlane ? "plane" : "spline"; }

void SurfaceFitOptions::validate() const {
  if (min_spline_points < 4) {
    throw std::invalid_argument(
        fmt::format("surface_fit.min_spline_points = {}: must be at least 4", min_spline_points));
  }
  if (single_fit_max_points < 4) {
    throw std::invalid_argument(
        fmt::format("surface_fit.single_fit_max_points = {}: must be at least 4", single_fit_max_points));
  }
}

FittedSurface::Patch FittedSurface::fit_patch(const Eigen::MatrixX2d& xy, const Eigen::VectorXd& z,
                                              const SurfaceFitOptions& options) {
  const Eigen::Index n = xy.rows();
  Patch s;
  s.origin_mm = xy.colwise().mean().transpose();
  const double extent = (xy.rowwise() - s.origin_mm.transpose()).cwiseAbs().maxCoeff();
  s.scale_mm = extent > 0.0 ? extent : 1.0;
  s.centres = (xy.rowwise() - s.origin_mm.transpose()) / s.scale_mm;

  Eigen::MatrixXd P(n, 3);
  P.col(0).setOnes();
  P.rightCols<2>() = s.centres;

  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> plane(P.rows(), P.cols());
  plane.setThreshold(kRankThreshold);
  plane.compute(P);
  const bool spline = n >= options.min_spline_points && plane.rank() == 3;

  if (!spline) {
    s.kind = SurfaceKind::kPlane;
    s.trend.head<3>() = plane.solve(z);
    s.centres.resize(0, 2);  // a plane keeps no points
    return s;
  }
  s.kind = SurfaceKind::kSpline;
  Eigen::MatrixXd K(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i; j < n; ++j) {
      const double k = kernel((s.centres.row(i) - s.centres.row(j)).squaredNorm());
      K(i, j) = k;
      K(j, i) = k;
    }
  }
  // The quadratic trend's terms the points can tell apart from those already in, given enough
  // points that the kernel keeps as many degrees of freedom as the trend has terms.
  Eigen::MatrixXd Pq = P;
  std::array<int, 6> term{0, 1, 2, -1, -1, -1};  // trend index of each column of Pq
  for (int q = 3; q < 6 && n >= kQuadraticTrendMinPoints; ++q) {
    const Eigen::ArrayXd u = s.centres.col(0).array();
    const Eigen::ArrayXd v = s.centres.col(1).array();
    const Eigen::VectorXd column = q == 3 ? (u * u).matrix() : q == 4 ? (u * v).matrix() : (v * v).matrix();
    Eigen::MatrixXd wider(n, Pq.cols() + 1);
    wider << Pq, column;
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> check(wider.rows(), wider.cols());
    check.setThreshold(kRankThreshold);
    check.compute(wider);
    if (check.rank() != wider.cols()) continue;
    term[static_cast<std::size_t>(Pq.cols())] = q;
    Pq = std::move(wider);
  }
  // The trend cross-validation prefers: on a plane (or noise about one) the linear one, whose
  // three extra degrees of freedom would only follow the noise; on a curved sample the
  // quadratic one (its score falls by the curvature the linear spline cannot follow at the
  // edges). Ties keep the linear trend.
  SplineSolve best = solve_spline(P, K, z);
  if (Pq.cols() > P.cols()) {
    SplineSolve quadratic = solve_spline(Pq, K, z);
    if (quadratic.score < best.score) best = std::move(quadratic);
  }
  s.weights = std::move(best.weights);
  for (Eigen::Index i = 0; i < best.trend.size(); ++i)
    s.trend(term[static_cast<std::size_t>(i)]) = best.trend(i);
  s.smoothing = best.mu / static_cast<double>(n);
  return s;
}

FittedSurface FittedSurface::fit(std::span<const SurfacePoint> points_S_mm,
                                 const SurfaceFitOptions& options) {
  options.validate();
  const auto n = static_cast<Eigen::Index>(points_S_mm.size());
  if (n < 3) {
    throw std::invalid_argument(fmt::format("surface fit: {} points, needs at least 3", n));
  }
  for (std::size_t i = 0; i < points_S_mm.size(); ++i) check_point(points_S_mm[i], i);

  FittedSurface s;
  s.points_ = static_cast<int>(n);
  Eigen::MatrixX2d xy(n, 2);
  Eigen::VectorXd z(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const SurfacePoint& p = points_S_mm[static_cast<std::size_t>(i)];
    xy(i, 0) = p.x_mm;
    xy(i, 1) = p.y_mm;
    z(i) = p.z_mm;
  }

  if (n <= options.single_fit_max_points) {
    s.patches_.push_back(fit_patch(xy, z, options));
    s.largest_solve_points_ = static_cast<int>(n);
  } else {
    // Tiles of about kPatchTilePoints points over the bounding box, their aspect the box's.
    const Eigen::Vector2d lo = xy.colwise().minCoeff().transpose();
    const Eigen::Vector2d size = xy.colwise().maxCoeff().transpose() - lo;
    const double tiles = std::max(1.0, std::round(static_cast<double>(n) / kPatchTilePoints));
    int tx = 1;
    int ty = 1;
    if (size.x() > 0.0 && size.y() > 0.0) {
      tx = static_cast<int>(std::clamp(std::round(std::sqrt(tiles * size.x() / size.y())), 1.0, tiles));
      ty = static_cast<int>(std::max(1.0, std::round(tiles / tx)));
    } else if (size.x() > 0.0) {
      tx = static_cast<int>(tiles);
    } else if (size.y() > 0.0) {
      ty = static_cast<int>(tiles);
    }
    s.tiles_x_ = tx;
    s.tiles_y_ = ty;
    s.tiles_min_mm_ = lo;
    s.tile_mm_ = Eigen::Vector2d(size.x() > 0.0 ? size.x() / tx : 1.0, size.y() > 0.0 ? size.y() / ty : 1.0);

    // Each point in its tile (the far edge in the last one).
    std::vector<std::vector<Eigen::Index>> members(static_cast<std::size_t>(tx) *
                                                   static_cast<std::size_t>(ty));
    const auto tile_of = [&](double v, int axis, int count) {
      const double t = (v - lo(axis)) / s.tile_mm_(axis);
      return std::clamp(static_cast<int>(std::floor(t)), 0, count - 1);
    };
    for (Eigen::Index i = 0; i < n; ++i) {
      const int ix = tile_of(xy(i, 0), 0, tx);
      const int iy = tile_of(xy(i, 1), 1, ty);
      members[static_cast<std::size_t>(iy) * static_cast<std::size_t>(tx) + static_cast<std::size_t>(ix)]
          .push_back(i);
    }
    s.patches_.reserve(members.size());
    std::vector<Eigen::Index> window;
    for (int iy = 0; iy < ty; ++iy) {
      for (int ix = 0; ix < tx; ++ix) {
        const Eigen::Vector2d centre =
            lo + Eigen::Vector2d((ix + 0.5) * s.tile_mm_.x(), (iy + 0.5) * s.tile_mm_.y());
        // Distance from the tile's centre in tiles, the larger of the two axes.
        const auto tiles_away = [&](Eigen::Index i) {
          return std::max(std::abs(xy(i, 0) - centre.x()) / s.tile_mm_.x(),
                          std::abs(xy(i, 1) - centre.y()) / s.tile_mm_.y());
        };
        const auto nearest_first = [&](std::size_t keep) {
          std::nth_element(window.begin(), window.begin() + static_cast<std::ptrdiff_t>(keep - 1),
                           window.end(),
                           [&](Eigen::Index a, Eigen::Index b) { return tiles_away(a) < tiles_away(b); });
          window.resize(keep);
        };
        window.clear();
        for (int jy = std::max(0, iy - 1); jy <= std::min(ty - 1, iy + 1); ++jy) {
          for (int jx = std::max(0, ix - 1); jx <= std::min(tx - 1, ix + 1); ++jx) {
            const auto& m = members[static_cast<std::size_t>(jy) * static_cast<std::size_t>(tx) +
                                    static_cast<std::size_t>(jx)];
            window.insert(window.end(), m.begin(), m.end());
          }
        }
        if (window.size() > static_cast<std::size_t>(kPatchMaxPoints)) {
          nearest_first(kPatchMaxPoints);
        } else if (window.size() < static_cast<std::size_t>(kPatchMinPoints)) {
          // A hole in the lattice: the nearest points wherever they are.
          window.resize(static_cast<std::size_t>(n));
          std::iota(window.begin(), window.end(), Eigen::Index{0});
          nearest_first(static_cast<std::size_t>(kPatchMinPoints));
        }
        const auto m = static_cast<Eigen::Index>(window.size());
        Eigen::MatrixX2d local_xy(m, 2);
        Eigen::VectorXd local_z(m);
        for (Eigen::Index k = 0; k < m; ++k) {
          local_xy.row(k) = xy.row(window[static_cast<std::size_t>(k)]);
          local_z(k) = z(window[static_cast<std::size_t>(k)]);
        }
        s.patches_.push_back(fit_patch(local_xy, local_z, options));
        s.largest_solve_points_ = std::max(s.largest_solve_points_, static_cast<int>(m));
      }
    }
  }
  double smoothing = 0.0;
  for (const Patch& p : s.patches_) {
    if (p.kind == SurfaceKind::kSpline) s.kind_ = SurfaceKind::kSpline;
    smoothing += p.smoothing;
  }
  s.smoothing_ = smoothing / static_cast<double>(s.patches_.size());

  double sum2 = 0.0;
  double worst = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double r = z(i) - s.height_mm(xy(i, 0), xy(i, 1));
    sum2 += r * r;
    worst = std::max(worst, std::abs(r));
  }
  s.residual_rms_mm_ = std::sqrt(sum2 / static_cast<double>(n));
  s.residual_max_mm_ = worst;
  return s;
}

std::size_t FittedSurface::stored_values() const {
  std::size_t values = 0;
  for (const Patch& p : patches_) {
    // The points, their weights, the trend and the patch's frame.
    values += static_cast<std::size_t>(p.centres.size() + p.weights.size()) + 6 + 3;
  }
  return values;
}

double FittedSurface::Patch::height_mm(double x_mm, double y_mm) const {
  const Eigen::Vector2d u = (Eigen::Vector2d(x_mm, y_mm) - origin_mm) / scale_mm;
  double h = trend(0) + trend(1) * u(0) + trend(2) * u(1) + trend(3) * u(0) * u(0) + trend(4) * u(0) * u(1) +
             trend(5) * u(1) * u(1);
  for (Eigen::Index i = 0; i < weights.size(); ++i) {
    h += weights(i) * kernel((u - centres.row(i).transpose()).squaredNorm());
  }
  return h;
}

Eigen::Vector2d FittedSurface::Patch::gradient(double x_mm, double y_mm) const {
  const Eigen::Vector2d u = (Eigen::Vector2d(x_mm, y_mm) - origin_mm) / scale_mm;
  Eigen::Vector2d g(trend(1) + 2.0 * trend(3) * u(0) + trend(4) * u(1),
                    trend(2) + trend(4) * u(0) + 2.0 * trend(5) * u(1));
  for (Eigen::Index i = 0; i < weights.size(); ++i) {
    const Eigen::Vector2d du = u - centres.row(i).transpose();
    g += weights(i) * kernel_slope_factor(du.squaredNorm()) * du;
  }
  return g / scale_mm;
}

template <typename F>
void FittedSurface::for_each_cover(double x_mm, double y_mm, F&& f) const {
  // A tile's bump spans its own width and half a tile on each side: only the tiles within one
  // tile's width cover a point. The outermost tiles' bumps stay at 1 outwards of their centres.
  const auto axis = [&](double v, int a, int count, int i, double* w, double* dw) {
    const double centre = tiles_min_mm_(a) + (i + 0.5) * tile_mm_(a);
    const double d = v - centre;
    const bool outwards = (i == 0 && d < 0.0) || (i == count - 1 && d > 0.0);
    const double sv = outwards ? 0.0 : std::abs(d) / tile_mm_(a);
    *w = bump(sv);
    *dw = outwards || d == 0.0 ? 0.0 : bump_slope(sv) * (d > 0.0 ? 1.0 : -1.0) / tile_mm_(a);
  };
  const auto range = [&](double v, int a, int count) {
    const int t = static_cast<int>(
        std::floor(std::clamp((v - tiles_min_mm_(a)) / tile_mm_(a), -2.0, static_cast<double>(count) + 1.0)));
    return std::pair{std::clamp(t - 1, 0, count - 1), std::clamp(t + 1, 0, count - 1)};
  };
  const auto [x0, x1] = range(x_mm, 0, tiles_x_);
  const auto [y0, y1] = range(y_mm, 1, tiles_y_);
  for (int iy = y0; iy <= y1; ++iy) {
    double wy = 0.0;
    double dwy = 0.0;
    axis(y_mm, 1, tiles_y_, iy, &wy, &dwy);
    if (wy == 0.0) continue;
    for (int ix = x0; ix <= x1; ++ix) {
      double wx = 0.0;
      double dwx = 0.0;
      axis(x_mm, 0, tiles_x_, ix, &wx, &dwx);
      if (wx == 0.0) continue;
      f(patches_[static_cast<std::size_t>(iy) * static_cast<std::size_t>(tiles_x_) +
                 static_cast<std::size_t>(ix)],
        wx * wy, Eigen::Vector2d(dwx * wy, wx * dwy));
    }
  }
}

double FittedSurface::height_mm(double x_mm, double y_mm) const {
  if (patches_.size() == 1) return patches_.front().height_mm(x_mm, y_mm);
  double sum = 0.0;
  double weights = 0.0;
  for_each_cover(x_mm, y_mm, [&](const Patch& p, double w, const Eigen::Vector2d&) {
    sum += w * p.height_mm(x_mm, y_mm);
    weights += w;
  });
  return sum / weights;
}

Eigen::Vector2d FittedSurface::gradient(double x_mm, double y_mm) const {
  if (patches_.size() == 1) return patches_.front().gradient(x_mm, y_mm);
  // f = sum w f_i / sum w: grad f = sum (grad w (f_i - f) + w grad f_i) / sum w.
  const double f = height_mm(x_mm, y_mm);
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  double weights = 0.0;
  for_each_cover(x_mm, y_mm, [&](const Patch& p, double w, const Eigen::Vector2d& dw) {
    g += dw * (p.height_mm(x_mm, y_mm) - f) + w * p.gradient(x_mm, y_mm);
    weights += w;
  });
  return g / weights;
}

core::Vector3 FittedSurface::normal_S(double x_mm, double y_mm) const {
  const Eigen::Vector2d g = gradient(x_mm, y_mm);
  return core::Vector3(-g(0), -g(1), 1.0).normalized();
}

}  // namespace palp::field
