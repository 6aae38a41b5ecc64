#pragma once
// The shape of the phantom's top in its own frame K (SI, m): a height field over K's xy,
//   z(x, y) = thickness + tan(tilt_x) u + tan(tilt_y) v - sag(u, v),  (u, v) = (x, y) - centre,
// with sag = 0 for a plane, R - sqrt(R^2 - u^2) for a cylinder (its axis along K's y) and
// R - sqrt(R^2 - u^2 - v^2) for a dome (a sphere cap). The tilt is a shear added to the
// shape, not a rotation of it: at the few degrees a sample lies tilted the two differ by far
// less than the depth tolerance, and the shear keeps the top at the centre where it was.
//
// project() finds the point of the top nearest a sphere's centre (its foot) by a fixed-point
// iteration along the local normal: exact in one step on a plane, and converging by the
// ratio distance / R per step on the curved shapes, where the distance is a tip radius and R
// tens of mm. Off the footprint the sag is held at its value on a circle just inside R, so
// the height stays finite wherever a caller asks (no contact is made there anyway).

#include <Eigen/Core>

#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

struct SurfaceFoot {
  Eigen::Vector3d point_K_m = Eigen::Vector3d::Zero();  // on the top
  Eigen::Vector3d normal_K = Eigen::Vector3d::UnitZ();  // outward unit normal there
  double distance_m = 0.0;                              // signed, along normal_K (> 0 above)
};

class PhantomSurface {
 public:
  // No validation: PhantomConfig::validate uses this to check the shape it describes.
  explicit PhantomSurface(const PhantomConfig& config);

  double height_m(double x_m, double y_m) const;
  Eigen::Vector2d gradient(double x_m, double y_m) const;  // dz/dx, dz/dy
  Eigen::Vector3d normal_K(double x_m, double y_m) const;  // outward unit normal
  SurfaceFoot project(const Eigen::Vector3d& p_K_m) const;
  // The shape's principal curvatures (1/m, > 0 convex): (1/R, 1/R) for a dome, (1/R, 0) for
  // a cylinder, (0, 0) for a plane; the tilt's shear changes them by O(tilt^2), neglected.
  Eigen::Vector2d principal_curvatures_per_m() const;
  // The lowest top height over the footprint's corners: the top is concave (a plane less a
  // convex sag), so its minimum over the rectangle is at a corner.
  double lowest_corner_height_m() const;

 private:
  double sag_argument_m2(double u, double v) const;  // the squared radius the sag sees

  SurfaceShape shape_;
  double size_x_m_, size_y_m_, thickness_m_;
  double slope_x_, slope_y_;
  double radius_m_;
};

}  // namespace palp::devices::sim
