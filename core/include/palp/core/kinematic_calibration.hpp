#pragma once
// The kinematic calibration of Section III-B: commands issued by the nominal inverse
// kinematics (Eq. (1)) bend the robot less than asked, and a linear regression of the
// actual theta_L against the desired one gives Eq. (32), theta_desired = kappa theta_actual
// - theta_c, which the calibrated model then inverts (Eqs. (33)-(34)).

#include <string>
#include <vector>

#include "palp/core/types.hpp"

namespace palp::core {

struct KinematicFit {
  double kappa = 1.0;
  double theta_c_rad = 0.0;
  double rms_rad = 0.0;    // RMS of the residuals of the actual angles about the fitted line
  double r_squared = 1.0;  // of the regression of the actual angles on the desired ones
  int points = 0;
};

// Least squares of Eq. (32) over pairs (desired, actual) in radians. The desired angles are
// exact (commanded) and the measured ones carry the noise, so the regression is of the
// actual on the desired angle: actual = (desired + theta_c) / kappa, a line a desired + b
// with kappa = 1 / a and theta_c = b / a. Throws std::invalid_argument for fewer than three
// pairs, sizes that differ, a value that is not finite, or desired angles that do not span
// at least 1 degree (no slope can be fitted).
KinematicFit fit_kinematic_calibration(const std::vector<double>& desired_rad,
                                       const std::vector<double>& actual_rad);

// Plausibility of a fit, as sentences for the operator (empty: nothing to say): a poor fit
// (R^2 below 0.995, or residual RMS above 1 degree), kappa outside [0.8, 1.5], |theta_c| above
// 30 degrees.
std::vector<std::string> kinematic_fit_warnings(const KinematicFit& fit);

// theta_L of the end disk from its orientation R_BE: the angle between z_E and z_B is
// theta_0 - theta_L (R_BE = Rz(-delta) Ry(theta_0 - theta_L), Eqs. (39)-(40)), taken on the
// bending side (theta_L <= theta_0), as a tracker or a camera sees the end disk.
double theta_L_from_end_disk(const Matrix3& R_BE);

}  // namespace palp::core
