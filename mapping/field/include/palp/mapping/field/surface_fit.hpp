#pragma once
// A smooth height surface z(x, y) through contact points measured in the stage frame S
// (stage MPos, mm): the contact heights of a registration lattice, so that a sliding row can
// follow the sample at a constant depth.
//
// Few points (fewer than SurfaceFitOptions::min_spline_points), or points on one line, get a
// least-squares plane: a smooth surface needs more constraints than its unknowns. Points on
// one line fit the line along them and are level across it (the minimum-norm solution), the
// only slope they say anything about; points all at one place fit their mean height.
//
// Otherwise a thin-plate spline with a smoothing term: it minimises
//   (1/n) sum (z_i - f(x_i, y_i))^2 + lambda * integral (f_xx^2 + 2 f_xy^2 + f_yy^2),
// the bending energy of a thin plate. Why this one: it needs no grid (lattice points without
// contact simply drop out, and a registered sample's lattice need not be aligned with S), it
// reproduces planes exactly (a tilted sample costs nothing), it is the smoothest surface
// through scattered points in the sense above, and for a lattice of tens to a few hundred
// points the dense solve costs microseconds to milliseconds. lambda is chosen by generalised
// cross-validation (Craven and Wahba): it minimises n |z - f|^2 / trace(I - A(lambda))^2 over a
// log-spaced range, so noisy contact heights are smoothed to about their noise (the residual
// is then near the noise) and exact ones are interpolated. With the eigen-decomposition of
// the kernel on the polynomials' orthogonal complement, each candidate lambda costs O(n).
//
// Coordinates are centred and scaled by the points' extent inside, so lambda and the kernel's
// logarithm do not depend on the unit or on where the lattice sits on the stage.
//
// Stage convention (scan_config.hpp): +Z presses the sample into the tip, so z is the stage Z
// at contact and a larger z is a surface further from the tip.

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "palp/core/types.hpp"

namespace palp::mapping {

// One contact point in S (mm).
struct SurfacePoint {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double z_mm = 0.0;
};

struct SurfaceFitOptions {
  // Fewer points than this get a plane. At least 4 (a thin plate needs 3 for its plane and one
  // more to bend); 6 leaves the smoothing something to trade against.
  int min_spline_points = 6;
  // Throws std::invalid_argument naming surface_fit.min_spline_points and its value.
  void validate() const;
};

enum class SurfaceKind { kPlane, kSpline };
const char* to_string(SurfaceKind kind);  // "plane", "spline"

class FittedSurface {
 public:
  // Throws std::invalid_argument for fewer than 3 points, a non-finite coordinate (naming the
  // point's index, the coordinate and its value) or invalid options.
  static FittedSurface fit(std::span<const SurfacePoint> points_S_mm, const SurfaceFitOptions& options = {});

  // Stage Z of the surface at stage (x_mm, y_mm).
  [[nodiscard]] double height_mm(double x_mm, double y_mm) const;
  // (dz/dx, dz/dy), mm per mm.
  [[nodiscard]] Eigen::Vector2d gradient(double x_mm, double y_mm) const;
  // The unit normal of the surface in S, towards the tip: normalise(-dz/dx, -dz/dy, 1). The
  // tip approaches along -Z relative to the sample, so this is the direction the tissue pushes
  // the tip, [0, 0, 1] for a level sample (geometry.contact_normal's default in S).
  [[nodiscard]] core::Vector3 normal_S(double x_mm, double y_mm) const;

  [[nodiscard]] SurfaceKind kind() const { return kind_; }
  [[nodiscard]] int points() const { return static_cast<int>(centres_.rows()); }
  // z_observed - z_fit at the points: root mean square and largest magnitude, mm.
  [[nodiscard]] double residual_rms_mm() const { return residual_rms_mm_; }
  [[nodiscard]] double residual_max_mm() const { return residual_max_mm_; }
  // The smoothing lambda chosen (0 for a plane), in the scaled coordinates.
  [[nodiscard]] double smoothing() const { return smoothing_; }

 private:
  FittedSurface() = default;
  // Scaled coordinates u = (x - origin) / scale.
  [[nodiscard]] Eigen::Vector2d scaled(double x_mm, double y_mm) const;

  SurfaceKind kind_ = SurfaceKind::kPlane;
  Eigen::Vector2d origin_mm_ = Eigen::Vector2d::Zero();
  double scale_mm_ = 1.0;
  Eigen::MatrixX2d centres_;  // the points, scaled (n x 2)
  Eigen::VectorXd weights_;   // kernel weights (spline only; empty for a plane)
  Eigen::Vector3d affine_;    // z = a0 + a1 u + a2 v (mm)
  double residual_rms_mm_ = 0.0;
  double residual_max_mm_ = 0.0;
  double smoothing_ = 0.0;
};

}  // namespace palp::mapping
