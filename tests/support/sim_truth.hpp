#pragma once
// Ground truth of the simulated rig that several suites compare scans against.

#include <cmath>

#include <Eigen/Core>

#include "palp/devices/sim/world.hpp"

namespace palp::testing {

// Where the probe cycle defines contact: the stage Z at which the simulated Hertz force of
// the tip sphere on the background silicone reaches the contact threshold, i.e. the
// untouched surface plus the threshold's indentation d = (F / ((4/3) E* sqrt(R)))^(2/3).
inline double expected_contact_z_mm(devices::sim::World& world, const Eigen::Vector2d& stage_xy_mm,
                                    double contact_threshold_g) {
  const auto& phantom = world.config().phantom;
  const double e_star =
      phantom.youngs_modulus_kpa * 1e3 / (1.0 - phantom.poisson_ratio * phantom.poisson_ratio);
  const double radius_m = world.phantom().effective_radius_m(world.config().robot.tip_radius_mm * 1e-3);
  const double force_n = contact_threshold_g * 9.80665e-3;
  const double depth_m = std::pow(force_n / (4.0 / 3.0 * e_star * std::sqrt(radius_m)), 2.0 / 3.0);
  return world.contact_stage_z_mm(stage_xy_mm) + depth_m * 1e3;
}

// The sample point (frame K, m) under the tip with the stage at (x, y) mm: the stage carries
// the sample, so K moves opposite to it, turned by the sample's yaw (World::sample_xy_under_tip_mm).
// Depends on the robot's current q, as the tip's place does.
inline Eigen::Vector2d sample_xy_under_tip_m(const devices::sim::World& world,
                                             const Eigen::Vector2d& stage_xy_mm) {
  return world.sample_xy_under_tip_mm(stage_xy_mm) * 1e-3;
}

// The simulator's local Young's modulus under the tip at stage (x, y) mm.
inline double local_modulus_pa(const devices::sim::World& world, const Eigen::Vector2d& stage_xy_mm) {
  const Eigen::Vector2d k = sample_xy_under_tip_m(world, stage_xy_mm);
  return world.phantom().modulus_pa(k.x(), k.y());
}

// The stiffness a probe `depth_mm` past the true surface at stage (x, y) must read: the
// simulator's normal force there (Hertz with the Dimitriadis finite-thickness correction, the
// balls included) over the depth, N/mm.
inline double true_stiffness_n_per_mm(const devices::sim::World& world, const Eigen::Vector2d& stage_xy_mm,
                                      double depth_mm) {
  const Eigen::Vector2d k = sample_xy_under_tip_m(world, stage_xy_mm);
  const double radius_m = world.config().robot.tip_radius_mm * 1e-3;
  return world.phantom().normal_force_n(k.x(), k.y(), depth_mm * 1e-3, radius_m) / depth_mm;
}

}  // namespace palp::testing
