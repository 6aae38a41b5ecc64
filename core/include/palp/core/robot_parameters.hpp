#pragma once
// Geometry, material and calibration of one continuum segment (Table II, Section III).

#include <string>

namespace palp::core {

struct RobotParameters {
  double length_m = 0.050;        // L, primary backbone (Table II; 0.055 reproduces Table III)
  double pitch_radius_m = 0.003;  // r
  double division_angle_rad = 2.0943951023931953;  // beta = 2 pi / 3
  double youngs_modulus_primary_pa = 62e9;         // E_p
  double youngs_modulus_secondary_pa = 62e9;       // E_s
  double outer_diameter_primary_m = 0.889e-3;      // d_op
  double inner_diameter_primary_m = 0.762e-3;      // d_ip
  double outer_diameter_secondary_m = 0.889e-3;    // d_os
  double inner_diameter_secondary_m = 0.762e-3;    // d_is
  // Calibration of Section III, Eqs. (32)-(33): actual theta_L -> kappa theta_L - theta_c.
  // kappa = 1, theta_c = 0 is the nominal model; the paper's rig measured 1.169, 15.21 deg.
  double kappa = 1.0;
  double theta_c_rad = 0.0;
  // Lowest commanded theta_L accepted (the most bent configuration).
  double theta_L_min_rad = 0.0;

  // E_p I_p and E_s I_s in N m^2, with I = pi/64 (d_o^4 - d_i^4).
  double bending_stiffness_primary_nm2() const;
  double bending_stiffness_secondary_nm2() const;

  // Throws std::invalid_argument naming the offending field and its value.
  void validate() const;
};

// The paper's Table II values; `length_m` 0.055 reproduces Table III.
RobotParameters table_ii_parameters();

}  // namespace palp::core
