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
  const double radius_m = world.config().robot.tip_radius_mm * 1e-3;
  const double force_n = contact_threshold_g * 9.80665e-3;
  const double depth_m = std::pow(force_n / (4.0 / 3.0 * e_star * std::sqrt(radius_m)), 2.0 / 3.0);
  return world.contact_stage_z_mm(stage_xy_mm) + depth_m * 1e3;
}

}  // namespace palp::testing
