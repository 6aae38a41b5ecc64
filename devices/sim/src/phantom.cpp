#include "palp/devices/sim/phantom.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "palp/core/notation.hpp"
#include "random.hpp"

namespace palp::devices::sim {

using core::mm_to_m;

Phantom::Phantom(const PhantomConfig& config)
    : config_((config.validate("simulator.phantom"), config)), surface_(config_) {
  for (const auto& b : config_.inclusions) {
    Inclusion i;
    i.centre_K_m = {mm_to_m(b.x_mm), mm_to_m(b.y_mm)};
    i.radius_m = mm_to_m(b.diameter_mm) / 2;
    i.depth_m = mm_to_m(b.depth_mm);
    i.axis_K = surface_.normal_K(i.centre_K_m.x(), i.centre_K_m.y());
    const Eigen::Vector3d place(i.centre_K_m.x(), i.centre_K_m.y(),
                                surface_.height_m(i.centre_K_m.x(), i.centre_K_m.y()));
    i.centre3_K_m = place - (i.depth_m + i.radius_m) * i.axis_K;
    inclusions_.push_back(i);
  }
  // Random Fourier modes: wave vectors ~ N(0, 1/l^2) per component give the Gaussian
  // covariance sigma^2 exp(-r^2 / (2 l^2)) (spectral representation of a stationary field).
  detail::Rng rng(config_.modulus_field.seed);
  const double l = mm_to_m(config_.modulus_field.correlation_mm);
  for (int i = 0; i < config_.modulus_field.modes; ++i) {
    const double kx = rng.normal() / l;
    const double ky = rng.normal() / l;
    const double phase = 2.0 * std::numbers::pi * rng.uniform();
    modes_.push_back({kx, ky, phase});
  }
}

bool Phantom::inside_footprint(double x, double y) const {
  return x >= 0 && y >= 0 && x <= mm_to_m(config_.size_mm[0]) && y <= mm_to_m(config_.size_mm[1]);
}

double Phantom::surface_height_m(double x, double y) const { return surface_.height_m(x, y); }

Eigen::Vector3d Phantom::surface_normal_K(double x, double y) const { return surface_.normal_K(x, y); }

double Phantom::effective_radius_m(double sphere_radius_m) const {
  const Eigen::Vector2d k = surface_.principal_curvatures_per_m();
  const double inv_r = 1.0 / sphere_radius_m;
  return 1.0 / std::sqrt((inv_r + k.x()) * (inv_r + k.y()));
}

double Phantom::field(double x, double y) const {
  if (modes_.empty() || config_.modulus_field.relative_std == 0.0) return 0.0;
  double sum = 0.0;
  for (const auto& m : modes_) sum += std::cos(m.kx * x + m.ky * y + m.phase);
  return config_.modulus_field.relative_std * std::sqrt(2.0 / static_cast<double>(modes_.size())) * sum;
}

double Phantom::modulus_pa(double x, double y) const {
  // Clamped so that an extreme draw never gives a non-physical modulus.
  return core::kpa_to_pa(config_.youngs_modulus_kpa) * std::max(0.2, 1.0 + field(x, y));
}

double Phantom::layer_thickness_m(double x, double y) const {
  const double top = surface_height_m(x, y);
  double h = top;  // the block's local thickness over its rigid base
  const Eigen::Vector3d p(x, y, top);
  for (const auto& b : inclusions_) {
    // Across and along the ball's axis: h(rho) = h0 + R_b - sqrt(R_b^2 - rho^2) on a level top
    // (phantom-physics.md), the distance along the axis from the ball's surface up to p.
    const Eigen::Vector3d w = p - b.centre3_K_m;
    const double along = w.dot(b.axis_K);
    const double rho = (w - along * b.axis_K).norm();
    if (rho >= b.radius_m) continue;
    h = std::min(h, along - std::sqrt(b.radius_m * b.radius_m - rho * rho));
  }
  return std::max(h, 1e-6);
}

double Phantom::hertz_force_n(double reduced_modulus_pa, double radius_m, double depth_m) {
  if (depth_m <= 0) return 0.0;
  return 4.0 / 3.0 * reduced_modulus_pa * std::sqrt(radius_m) * std::pow(depth_m, 1.5);
}

double Phantom::dimitriadis_factor(double chi) {
  // Dimitriadis et al., Biophys. J. 82 (2002), bonded layer, nu ~ 0.5.
  return 1.0 + 1.133 * chi + 1.283 * chi * chi + 0.769 * chi * chi * chi + 0.0975 * chi * chi * chi * chi;
}

double Phantom::saturate_chi(double chi, double chi_max) {
  // The polynomial is a fit for chi up to about 1; beyond that it is extrapolation, so chi is
  // bent smoothly onto the asymptote chi_max (identity to ~1 % below chi_max / 2).
  const double r = chi / chi_max;
  return chi / std::pow(1.0 + r * r * r * r, 0.25);
}

double Phantom::normal_force_n(double x, double y, double depth_m, double sphere_radius_m) const {
  if (depth_m <= 0) return 0.0;
  const double nu = config_.poisson_ratio;
  const double e_star = modulus_pa(x, y) / (1.0 - nu * nu);
  const double r_eff = effective_radius_m(sphere_radius_m);
  const double chi = std::sqrt(r_eff * depth_m) / layer_thickness_m(x, y);
  return hertz_force_n(e_star, r_eff, depth_m) *
         dimitriadis_factor(saturate_chi(chi, config_.thin_layer_chi_max));
}

double Phantom::stiffness_n_per_m(double x, double y, double depth_m, double sphere_radius_m) const {
  return depth_m > 0 ? normal_force_n(x, y, depth_m, sphere_radius_m) / depth_m : 0.0;
}

PhantomContact Phantom::contact(const Eigen::Vector3d& c, double radius, const Eigen::Vector3d& v) const {
  PhantomContact out;
  // The foot of the sphere's centre on the top and the signed distance along its normal;
  // the deepest point of the sphere is c - R n.
  const SurfaceFoot foot = surface_.project(c);
  const Eigen::Vector3d& n = foot.normal_K;
  out.normal_K = n;
  out.point_K_m = foot.point_K_m.head<2>();
  if (!inside_footprint(foot.point_K_m.x(), foot.point_K_m.y()))
    return out;  // off the block: nothing to touch
  const double d = radius - foot.distance_m;
  if (d <= 0) return out;
  out.in_contact = true;
  out.penetration_m = d;
  out.modulus_pa = modulus_pa(out.point_K_m.x(), out.point_K_m.y());
  out.layer_thickness_m = layer_thickness_m(out.point_K_m.x(), out.point_K_m.y());
  const double r_eff = effective_radius_m(radius);
  out.chi = std::sqrt(r_eff * d) / out.layer_thickness_m;
  out.thin_layer_factor = dimitriadis_factor(saturate_chi(out.chi, config_.thin_layer_chi_max));
  const double nu = config_.poisson_ratio;
  out.normal_force_n = hertz_force_n(out.modulus_pa / (1.0 - nu * nu), r_eff, d) * out.thin_layer_factor;
  // Coulomb friction opposing the sphere's sliding velocity in the tangent plane.
  const Eigen::Vector3d v_t = v - v.dot(n) * n;
  const double v0 = mm_to_m(config_.friction_velocity_mm_per_s);
  out.friction_force_K =
      -config_.friction_coefficient * out.normal_force_n * v_t / std::sqrt(v_t.squaredNorm() + v0 * v0);
  out.force_K = out.normal_force_n * n + out.friction_force_K;
  return out;
}

}  // namespace palp::devices::sim
