#include "palp/core/force_sensor.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <sstream>
#include <stdexcept>

#include "column_space.hpp"
#include "model_terms.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/screw_metric.hpp"

namespace palp::core {
namespace {

// Solves M z = rhs for a symmetric positive semi-definite M; where the prior leaves some
// insensible directions unweighted, M is singular and the minimum-norm z is taken.
template <int K>
Eigen::Matrix<double, K, 1> solve_psd(const Eigen::Matrix<double, K, K>& M,
                                      const Eigen::Matrix<double, K, 1>& rhs) {
  const Eigen::LDLT<Eigen::Matrix<double, K, K>> ldlt(M);
  const auto D = ldlt.vectorD();
  const double d_max = D.cwiseAbs().maxCoeff();
  if (ldlt.info() == Eigen::Success && d_max > 0.0 && D.minCoeff() > 1e-10 * d_max) {
    return ldlt.solve(rhs);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, K, K>> eig(M);
  const auto& lambda = eig.eigenvalues();
  const double cutoff = 1e-10 * std::max(lambda.cwiseAbs().maxCoeff(), 1e-300);
  Eigen::Matrix<double, K, 1> inv_lambda;
  for (int i = 0; i < K; ++i) inv_lambda(i) = lambda(i) > cutoff ? 1.0 / lambda(i) : 0.0;
  return eig.eigenvectors() * inv_lambda.asDiagonal() * (eig.eigenvectors().transpose() * rhs);
}

// The weighted least squares of Eq. (19) in the null space of J^T: with an orthonormal
// basis B of Nul(J^T), W_isb = B z where (B^T S_e B) z = B^T S_e (W_se - W_sb). (The
// printed closed form (20) is garbled; docs/model.md gives the derivation.)
template <int K>
Vector6 insensible_part(const detail::ColumnSpace<6>& range, const Matrix6& S_e,
                        const Vector6& W_se_minus_W_sb) {
  const Eigen::Matrix<double, 6, K> B = range.template null_basis<K>();
  const Eigen::Matrix<double, 6, K> SB = S_e * B;
  const Eigen::Matrix<double, K, K> M = B.transpose() * SB;
  const Eigen::Matrix<double, K, 1> rhs = SB.transpose() * W_se_minus_W_sb;
  return B * solve_psd<K>(M, rhs);
}

Vector6 insensible_part(const detail::ColumnSpace<6>& range, const Matrix6& S_e, const Vector6& d) {
  switch (range.rank()) {
    case 2: return insensible_part<4>(range, S_e, d);
    case 1:  // straight configuration: Nul(J^T) is 5-D
      return insensible_part<5>(range, S_e, d);
    default: return insensible_part<6>(range, S_e, d);
  }
}

}  // namespace

IntrinsicForceSensor::IntrinsicForceSensor(RobotParameters params) : params_(params) { params_.validate(); }

SensedWrench IntrinsicForceSensor::sense(const Configuration& psi, const Vector3& tau_N,
                                         const WrenchPrior& prior,
                                         const std::optional<Vector3>& tau_tare_N) const {
  validate_configuration(params_, psi);
  if (!tau_N.allFinite() || (tau_tare_N && !tau_tare_N->allFinite())) {
    std::ostringstream msg;
    msg << "tau_N must be finite, got [" << tau_N.transpose() << "]";
    throw std::invalid_argument(msg.str());
  }
  const detail::ModelTerms m = detail::evaluate_model(params_, psi);
  // Eq. (16): J_x^T W_e = grad E - J_q^T tau; a tare replaces grad E by J_q^T tau_0.
  const Vector2 b = tau_tare_N ? Vector2(m.J_q_psi.transpose() * (*tau_tare_N - tau_N))
                               : Vector2(m.grad_E - m.J_q_psi.transpose() * tau_N);

  // Solve in the screw metric (mm), where the minimum norm of (17) is the paper's.
  const detail::ColumnSpace<6> range(twist_jacobian_to_screw_units(m.J_x_psi));
  const Vector2 b_screw = b / kScrewLengthUnit_m;
  const Vector6 W_sb_screw = range.transpose_pinv_times(b_screw);  // Eq. (17), eta = 0

  SensedWrench out;
  out.W_sb_B = wrench_from_screw_units(W_sb_screw);
  switch (prior.kind()) {
    case WrenchPrior::Kind::kNone: out.W_s_B = out.W_sb_B; break;
    case WrenchPrior::Kind::kWeighted: {
      const Vector6 W_isb_screw = insensible_part(range, prior.S_e_screw(), prior.W_se_screw() - W_sb_screw);
      out.W_isb_B = wrench_from_screw_units(W_isb_screw);
      out.W_s_B = out.W_sb_B + out.W_isb_B;  // Eq. (18)
      break;
    }
    case WrenchPrior::Kind::kForceAlongNormal: {
      // W = [n f; 0]: J_x^T W = J_p^T n f = b, two equations for f: least squares.
      const Vector3& n = prior.normal_B();
      const Vector2 a = m.J_x_psi.topRows<3>().transpose() * n;
      const double aa = a.squaredNorm();
      const double f = aa > 1e-24 * params_.length_m * params_.length_m ? a.dot(b) / aa : 0.0;
      out.W_s_B.head<3>() = n * f;
      out.W_isb_B =
          wrench_from_screw_units(range.project_onto_transpose_null(wrench_to_screw_units(out.W_s_B)));
      break;
    }
  }
  out.residual = (m.J_x_psi.transpose() * out.W_s_B - b).norm();
  const Vector6 off_prior = out.W_s_B - prior.W_se();
  out.prior_misfit = std::sqrt(std::max(0.0, off_prior.dot(prior.S_e() * off_prior)));
  return out;
}

}  // namespace palp::core
