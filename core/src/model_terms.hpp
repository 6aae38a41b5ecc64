#pragma once
// Everything the statics and the force sensor need at one configuration, evaluated
// together so that each sine and cosine is computed once (the sensing hot path).

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"

namespace palp::core::detail {

// Functions of eps = theta_L - theta_0 that appear in the pose and Jacobian, with a
// series near eps = 0 so that nothing divides 0 by 0 (the limit of Eq. (7)).
struct ArcTerms {
  double g = 0.0;   // (cos eps - 1) / eps          -> p_x / L in P, Eq. (40)
  double h = 1.0;   // sin eps / eps                -> p_z / L in P, Eq. (40)
  double dg = 0.0;  // d g / d eps = ((theta_L - theta_0) c_thL - s_thL + 1) / eps^2, Eq. (6)
  double dh = 0.0;  // d h / d eps = ((theta_L - theta_0) s_thL + c_thL) / eps^2, Eq. (6)
};
ArcTerms arc_terms(double eps);

struct BackboneTrig {
  Vector3 cos_delta_i;  // cos(delta_i), Eq. (36)
  Vector3 sin_delta_i;
};
BackboneTrig backbone_trig(const RobotParameters& params, double cos_delta, double sin_delta);

struct ModelTerms {
  Matrix62 J_x_psi;  // Eq. (6)
  Matrix32 J_q_psi;  // Eq. (34)
  Vector2 grad_E;    // gradient of (10) with (33)
};

// Assumes params validated and psi within range.
ModelTerms evaluate_model(const RobotParameters& params, const Configuration& psi);

Matrix62 twist_jacobian_from(const RobotParameters& params, double theta_L, double cos_delta,
                             double sin_delta);
Matrix32 joint_jacobian_from(const RobotParameters& params, double theta_L, const BackboneTrig& trig);
Vector2 energy_gradient_from(const RobotParameters& params, double theta_L, const BackboneTrig& trig);

}  // namespace palp::core::detail
