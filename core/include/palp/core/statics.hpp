#pragma once
// Statics by virtual work (Section II-C), with the calibrated energy of Section III-C.

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"

namespace palp::core {

// Elastic energy E (J), Eq. (10) with L_i from (33).
double elastic_energy(const RobotParameters& params, const Configuration& psi);

// grad E with respect to psi (N m per rad), Eq. (14) / Eq. (35) corrected (the printed (35)
// has a typo).
Vector2 elastic_energy_gradient(const RobotParameters& params, const Configuration& psi);

// Residual of the equilibrium (13): J_q^T tau + J_x^T W_e - grad E (N m).
Vector2 equilibrium_residual(const RobotParameters& params, const Configuration& psi, const Vector3& tau_N,
                             const Vector6& W_T_B);

// Actuation forces (N) that hold psi under the tip wrench W_T_B, Eq. (15).
Vector3 actuation_forces(const RobotParameters& params, const Configuration& psi, const Vector6& W_T_B);

// General redundancy resolution, Eq. (14), with homogeneous actuation forces xi (N).
Vector3 actuation_forces(const RobotParameters& params, const Configuration& psi, const Vector6& W_T_B,
                         const Vector3& xi_N);

}  // namespace palp::core
