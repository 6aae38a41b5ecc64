#pragma once
// The untouched surface of a probed sample, from the contact points fitted to its curves: the
// lowest-degree polynomial z(x, y) that the contacts do not refute, fitted to them robustly.
//
// Why a surface at all: one curve places its contact to its noise, 0.058 mm on 30 kPa silicone
// at the paper's load-cell noise (0.011 mm on 200 kPa); a stroke slow enough to do better costs
// 13 times the rig time. The sample's surface is one smooth sheet, and a scan's contacts
// together place it far better than each alone: a plane through the 45 contacts of an
// 8 x 4 mm raster leaves a quarter of one's scatter.
// Why a polynomial and not a local smoother: over a hard inclusion a curve's fitted contact
// lies deep (its cover stiffens as it thins, and a Hertz fit takes that for a later contact:
// 0.06 to 0.11 mm over the paper phantom's balls), while the surface there is as flat as
// anywhere. A smoother that follows the contacts within a few millimetres follows that bias too;
// a surface of a few terms over the whole scan follows it far less, and the caller leaves such
// contacts out first (stiffness_surface.hpp). The price is a surface that can only be smooth: a
// step, a groove or a bump a few millimetres wide is no polynomial of degree 4, and the
// residuals then say so (residual_scale_mm against the contacts' own uncertainty), so that the
// caller keeps each curve's own contact there.
//
// How: the monomials u^i v^j, i + j <= d, in coordinates centred on the points and scaled by
// their half extent (|u|, |v| <= 1). The most flexible degree the points allow (at most
// max_degree, at least four times as many points as terms plus three, no power beyond the
// distinct coordinates along its axis) is fitted first, by least squares over the contacts
// within clip_sigmas robust deviations of it (1.4826 times the median absolute residual of all
// of them), refitted until that set holds still. Over that set every lower degree is fitted too,
// and the lowest that an F test at `significance` does not reject against the most flexible one
// is the surface, clipped again on its own residuals. Three deviations keep 99.7 % of Gaussian
// noise. Four points a term keep a degree 4 of 15 terms off a 45-point raster, where it follows
// the noise enough to pass the F test one time in seven. Planes and quadrics come out exactly,
// and the degree follows the points: a level or tilted sample keeps its plane (3 terms, the
// least noise), a dome of 60 mm radius over 25 mm gets degree 3 or 4 (its r^4 / (8 R^3) is
// 0.06 mm at the corners).
//
// Stage convention (scan_config.hpp): +Z presses the sample into the tip, so z is the stage Z
// at contact and a larger z is a surface further from the tip.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "palp/mapping/field/surface_fit.hpp"

namespace palp::field {

struct ContactSurfaceOptions {
  int max_degree = 4;
  // The F test's level: the chance that a surface of a lower degree is refused for noise alone.
  double significance = 0.01;
  // Contacts further from the fit than this many robust deviations are left out.
  double clip_sigmas = 3.0;
  // Throws std::invalid_argument naming the field and its value: max_degree in [1, 4],
  // significance in (0, 0.5), clip_sigmas >= 2.
  void validate() const;
};

class ContactSurface {
 public:
  // Throws std::invalid_argument for fewer than 3 points, a non-finite coordinate (naming the
  // point and the coordinate) or invalid options.
  static ContactSurface fit(std::span<const SurfacePoint> points_S_mm,
                            const ContactSurfaceOptions& options = {});

  // Stage Z of the surface at stage (x_mm, y_mm), and its standard uncertainty there (the
  // weighted least-squares covariance of the coefficients, scaled by the residuals).
  [[nodiscard]] double height_mm(double x_mm, double y_mm) const;
  [[nodiscard]] double height_sigma_mm(double x_mm, double y_mm) const;
  // (dz/dx, dz/dy), mm per mm.
  [[nodiscard]] Eigen::Vector2d gradient(double x_mm, double y_mm) const;

  [[nodiscard]] int degree() const { return degree_; }
  [[nodiscard]] int terms() const { return static_cast<int>(coefficients_.size()); }
  [[nodiscard]] int points() const { return static_cast<int>(weights_.size()); }
  // 1 for each point the surface was fitted to, 0 for one left out, in the order given.
  [[nodiscard]] const std::vector<double>& weights() const { return weights_; }
  [[nodiscard]] int outliers() const;
  // The residuals' robust standard deviation (1.4826 x their median absolute value), mm: the
  // contacts' scatter about the surface.
  [[nodiscard]] double residual_scale_mm() const { return residual_scale_mm_; }

 private:
  ContactSurface() = default;
  [[nodiscard]] Eigen::VectorXd basis(double x_mm, double y_mm) const;

  Eigen::Vector2d origin_mm_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d half_extent_mm_ = Eigen::Vector2d::Ones();
  std::vector<Eigen::Vector2i> powers_;  // (i, j) of each term u^i v^j
  Eigen::VectorXd coefficients_;
  Eigen::MatrixXd covariance_;  // of the coefficients, mm^2
  std::vector<double> weights_;
  int degree_ = 0;
  double residual_scale_mm_ = 0.0;
};

}  // namespace palp::field
