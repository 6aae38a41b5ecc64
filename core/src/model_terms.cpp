#include "model_terms.hpp"

#include <cmath>

#include "palp/core/notation.hpp"

namespace palp::core::detail {

ArcTerms arc_terms(double eps) {
  ArcTerms t;
  // Below this |eps| the closed forms lose digits to cancellation (relative error about
  // 1e-16 / eps^2); the truncated series is exact to ~1e-16 there.
  constexpr double kSeriesBelow = 0.05;
  if (std::abs(eps) < kSeriesBelow) {
    const double e2 = eps * eps;
    t.g = eps * (-1.0 / 2.0 + e2 * (1.0 / 24.0 + e2 * (-1.0 / 720.0 + e2 * (1.0 / 40320.0))));
    t.h = 1.0 + e2 * (-1.0 / 6.0 + e2 * (1.0 / 120.0 + e2 * (-1.0 / 5040.0 + e2 * (1.0 / 362880.0))));
    t.dg = -1.0 / 2.0 + e2 * (1.0 / 8.0 + e2 * (-1.0 / 144.0 + e2 * (1.0 / 5760.0)));
    t.dh = eps * (-1.0 / 3.0 + e2 * (1.0 / 30.0 + e2 * (-1.0 / 840.0 + e2 * (1.0 / 45360.0))));
    return t;
  }
  const double s = std::sin(eps);
  const double c = std::cos(eps);
  t.g = (c - 1.0) / eps;
  t.h = s / eps;
  t.dg = (-eps * s - c + 1.0) / (eps * eps);
  t.dh = (eps * c - s) / (eps * eps);
  return t;
}

BackboneTrig backbone_trig(const RobotParameters& params, double cos_delta, double sin_delta) {
  const double cb = std::cos(params.division_angle_rad);
  const double sb = std::sin(params.division_angle_rad);
  const double c2b = cb * cb - sb * sb;
  const double s2b = 2.0 * sb * cb;
  BackboneTrig t;
  // delta_i = delta + (i - 1) beta, Eq. (36), by the angle-addition formulas.
  t.cos_delta_i << cos_delta, cos_delta * cb - sin_delta * sb, cos_delta * c2b - sin_delta * s2b;
  t.sin_delta_i << sin_delta, sin_delta * cb + cos_delta * sb, sin_delta * c2b + cos_delta * s2b;
  return t;
}

Matrix62 twist_jacobian_from(const RobotParameters& params, double theta_L, double cos_delta,
                             double sin_delta) {
  const double eps = theta_L - kTheta0;
  const ArcTerms a = arc_terms(eps);
  const double L = params.length_m;
  // cos(theta_L) = -sin(eps), sin(theta_L) - 1 = cos(eps) - 1 = eps g: no cancellation.
  const double c_th = -std::sin(eps);
  const double s_th_minus_1 = eps * a.g;
  Matrix62 J;
  // Eq. (6); at eps = 0 the series give the limit (7).
  J.col(0) << L * cos_delta * a.dg, -L * sin_delta * a.dg, L * a.dh, -sin_delta, -cos_delta, 0.0;
  J.col(1) << -L * sin_delta * a.g, -L * cos_delta * a.g, 0.0, cos_delta * c_th, -sin_delta * c_th,
      s_th_minus_1;
  return J;
}

Matrix32 joint_jacobian_from(const RobotParameters& params, double theta_L, const BackboneTrig& trig) {
  const double r = params.pitch_radius_m;
  const double bend = params.kappa * theta_L - params.theta_c_rad - kTheta0;  // Eq. (33)
  Matrix32 J;
  J.col(0) = params.kappa * r * trig.cos_delta_i;  // Eq. (34)
  J.col(1) = -r * bend * trig.sin_delta_i;
  return J;
}

Vector2 energy_gradient_from(const RobotParameters& params, double theta_L, const BackboneTrig& trig) {
  const double eps = theta_L - kTheta0;
  const double r = params.pitch_radius_m;
  const double L = params.length_m;
  const double EIp = params.bending_stiffness_primary_nm2();
  const double EIs = params.bending_stiffness_secondary_nm2();
  const double bend = params.kappa * theta_L - params.theta_c_rad - kTheta0;
  const Vector3 L_i = (Vector3::Constant(L) + r * bend * trig.cos_delta_i);  // Eq. (33)
  const Vector3 inv_L_i = L_i.cwiseInverse();
  const Vector3 inv_L_i2 = inv_L_i.cwiseAbs2();
  // Derivatives of E = eps^2 (EIp / (2L) + sum EIs / (2 L_i)), Eq. (10), with
  // dL_i/dtheta_L = kappa r cos(delta_i) and dL_i/ddelta = -r sin(delta_i) bend, Eq. (33).
  // (Eq. (35) as printed carries one factor eps too many in the second row.)
  Vector2 grad;
  grad(0) = eps * (EIp / L + EIs * inv_L_i.sum()) -
            0.5 * eps * eps * EIs * r * params.kappa * trig.cos_delta_i.dot(inv_L_i2);
  grad(1) = 0.5 * eps * eps * EIs * r * bend * trig.sin_delta_i.dot(inv_L_i2);
  return grad;
}

ModelTerms evaluate_model(const RobotParameters& params, const Configuration& psi) {
  const double cd = std::cos(psi.delta_rad);
  const double sd = std::sin(psi.delta_rad);
  const BackboneTrig trig = backbone_trig(params, cd, sd);
  return {twist_jacobian_from(params, psi.theta_L_rad, cd, sd),
          joint_jacobian_from(params, psi.theta_L_rad, trig),
          energy_gradient_from(params, psi.theta_L_rad, trig)};
}

}  // namespace palp::core::detail
