#pragma once
// Shared fixtures of the core tests: parameter sets and random configurations.

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "palp/core/notation.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"

namespace palp::core::testing {

// Table II with the length that reproduces Table III.
inline RobotParameters table_iii_parameters() {
  RobotParameters p = table_ii_parameters();
  p.length_m = 0.055;
  return p;
}

// The rig calibration of Section III, Eq. (32).
inline RobotParameters calibrated_parameters() {
  RobotParameters p = table_ii_parameters();
  p.kappa = 1.169;
  p.theta_c_rad = deg_to_rad(15.21);
  return p;
}

// Nominal and calibrated, for tests that must hold for both.
inline std::vector<RobotParameters> nominal_and_calibrated() {
  return {table_ii_parameters(), calibrated_parameters()};
}

// A bent configuration away from straight (theta_L in [10, 80] deg), any delta.
inline Configuration random_bent_configuration(std::mt19937& rng) {
  std::uniform_real_distribution<double> theta(deg_to_rad(10.0), deg_to_rad(80.0));
  std::uniform_real_distribution<double> delta(-std::numbers::pi, std::numbers::pi);
  return {theta(rng), delta(rng)};
}

inline double wrap_angle(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

}  // namespace palp::core::testing
