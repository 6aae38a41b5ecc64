#include "palp/mapping/field/surface_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

namespace palp::mapping {
namespace {

// GCV candidates for n * lambda, relative to the kernel's largest eigenvalue: from practically
// interpolating (1e-10) to practically the plane (1e2), four per decade.
constexpr double kSmoothingLowestDecade = -10.0;
constexpr double kSmoothingHighestDecade = 2.0;
constexpr int kSmoothingCandidatesPerDecade = 4;
// A plane's third column (the spread across the points' line) below this fraction of the
// largest counts as collinear.
constexpr double kRankThreshold = 1e-9;

// The thin-plate kernel r^2 log r, written with r^2 (no square root).
double kernel(double r2) { return r2 > 0.0 ? 0.5 * r2 * std::log(r2) : 0.0; }
// d kernel / du_k = du_k * (2 log r + 1) = du_k * (log r^2 + 1).
double kernel_slope_factor(double r2) { return r2 > 0.0 ? std::log(r2) + 1.0 : 0.0; }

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

}  // namespace

const char* to_string(SurfaceKind kind) { return kind == SurfaceKind::kPlane ? "plane" : "spline"; }

void SurfaceFitOptions::validate() const {
  if (min_spline_points < 4) {
    throw std::invalid_argument(
        fmt::format("surface_fit.min_spline_points = {}: must be at least 4", min_spline_points));
  }
}

Eigen::Vector2d FittedSurface::scaled(double x_mm, double y_mm) const {
  return (Eigen::Vector2d(x_mm, y_mm) - origin_mm_) / scale_mm_;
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
  Eigen::MatrixX2d xy(n, 2);
  Eigen::VectorXd z(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const SurfacePoint& p = points_S_mm[static_cast<std::size_t>(i)];
    xy(i, 0) = p.x_mm;
    xy(i, 1) = p.y_mm;
    z(i) = p.z_mm;
  }
  s.origin_mm_ = xy.colwise().mean().transpose();
  const double extent = (xy.rowwise() - s.origin_mm_.transpose()).cwiseAbs().maxCoeff();
  s.scale_mm_ = extent > 0.0 ? extent : 1.0;
  s.centres_ = (xy.rowwise() - s.origin_mm_.transpose()) / s.scale_mm_;

  Eigen::MatrixXd P(n, 3);
  P.col(0).setOnes();
  P.rightCols<2>() = s.centres_;

  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> plane(P.rows(), P.cols());
  plane.setThreshold(kRankThreshold);
  plane.compute(P);
  const bool spline = n >= options.min_spline_points && plane.rank() == 3;

  if (!spline) {
    s.kind_ = SurfaceKind::kPlane;
    s.affine_ = plane.solve(z);
  } else {
    s.kind_ = SurfaceKind::kSpline;
    Eigen::MatrixXd K(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = i; j < n; ++j) {
        const double k = kernel((s.centres_.row(i) - s.centres_.row(j)).squaredNorm());
        K(i, j) = k;
        K(j, i) = k;
      }
    }
    // The kernel on the complement of the polynomials (P^T w = 0): w = Q2 c.
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(P);
    const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd Q2 = Q.rightCols(n - 3);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Q2.transpose() * K * Q2);
    // The thin-plate kernel is conditionally positive definite: negative eigenvalues are
    // rounding only.
    const Eigen::VectorXd d = eig.eigenvalues().cwiseMax(0.0);
    const Eigen::VectorXd y = eig.eigenvectors().transpose() * (Q2.transpose() * z);
    const double d_max = std::max(d.maxCoeff(), std::numeric_limits<double>::min());

    // Generalised cross-validation: residual z - f = mu Q2 V (D + mu)^-1 y, trace(I - A) =
    // sum mu / (d + mu), mu = n lambda. Largest mu first, so ties keep the smoother fit.
    double best_mu = 0.0;
    double best_score = std::numeric_limits<double>::infinity();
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
      if (score < best_score) {
        best_score = score;
        best_mu = mu;
      }
    }
    const Eigen::VectorXd c = y.array() / (d.array() + best_mu);
    s.weights_ = Q2 * (eig.eigenvectors() * c);
    // (K + mu I) w + P a = z.
    s.affine_ = qr.solve(z - K * s.weights_ - best_mu * s.weights_);
    s.smoothing_ = best_mu / static_cast<double>(n);
  }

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

double FittedSurface::height_mm(double x_mm, double y_mm) const {
  const Eigen::Vector2d u = scaled(x_mm, y_mm);
  double h = affine_(0) + affine_(1) * u(0) + affine_(2) * u(1);
  for (Eigen::Index i = 0; i < weights_.size(); ++i) {
    h += weights_(i) * kernel((u - centres_.row(i).transpose()).squaredNorm());
  }
  return h;
}

Eigen::Vector2d FittedSurface::gradient(double x_mm, double y_mm) const {
  const Eigen::Vector2d u = scaled(x_mm, y_mm);
  Eigen::Vector2d g(affine_(1), affine_(2));
  for (Eigen::Index i = 0; i < weights_.size(); ++i) {
    const Eigen::Vector2d du = u - centres_.row(i).transpose();
    g += weights_(i) * kernel_slope_factor(du.squaredNorm()) * du;
  }
  return g / scale_mm_;
}

core::Vector3 FittedSurface::normal_S(double x_mm, double y_mm) const {
  const Eigen::Vector2d g = gradient(x_mm, y_mm);
  return core::Vector3(-g(0), -g(1), 1.0).normalized();
}

}  // namespace palp::mapping
