#pragma once
// Kinematics of one continuum segment with a circular-arc shape (Section II-B,
// Appendix A/B), with the calibration of Section III-B.

#include <Eigen/Geometry>

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"

namespace palp::core {

// Pose of the end disk: p_BT_B by Eqs. (39)-(40), R_BE and R_BG.
struct TipPose {
  Vector3 p_BT_B = Vector3::Zero();
  Matrix3 R_BE = Matrix3::Identity();  // end disk frame
  Matrix3 R_BG = Matrix3::Identity();  // gripper frame, x_G towards backbone 1
};

// Throws std::invalid_argument if psi is not finite or theta_L is outside
// [params.theta_L_min_rad, kTheta0 + pi/2]. The functions below also validate params
// (RobotParameters::validate) and psi, and throw the same way.
void validate_configuration(const RobotParameters& params, const Configuration& psi);

// delta_i = delta + (i - 1) beta, Eq. (36).
Vector3 backbone_angles(const RobotParameters& params, double delta_rad);

// Inverse kinematics: joint displacements q_i = L_i - L (m), Eqs. (1)-(2), calibrated (33).
Vector3 joint_positions(const RobotParameters& params, const Configuration& psi);

// Backbone lengths L_i (m), Eq. (33) (Eq. (1) when kappa = 1, theta_c = 0).
Vector3 backbone_lengths(const RobotParameters& params, const Configuration& psi);

// Direct kinematics from q, Eqs. (3)-(4), using all three q_i in a least-squares
// sense (robust where one Delta_i is near zero, and blind to a common-mode offset of q),
// inverting the calibration (33). (theta_L, delta) and (2 theta_0 - theta_L, delta + pi)
// give the same q in the nominal model; the bending side is returned: kappa theta_L -
// theta_c <= theta_0 (theta_L <= kTheta0 when nominal), delta in (-pi, pi], and delta = 0
// at straight.
Configuration configuration_from_joints(const RobotParameters& params, const Vector3& q_m);

// Tip pose, Eqs. (39)-(40), continuous at straight. R_BE = Rz(-delta) Ry(theta_0 - theta_L);
// R_BG = R_BE Rz(delta), whose angular velocity is J_x_psi's angular rows, Eq. (42).
TipPose tip_pose(const RobotParameters& params, const Configuration& psi);

// J_x_psi (6x2), Eq. (6), linear rows in m/rad; the limit (7) and a series
// expansion near theta_0 keep it continuous (no 0/0).
Matrix62 twist_jacobian(const RobotParameters& params, const Configuration& psi);

// J_q_psi (3x2), Eq. (9), calibrated Eq. (34); q_dot = J_q_psi psi_dot.
Matrix32 joint_jacobian(const RobotParameters& params, const Configuration& psi);

}  // namespace palp::core
