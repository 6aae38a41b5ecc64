#include "palp/mapping/scan/probe/contact_slope.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace palp::scan {

void ContactSlope::add(double x_mm, double y_mm, double z_mm) {
  if (!std::isfinite(x_mm) || !std::isfinite(y_mm) || !std::isfinite(z_mm)) return;
  points_.emplace_back(x_mm, y_mm, z_mm);
}

std::optional<core::Vector3> ContactSlope::normal_S(double x_mm, double y_mm) const {
  if (static_cast<int>(points_.size()) < kMinNeighbours) return std::nullopt;
  // The nearest n by lateral distance (a partial sort of indices: a few thousand
  // contacts at most, microseconds against a stroke of a second).
  std::vector<std::pair<double, int>> by_distance;
  by_distance.reserve(points_.size());
  for (int i = 0; i < static_cast<int>(points_.size()); ++i) {
    const double dx = points_[i].x() - x_mm;
    const double dy = points_[i].y() - y_mm;
    const double d2 = dx * dx + dy * dy;
    if (d2 <= kRadiusMm * kRadiusMm) by_distance.emplace_back(d2, i);
  }
  if (static_cast<int>(by_distance.size()) < kMinNeighbours) return std::nullopt;
  const int n = std::min<int>(kNeighbours, static_cast<int>(by_distance.size()));
  std::partial_sort(by_distance.begin(), by_distance.begin() + n, by_distance.end());
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double z_mean = 0.0;
  for (int k = 0; k < n; ++k) {
    const core::Vector3& p = points_[by_distance[k].second];
    centroid += p.head<2>();
    z_mean += p.z();
  }
  centroid /= n;
  z_mean /= n;
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  for (int k = 0; k < n; ++k) {
    const core::Vector3& p = points_[by_distance[k].second];
    const Eigen::Vector2d d = p.head<2>() - centroid;
    scatter += d * d.transpose();
    rhs += d * (p.z() - z_mean);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter / n);
  const double spread2 = kMinSpreadMm * kMinSpreadMm;
  if (!(eig.eigenvalues()(1) >= spread2)) return std::nullopt;
  // Spread in both directions: the plane's gradient. Along one only (a raster's first row):
  // the gradient along it, level across, with one parameter fewer.
  const bool plane = eig.eigenvalues()(0) >= spread2;
  Eigen::Vector2d g = Eigen::Vector2d::Zero();  // (dz/dx, dz/dy)
  if (plane) {
    g = scatter.ldlt().solve(rhs);
  } else {
    const Eigen::Vector2d e = eig.eigenvectors().col(1);
    g = e * (e.dot(rhs) / e.dot(scatter * e));
  }
  if (!g.allFinite() || g.norm() > kMaxSlope) return std::nullopt;
  // A slope the contacts' own scatter could make is no slope: the fit's residual gives the
  // gradient's covariance s^2 scatter^-1, and the gradient must lie kSignificance standard
  // deviations from level.
  double rss = 0.0;
  for (int k = 0; k < n; ++k) {
    const core::Vector3& p = points_[by_distance[k].second];
    const double r = p.z() - z_mean - g.dot(p.head<2>() - centroid);
    rss += r * r;
  }
  const double s2 = rss / (n - (plane ? 3 : 2));
  if (!(g.dot(scatter * g) > kSignificance * kSignificance * s2)) return std::nullopt;
  return core::Vector3(-g(0), -g(1), 1.0).normalized();
}

}  // namespace palp::scan
