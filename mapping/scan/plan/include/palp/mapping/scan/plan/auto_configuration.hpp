#pragma once
// `robot.configuration = "auto"`: the configuration whose sensed force along the contact
// normal is least sensitive to joint-force noise (core::force_noise_gain), away from the
// straight configuration where sensing degrades to rank 1.

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"

namespace palp::scan {

// Searches theta_L over [max(theta_L_min, 10 deg), 80 deg] and delta over a full turn on
// a 2.5 deg grid, then refines around the best cell. Throws std::invalid_argument for a
// zero normal.
core::Configuration best_sensing_configuration(const core::RobotParameters& params,
                                               const core::Vector3& normal_B);

}  // namespace palp::scan
