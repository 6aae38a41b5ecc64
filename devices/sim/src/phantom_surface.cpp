#include "palp/devices/sim/phantom_surface.hpp"

#include <algorithm>
#include <cmath>

#include "palp/core/notation.hpp"

namespace palp::devices::sim {

using core::mm_to_m;

PhantomSurface::PhantomSurface(const PhantomConfig& c)
    : shape_(c.surface),
      size_x_m_(mm_to_m(c.size_mm[0])),
      size_y_m_(mm_to_m(c.size_mm[1])),
      thickness_m_(mm_to_m(c.thickness_mm)),
      slope_x_(std::tan(core::deg_to_rad(c.tilt_x_deg))),
      slope_y_(std::tan(core::deg_to_rad(c.tilt_y_deg))),
      radius_m_(mm_to_m(c.surface_radius_mm)) {}

double PhantomSurface::sag_argument_m2(double u, double v) const {
  const double r2 = shape_ == SurfaceShape::kDome ? u * u + v * v : u * u;
  // Held just inside R off the footprint (validation keeps the footprint well inside).
  const double r2_max = 0.99 * radius_m_ * radius_m_;
  return std::min(r2, r2_max);
}

double PhantomSurface::height_m(double x, double y) const {
  const double u = x - size_x_m_ / 2, v = y - size_y_m_ / 2;
  double z = thickness_m_ + slope_x_ * u + slope_y_ * v;
  if (shape_ != SurfaceShape::kPlane)
    z -= radius_m_ - std::sqrt(radius_m_ * radius_m_ - sag_argument_m2(u, v));
  return z;
}

Eigen::Vector2d PhantomSurface::gradient(double x, double y) const {
  const double u = x - size_x_m_ / 2, v = y - size_y_m_ / 2;
  Eigen::Vector2d g(slope_x_, slope_y_);
  if (shape_ == SurfaceShape::kPlane) return g;
  const double r2 = shape_ == SurfaceShape::kDome ? u * u + v * v : u * u;
  if (r2 > 0.99 * radius_m_ * radius_m_) return g;  // the held sag is flat
  const double w = std::sqrt(radius_m_ * radius_m_ - r2);
  g.x() -= u / w;
  if (shape_ == SurfaceShape::kDome) g.y() -= v / w;
  return g;
}

Eigen::Vector3d PhantomSurface::normal_K(double x, double y) const {
  const Eigen::Vector2d g = gradient(x, y);
  return Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
}

SurfaceFoot PhantomSurface::project(const Eigen::Vector3d& p) const {
  Eigen::Vector2d xy = p.head<2>();
  SurfaceFoot f;
  for (int i = 0; i < 12; ++i) {
    f.point_K_m = Eigen::Vector3d(xy.x(), xy.y(), height_m(xy.x(), xy.y()));
    f.normal_K = normal_K(xy.x(), xy.y());
    f.distance_m = (p - f.point_K_m).dot(f.normal_K);
    const Eigen::Vector2d next = (p - f.distance_m * f.normal_K).head<2>();
    const bool settled = (next - xy).norm() < 1e-12;
    xy = next;
    if (settled) break;
  }
  f.point_K_m = Eigen::Vector3d(xy.x(), xy.y(), height_m(xy.x(), xy.y()));
  f.normal_K = normal_K(xy.x(), xy.y());
  f.distance_m = (p - f.point_K_m).dot(f.normal_K);
  return f;
}

Eigen::Vector2d PhantomSurface::principal_curvatures_per_m() const {
  switch (shape_) {
    case SurfaceShape::kDome: return {1.0 / radius_m_, 1.0 / radius_m_};
    case SurfaceShape::kCylinder: return {1.0 / radius_m_, 0.0};
    case SurfaceShape::kPlane: break;
  }
  return Eigen::Vector2d::Zero();
}

double PhantomSurface::lowest_corner_height_m() const {
  return std::min(
      {height_m(0, 0), height_m(size_x_m_, 0), height_m(0, size_y_m_), height_m(size_x_m_, size_y_m_)});
}

}  // namespace palp::devices::sim
