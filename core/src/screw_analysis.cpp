#include "palp/core/screw_analysis.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "column_space.hpp"
#include "model_terms.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/screw_metric.hpp"

namespace palp::core {
namespace {

constexpr double kRankTolerance = 1e-12;

// Flip v so that its largest-magnitude entry is positive (a deterministic sign).
Vector2 canonical_sign(const Vector2& v) {
  Eigen::Index i = 0;
  v.cwiseAbs().maxCoeff(&i);
  return v(i) < 0.0 ? Vector2(-v) : v;
}

// d/d(eps) of J_x_psi's second column at eps = 0, in the screw metric: the direction the
// second sensible screw tends to as the robot straightens.
Vector6 straight_limit_second_direction(const RobotParameters& params, double delta) {
  const double half_L_mm = 0.5 * params.length_m / kScrewLengthUnit_m;
  Vector6 u;
  u << half_L_mm * std::sin(delta), half_L_mm * std::cos(delta), 0.0, -std::cos(delta), std::sin(delta), 0.0;
  return u;
}

}  // namespace

Screw screw_from_wrench(const Vector6& u_screw) {
  Screw s;
  const Vector3 f = u_screw.head<3>();
  const Vector3 m = u_screw.tail<3>();
  const double k = f.norm();
  if (k <= 1e-12 * std::max(1.0, m.norm())) {
    // No force part: a pure moment, a screw of infinite pitch about m.
    s.infinite_pitch = true;
    s.direction_B = m.norm() > 0.0 ? Vector3(m.normalized()) : Vector3::UnitZ();
    return s;
  }
  // Eq. (31): u = k [n; r_o x n + lambda n].
  const Vector3 n = f / k;
  s.direction_B = n;
  s.pitch_m = n.dot(m) / k * kScrewLengthUnit_m;
  s.point_B_m = n.cross(m) / k * kScrewLengthUnit_m;  // n x (r x n) = r_o, the foot on the axis
  return s;
}

ScrewAnalysis analyze_screws(const RobotParameters& params, const Configuration& psi) {
  ScrewAnalysis a;
  a.J_x_psi = twist_jacobian(params, psi);  // validates
  a.J_x_psi_mm = twist_jacobian_to_screw_units(a.J_x_psi);
  const Matrix62& J = a.J_x_psi_mm;

  // Eq. (23) through J = Q R: J and the 2x2 R share singular values and V_x. The
  // eigen-decomposition of R^T R is closed form; d2 comes from d1 d2 = |det R| so that it
  // keeps full relative accuracy near the straight configuration.
  const detail::ColumnSpace<6> qr(J, 0.0);
  Matrix2 R;
  R << qr.r00(), qr.r01(), 0.0, qr.r11();
  Eigen::SelfAdjointEigenSolver<Matrix2> eig;
  eig.computeDirect(R.transpose() * R);  // ascending eigenvalues
  const double d1 = std::sqrt(std::max(0.0, eig.eigenvalues()(1)));
  a.singular_values << d1, d1 > 0.0 ? std::abs(R(0, 0) * R(1, 1)) / d1 : 0.0;
  a.rank = a.singular_values(1) > kRankTolerance * a.singular_values(0) ? 2 : 1;
  const Matrix2 V_raw = eig.eigenvectors().rowwise().reverse();
  a.V_x.col(0) = canonical_sign(V_raw.col(0));
  Vector6 u1 = J * a.V_x.col(0) / a.singular_values(0);
  Vector6 u2;
  if (a.rank == 2) {
    a.V_x.col(1) = canonical_sign(V_raw.col(1));
    u2 = J * a.V_x.col(1) / a.singular_values(1);
  } else {
    a.singular_values(1) = 0.0;
    a.V_x.col(1) = canonical_sign(Vector2(-a.V_x(1, 0), a.V_x(0, 0)));
    u2 = straight_limit_second_direction(params, psi.delta_rad);
    u2 -= u1 * u1.dot(u2);
    u2.normalize();
  }
  a.sensible_basis << u1, u2;
  const detail::ColumnSpace<6> sensible(a.sensible_basis);
  a.insensible_basis = sensible.null_basis<4>();  // Eq. (30)
  a.U_x << a.sensible_basis, a.insensible_basis;

  for (int i = 0; i < a.rank; ++i) a.sensible_screws.push_back(screw_from_wrench(a.sensible_basis.col(i)));
  a.condition_number =
      a.rank == 2 ? a.singular_values(0) / a.singular_values(1) : std::numeric_limits<double>::infinity();
  return a;
}

double force_noise_gain(const RobotParameters& params, const Configuration& psi, const Vector3& u_B) {
  params.validate();
  validate_configuration(params, psi);
  if (!u_B.allFinite() || std::abs(u_B.norm() - 1.0) > 1e-6) {
    std::ostringstream msg;
    msg << "u_B must be a unit vector, got [" << u_B.transpose() << "]";
    throw std::invalid_argument(msg.str());
  }
  const auto m = detail::evaluate_model(params, psi);
  // f = a . b / |a|^2 with b = grad E - J_q^T tau, so d f = -(J_q a) . d tau / |a|^2.
  const Vector2 a = m.J_x_psi.topRows<3>().transpose() * u_B;
  const double aa = a.squaredNorm();
  if (aa <= 1e-24 * params.length_m * params.length_m) return std::numeric_limits<double>::infinity();
  return (m.J_q_psi * a).norm() / aa;
}

}  // namespace palp::core
