#pragma once
// Private to the GP sources: Cholesky factorisation with jitter escalation.

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace palp::adaptive::detail {

struct JitteredCholesky {
  Eigen::LLT<Eigen::MatrixXd> llt;
  double jitter = 0.0;
};

// Factorises a (symmetric, with its noise already on the diagonal). If the factorisation fails
// (not numerically positive definite), jitter = 1e-10 scale, 1e-9 scale, ... up to 1e-2 scale
// is added to the diagonal until it succeeds. Throws std::runtime_error after that.
[[nodiscard]] JitteredCholesky cholesky_with_jitter(const Eigen::MatrixXd& a, double scale);

}  // namespace palp::adaptive::detail
