#include "palp/core/robot_parameters.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"

namespace palp::core {
namespace {

// I = pi/64 (d_o^4 - d_i^4) for a tube.
double tube_second_moment_m4(double outer_m, double inner_m) {
  return std::numbers::pi / 64.0 * (std::pow(outer_m, 4) - std::pow(inner_m, 4));
}

std::string str(double value) {
  std::ostringstream s;
  s.precision(12);
  s << value;
  return s.str();
}

void require_positive(const char* key, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw ConfigError(key, "must be a positive finite number, got " + str(value));
  }
}

void require_tube(const char* outer_key, double outer_m, const char* inner_key, double inner_m) {
  require_positive(outer_key, outer_m);
  if (!std::isfinite(inner_m) || inner_m < 0.0 || inner_m >= outer_m) {
    throw ConfigError(inner_key, "must be in [0, " + std::string(outer_key) + " = " + str(outer_m) +
                                     "), got " + str(inner_m));
  }
}

}  // namespace

double RobotParameters::bending_stiffness_primary_nm2() const {
  return youngs_modulus_primary_pa *
         tube_second_moment_m4(outer_diameter_primary_m, inner_diameter_primary_m);
}

double RobotParameters::bending_stiffness_secondary_nm2() const {
  return youngs_modulus_secondary_pa *
         tube_second_moment_m4(outer_diameter_secondary_m, inner_diameter_secondary_m);
}

void RobotParameters::validate() const {
  require_positive("length_m", length_m);
  require_positive("pitch_radius_m", pitch_radius_m);
  // The three backbones must not be collinear with the primary one: beta in (0, pi).
  if (!std::isfinite(division_angle_rad) || division_angle_rad <= 1e-3 ||
      division_angle_rad >= std::numbers::pi - 1e-3) {
    throw ConfigError("division_angle_rad", "must be in (0, pi), got " + str(division_angle_rad));
  }
  require_positive("youngs_modulus_primary_pa", youngs_modulus_primary_pa);
  require_positive("youngs_modulus_secondary_pa", youngs_modulus_secondary_pa);
  require_tube("outer_diameter_primary_m", outer_diameter_primary_m, "inner_diameter_primary_m",
               inner_diameter_primary_m);
  require_tube("outer_diameter_secondary_m", outer_diameter_secondary_m, "inner_diameter_secondary_m",
               inner_diameter_secondary_m);
  if (!std::isfinite(kappa) || kappa < 0.5 || kappa > 2.0) {
    throw ConfigError("kappa", "must be in [0.5, 2] (a calibration gain near 1), got " + str(kappa));
  }
  if (!std::isfinite(theta_c_rad) || std::abs(theta_c_rad) > std::numbers::pi / 4.0) {
    throw ConfigError("theta_c_rad", "must be in [-pi/4, pi/4], got " + str(theta_c_rad));
  }
  if (!std::isfinite(theta_L_min_rad) || theta_L_min_rad < 0.0 || theta_L_min_rad >= kTheta0) {
    throw ConfigError("theta_L_min_rad", "must be in [0, pi/2), got " + str(theta_L_min_rad));
  }
  // L_i = L + r cos(delta_i) (kappa theta_L - theta_c - theta_0), Eq. (33), must stay
  // positive for every theta_L in [0, theta_0 + pi/2].
  const double worst_bend = std::max(kappa * std::numbers::pi - kTheta0, kTheta0) + std::abs(theta_c_rad);
  if (length_m - pitch_radius_m * worst_bend <= 0.1 * length_m) {
    throw ConfigError("pitch_radius_m", "too large for length_m = " + str(length_m) +
                                            ": a secondary backbone would shrink below 10% of L, got " +
                                            str(pitch_radius_m));
  }
}

RobotParameters table_ii_parameters() { return RobotParameters{}; }

}  // namespace palp::core
