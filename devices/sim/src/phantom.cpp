#include "palp/devices/sim/phantom.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "palp/core/notation.hpp"
#include "random.hpp"

namespace palp::devices::sim {

using core::mm_to_m;

Phantom::Phantom(const PhantomConfig& config) : config_(config) {
  config_.validate("simulator.phantom");
  slope_x_ = std::tan(core::deg_to_rad(config_.tilt_x_deg));
  slope_y_ = std::tan(core::deg_to_rad(config_.tilt_y_deg));
  for (const auto& b : config_.inclusions) {
    inclusions_.push_back(
        {{mm_to_m(b.x_mm), mm_to_m(b.y_mm)}, mm_to_m(b.diameter_mm) / 2, mm_to_m(b.depth_mm)});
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

double Phantom::surface_height_m(double x, double y) const {
  return mm_to_m(config_.thickness_mm) + slope_x_ * (x - mm_to_m(config_.size_mm[0]) / 2) +
         slope_y_ * (y - mm_to_m(config_.size_mm[1]) / 2);
}

Eigen::Vector3d Phantom::surface_normal_K() const {
  return Eigen::Vector3d(-slope_x_, -slope_y_, 1.0).normalized();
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
  for (const auto& b : inclusions_) {
    const double rho = std::hypot(x - b.centre_K_m.x(), y - b.centre_K_m.y());
    if (rho >= b.radius_m) continue;
    // Ball top is depth below the surface at the ball's axis; h(rho) = h0 + R_b - sqrt(R_b^2 - rho^2)
    // for an untilted surface (phantom-physics.md), measured vertically.
    const double ball_top = surface_height_m(b.centre_K_m.x(), b.centre_K_m.y()) - b.depth_m;
    const double ball_z = ball_top - b.radius_m + std::sqrt(b.radius_m * b.radius_m - rho * rho);
    h = std::min(h, top - ball_z);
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
  const double chi = std::sqrt(sphere_radius_m * depth_m) / layer_thickness_m(x, y);
  return hertz_force_n(e_star, sphere_radius_m, depth_m) *
         dimitriadis_factor(saturate_chi(chi, config_.thin_layer_chi_max));
}

double Phantom::stiffness_n_per_m(double x, double y, double depth_m, double sphere_radius_m) const {
  return depth_m > 0 ? normal_force_n(x, y, depth_m, sphere_radius_m) / depth_m : 0.0;
}

PhantomContact Phantom::contact(const Eigen::Vector3d& c, double radius, const Eigen::Vector3d& v) const {
  PhantomContact out;
  const Eigen::Vector3d n = surface_normal_K();
  out.normal_K = n;
  // Signed distance of the sphere centre from the top plane; the deepest point of the
  // sphere is c - R n, its foot on the plane is the contact point.
  const Eigen::Vector3d p0(0.0, 0.0, surface_height_m(0.0, 0.0));
  const double dist = (c - p0).dot(n);
  const Eigen::Vector3d foot = c - dist * n;
  out.point_K_m = foot.head<2>();
  if (!inside_footprint(foot.x(), foot.y())) return out;  // off the block: nothing to touch
  const double d = radius - dist;
  if (d <= 0) return out;
  out.in_contact = true;
  out.penetration_m = d;
  out.modulus_pa = modulus_pa(foot.x(), foot.y());
  out.layer_thickness_m = layer_thickness_m(foot.x(), foot.y());
  out.chi = std::sqrt(radius * d) / out.layer_thickness_m;
  out.thin_layer_factor = dimitriadis_factor(saturate_chi(out.chi, config_.thin_layer_chi_max));
  const double nu = config_.poisson_ratio;
  out.normal_force_n = hertz_force_n(out.modulus_pa / (1.0 - nu * nu), radius, d) * out.thin_layer_factor;
  // Coulomb friction opposing the sphere's sliding velocity in the tangent plane.
  const Eigen::Vector3d v_t = v - v.dot(n) * n;
  const double v0 = mm_to_m(config_.friction_velocity_mm_per_s);
  out.friction_force_K =
      -config_.friction_coefficient * out.normal_force_n * v_t / std::sqrt(v_t.squaredNorm() + v0 * v0);
  out.force_K = out.normal_force_n * n + out.friction_force_K;
  return out;
}

}  // namespace palp::devices::sim
