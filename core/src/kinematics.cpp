#include "palp/core/kinematics.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "model_terms.hpp"
#include "palp/core/notation.hpp"

namespace palp::core {
namespace {

Matrix3 rot_z(double a) { return Eigen::AngleAxisd(a, Vector3::UnitZ()).toRotationMatrix(); }
Matrix3 rot_y(double a) { return Eigen::AngleAxisd(a, Vector3::UnitY()).toRotationMatrix(); }

// kappa theta_L - theta_c - theta_0: the commanded bend of Eq. (33).
double commanded_bend(const RobotParameters& params, double theta_L) {
  return params.kappa * theta_L - params.theta_c_rad - kTheta0;
}

}  // namespace

void validate_configuration(const RobotParameters& params, const Configuration& psi) {
  const double max_theta = kTheta0 + std::numbers::pi / 2.0;
  if (!std::isfinite(psi.theta_L_rad) || psi.theta_L_rad < params.theta_L_min_rad ||
      psi.theta_L_rad > max_theta) {
    std::ostringstream msg;
    msg << "theta_L_rad must be in [" << params.theta_L_min_rad << ", " << max_theta << "], got "
        << psi.theta_L_rad;
    throw std::invalid_argument(msg.str());
  }
  if (!std::isfinite(psi.delta_rad)) {
    std::ostringstream msg;
    msg << "delta_rad must be finite, got " << psi.delta_rad;
    throw std::invalid_argument(msg.str());
  }
}

Vector3 backbone_angles(const RobotParameters& params, double delta_rad) {
  const double b = params.division_angle_rad;
  return {delta_rad, delta_rad + b, delta_rad + 2.0 * b};  // Eq. (36)
}

Vector3 joint_positions(const RobotParameters& params, const Configuration& psi) {
  params.validate();
  validate_configuration(params, psi);
  const auto trig = detail::backbone_trig(params, std::cos(psi.delta_rad), std::sin(psi.delta_rad));
  // q_i = Delta_i (kappa theta_L - theta_c - theta_0), Delta_i = r cos(delta_i), Eqs. (1)-(2), (33).
  return params.pitch_radius_m * commanded_bend(params, psi.theta_L_rad) * trig.cos_delta_i;
}

Vector3 backbone_lengths(const RobotParameters& params, const Configuration& psi) {
  return Vector3::Constant(params.length_m) + joint_positions(params, psi);
}

Configuration configuration_from_joints(const RobotParameters& params, const Vector3& q_m) {
  params.validate();
  if (!q_m.allFinite()) {
    std::ostringstream msg;
    msg << "q_m must be finite, got [" << q_m.transpose() << "]";
    throw std::invalid_argument(msg.str());
  }
  // q_i = r bend (cos(delta) cos((i-1) beta) - sin(delta) sin((i-1) beta)) = A [a b]^T with
  // a = r bend cos(delta), b = r bend sin(delta). Solving all three rows in least squares
  // generalises Eqs. (3)-(4) (which use q_1 and q_2 only and divide by Delta_i) and
  // ignores a common-mode offset of q when beta = 2 pi / 3.
  const auto trig = detail::backbone_trig(params, 1.0, 0.0);
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = trig.cos_delta_i;
  A.col(1) = -trig.sin_delta_i;
  const Vector2 ab = (A.transpose() * A).ldlt().solve(A.transpose() * q_m);
  const double rho = ab.norm();
  Configuration psi;
  double bend = 0.0;
  if (rho > 1e-15 * params.length_m) {
    // The bending side: bend <= 0, then delta = atan2(-b, -a), which is Eq. (4).
    bend = -rho / params.pitch_radius_m;
    psi.delta_rad = std::atan2(-ab(1), -ab(0));
  }
  // Invert the calibration (33): kappa theta_L - theta_c - theta_0 = bend.
  psi.theta_L_rad = (bend + params.theta_c_rad + kTheta0) / params.kappa;
  return psi;
}

TipPose tip_pose(const RobotParameters& params, const Configuration& psi) {
  params.validate();
  validate_configuration(params, psi);
  const double eps = psi.theta_L_rad - kTheta0;
  const auto a = detail::arc_terms(eps);
  // Eq. (40) in P: L [sin(theta_L) - sin(theta_0), 0, cos(theta_0) - cos(theta_L)] / (theta_L - theta_0).
  const Vector3 p_BT_P(params.length_m * a.g, 0.0, params.length_m * a.h);
  const Matrix3 R_BP = rot_z(-psi.delta_rad);  // P is B turned by -delta about z_B
  TipPose pose;
  pose.p_BT_B = R_BP * p_BT_P;  // Eq. (39)
  // z_E is the backbone tangent [cos(theta_L), 0, sin(theta_L)] in P: a turn of -eps about y_P.
  pose.R_BE = R_BP * rot_y(-eps);
  // G turns E back by delta about z_E so that x_G points to backbone 1; this is the frame
  // whose angular velocity is Eq. (42).
  pose.R_BG = pose.R_BE * rot_z(psi.delta_rad);
  return pose;
}

Matrix62 twist_jacobian(const RobotParameters& params, const Configuration& psi) {
  params.validate();
  validate_configuration(params, psi);
  return detail::twist_jacobian_from(params, psi.theta_L_rad, std::cos(psi.delta_rad),
                                     std::sin(psi.delta_rad));
}

Matrix32 joint_jacobian(const RobotParameters& params, const Configuration& psi) {
  params.validate();
  validate_configuration(params, psi);
  const auto trig = detail::backbone_trig(params, std::cos(psi.delta_rad), std::sin(psi.delta_rad));
  return detail::joint_jacobian_from(params, psi.theta_L_rad, trig);
}

}  // namespace palp::core
