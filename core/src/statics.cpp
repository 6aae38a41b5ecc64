#include "palp/core/statics.hpp"

#include <cmath>

#include "column_space.hpp"
#include "model_terms.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"

namespace palp::core {
namespace {

detail::ModelTerms checked_terms(const RobotParameters& params, const Configuration& psi) {
  params.validate();
  validate_configuration(params, psi);
  return detail::evaluate_model(params, psi);
}

}  // namespace

double elastic_energy(const RobotParameters& params, const Configuration& psi) {
  const Vector3 L_i = backbone_lengths(params, psi);  // validates
  const double eps = psi.theta_L_rad - kTheta0;
  // Eq. (10) with L_i from (33).
  return eps * eps *
         (params.bending_stiffness_primary_nm2() / (2.0 * params.length_m) +
          0.5 * params.bending_stiffness_secondary_nm2() * L_i.cwiseInverse().sum());
}

Vector2 elastic_energy_gradient(const RobotParameters& params, const Configuration& psi) {
  return checked_terms(params, psi).grad_E;
}

Vector2 equilibrium_residual(const RobotParameters& params, const Configuration& psi, const Vector3& tau_N,
                             const Vector6& W_T_B) {
  const auto m = checked_terms(params, psi);
  // Eq. (13): J_q^T tau + J_x^T W_e = grad E.
  return m.J_q_psi.transpose() * tau_N + m.J_x_psi.transpose() * W_T_B - m.grad_E;
}

Vector3 actuation_forces(const RobotParameters& params, const Configuration& psi, const Vector6& W_T_B) {
  return actuation_forces(params, psi, W_T_B, Vector3::Zero());
}

Vector3 actuation_forces(const RobotParameters& params, const Configuration& psi, const Vector6& W_T_B,
                         const Vector3& xi_N) {
  const auto m = checked_terms(params, psi);
  const detail::ColumnSpace<3> joints(m.J_q_psi);
  const Vector2 rhs = m.grad_E - m.J_x_psi.transpose() * W_T_B;
  // Eq. (14): tau = (J_q^T)^+ (grad E - J_x^T W_e) + (I - (J_q^T)^+ J_q^T) xi; with xi = 0
  // and J_q of rank 2 this is Eq. (15), tau = J_q (J_q^T J_q)^-1 (grad E - J_x^T W_e).
  return joints.transpose_pinv_times(rhs) + joints.project_onto_transpose_null(xi_N);
}

}  // namespace palp::core
