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
// the bending energy of a thin plate, here on top of a quadratic trend that the energy does not
// penalise: f = a0 + a1 u + a2 v + a3 u^2 + a4 u v + a5 v^2 + sum w_i phi(|u - u_i|), with the
// weights orthogonal to all six terms. Why this one: it needs no grid (lattice points without
// contact simply drop out, and a registered sample's lattice need not be aligned with S), it
// reproduces planes and quadrics exactly (a tilted sample costs nothing, and a curved one,
// whose cap is a quadric to within r^4 / (8 R^3), costs only that), it is the smoothest surface
// through scattered points in the sense above, and for a lattice of tens to a few hundred
// points the dense solve costs microseconds to milliseconds. Why the quadratic trend: the plain
// spline (a linear trend) flattens towards the lattice's edges, where its natural boundary
// conditions let it bend no more; on a dome or a cylinder of 40 to 60 mm radius sampled on a
// 10 mm lattice that left it 0.13 to 0.30 mm off the surface near the outermost points,
// several times the lines' depth tolerance; with the trend, 0.004 to 0.037 mm. Which trend a
// fit takes is cross-validation's choice (below): a noisy plane keeps the linear one, whose
// spline it fits as well as before. A quadratic term the points cannot tell from the others
// (two rows of points say nothing of v^2) is left out, and fewer than 12 points keep the
// linear trend. lambda is chosen by generalised
// cross-validation (Craven and Wahba): it minimises n |z - f|^2 / trace(I - A(lambda))^2 over a
// log-spaced range, so noisy contact heights are smoothed to about their noise (the residual
// is then near the noise) and exact ones are interpolated. With the eigen-decomposition of
// the kernel on the polynomials' orthogonal complement, each candidate lambda costs O(n).
//
// Coordinates are centred and scaled by the points' extent inside, so lambda and the kernel's
// logarithm do not depend on the unit or on where the lattice sits on the stage.
//
// Memory and time stay linear in the number of points. The dense spline's solve holds several
// n x n matrices (about 40 n^2 bytes: 240 MB for the 2,106 points of a 1 mm lattice over the
// paper's phantom) and costs O(n^3), so up to SurfaceFitOptions::single_fit_max_points points
// get the one spline above, and more points a partition of unity of local ones: the points'
// bounding box is cut into a grid of equal tiles of about kPatchTilePoints points each; each
// tile's surface is fitted as above (plane or spline, its own smoothing by cross-validation)
// to the points within one tile of it on every side (a window three tiles wide), capped at
// kPatchMaxPoints, the nearest first; and the surface is the weighted mean of the tiles'
// surfaces, each weighted by a smooth bump over its tile and half a tile around it (zero at the
// edge with a zero slope, so the blend has a continuous normal; the outermost tiles' weights
// are extended outwards, so the surface extrapolates beyond the points as the edge tiles do).
// Every local fit reproduces a plane exactly and the weights sum to one, so the blend does too.
// The memory is the tiles' points (each point in about nine windows) and one local solve at a
// time; a height costs the few tiles whose bumps cover it, not all the points.
//
// Stage convention (scan_config.hpp): +Z presses the sample into the tip, so z is the stage Z
// at contact and a larger z is a surface further from the tip.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "palp/core/types.hpp"

namespace palp::field {

// One contact point in S (mm).
struct SurfacePoint {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double z_mm = 0.0;
};

// The local fits of a large point set (see above): a tile holds about this many points, and a
// local fit at most kPatchMaxPoints.
inline constexpr int kPatchTilePoints = 9;
inline constexpr int kPatchMaxPoints = 200;

struct SurfaceFitOptions {
  // Fewer points than this get a plane. At least 4 (a thin plate needs 3 for its plane and one
  // more to bend); 6 leaves the smoothing something to trade against.
  int min_spline_points = 6;
  // More points than this are fitted by local splines; up to this many, by one (a few MB and
  // a few tens of ms at 400). At least 4.
  int single_fit_max_points = 400;
  // Throws std::invalid_argument naming surface_fit.min_spline_points or
  // surface_fit.single_fit_max_points and its value.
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

  // kSpline when a spline (or one of the local fits) bends, kPlane otherwise.
  [[nodiscard]] SurfaceKind kind() const { return kind_; }
  [[nodiscard]] int points() const { return points_; }
  // z_observed - z_fit at the points: root mean square and largest magnitude, mm.
  [[nodiscard]] double residual_rms_mm() const { return residual_rms_mm_; }
  [[nodiscard]] double residual_max_mm() const { return residual_max_mm_; }
  // The smoothing lambda chosen (0 for a plane), in the scaled coordinates; with local fits,
  // their mean.
  [[nodiscard]] double smoothing() const { return smoothing_; }

  // The fit's size: the local fits (1: one spline or plane through all the points), the most
  // points any one of them was solved with (the solve's memory grows with its square), and the
  // numbers the surface keeps to evaluate itself.
  [[nodiscard]] int patches() const { return static_cast<int>(patches_.size()); }
  [[nodiscard]] int largest_solve_points() const { return largest_solve_points_; }
  [[nodiscard]] std::size_t stored_values() const;

 private:
  // One plane or thin-plate spline (over its quadratic trend) in its own scaled coordinates
  // u = (x - origin) / scale.
  struct Patch {
    SurfaceKind kind = SurfaceKind::kPlane;
    Eigen::Vector2d origin_mm = Eigen::Vector2d::Zero();
    double scale_mm = 1.0;
    Eigen::MatrixX2d centres;  // the points, scaled (n x 2)
    Eigen::VectorXd weights;   // kernel weights (spline only; empty for a plane)
    // z = a0 + a1 u + a2 v + a3 u^2 + a4 u v + a5 v^2 (mm); a plane's a3..a5 are 0.
    Eigen::Matrix<double, 6, 1> trend = Eigen::Matrix<double, 6, 1>::Zero();
    double smoothing = 0.0;
    [[nodiscard]] double height_mm(double x_mm, double y_mm) const;
    [[nodiscard]] Eigen::Vector2d gradient(double x_mm, double y_mm) const;
  };
  static Patch fit_patch(const Eigen::MatrixX2d& xy_mm, const Eigen::VectorXd& z_mm,
                         const SurfaceFitOptions& options);

  FittedSurface() = default;
  // The tiles' blend weights at (x, y) and their slopes, for the tiles that cover it.
  template <typename F>
  void for_each_cover(double x_mm, double y_mm, F&& f) const;

  SurfaceKind kind_ = SurfaceKind::kPlane;
  std::vector<Patch> patches_;  // tiles row-major (tiles_x_ per row); one: no blending
  Eigen::Vector2d tiles_min_mm_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d tile_mm_ = Eigen::Vector2d::Ones();
  int tiles_x_ = 1;
  int tiles_y_ = 1;
  int points_ = 0;
  int largest_solve_points_ = 0;
  double residual_rms_mm_ = 0.0;
  double residual_max_mm_ = 0.0;
  double smoothing_ = 0.0;
};

}  // namespace palp::field
