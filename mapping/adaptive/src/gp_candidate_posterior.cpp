#include <utility>

#include "palp/mapping/adaptive/gaussian_process.hpp"

namespace palp::adaptive {

CandidatePosterior::CandidatePosterior(PointsM candidates_m) : candidates_m_(std::move(candidates_m)) {}

void CandidatePosterior::sync(const GaussianProcess& gp) {
  const Eigen::Index n = gp.size();
  if (gp.revision() == revision_ && n == n_) {
    return;
  }
  if (gp.revision() != revision_ || n != n_ + 1 || n_ < 1) {
    rebuild(gp);
    return;
  }
  // One row appended to L: [L 0; l^T d]. The new row of V = L^-1 k(X, C) is
  // v = (k(x_new, C) - l^T V) / d, and beta gained beta_n.
  const Eigen::Index old = n_;
  if (v_transposed_.cols() < n) {
    v_transposed_.conservativeResize(Eigen::NoChange, std::max<Eigen::Index>(n, 2 * v_transposed_.cols()));
  }
  const auto row = gp.cholesky_factor().row(old);
  const Eigen::VectorXd l = row.head(old).transpose();
  const double d = row(old);
  const Eigen::Vector2d x_new = gp.points_m().row(old).transpose();
  Eigen::VectorXd v = gp.kernel().column(candidates_m_, x_new);
  v.noalias() -= v_transposed_.leftCols(old) * l;
  v /= d;
  v_transposed_.col(old) = v;
  mean_ += v * gp.beta()(old);
  variance_ = (variance_ - v.cwiseAbs2()).cwiseMax(0.0);
  n_ = n;
}

void CandidatePosterior::rebuild(const GaussianProcess& gp) {
  const Eigen::Index n = gp.size();
  const Eigen::Index m = candidates_m_.rows();
  revision_ = gp.revision();
  n_ = n;
  if (n == 0) {
    mean_ = Eigen::VectorXd::Constant(m, gp.mean());
    variance_ = Eigen::VectorXd::Constant(m, gp.hyperparameters().signal_variance);
    return;
  }
  if (v_transposed_.cols() < n) {
    v_transposed_.resize(m, 2 * n);
  }
  // V^T = k(C, X) L^-T, i.e. solve V^T L^T = k(C, X) from the right: one blocked triangular solve.
  Eigen::MatrixXd k_cx = gp.kernel().matrix(candidates_m_, gp.points_m());
  gp.cholesky_factor().transpose().triangularView<Eigen::Upper>().solveInPlace<Eigen::OnTheRight>(k_cx);
  v_transposed_.leftCols(n) = k_cx;
  mean_ = (k_cx * gp.beta()).array() + gp.mean();
  variance_ =
      (gp.hyperparameters().signal_variance - k_cx.rowwise().squaredNorm().array()).cwiseMax(0.0).matrix();
}

}  // namespace palp::adaptive
