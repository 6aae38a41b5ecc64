#include "palp/mapping/adaptive/gaussian_process.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "gp_cholesky.hpp"

namespace palp::adaptive {

namespace detail {

JitteredCholesky cholesky_with_jitter(const Eigen::MatrixXd& a, double scale) {
  JitteredCholesky result;
  result.llt.compute(a);
  if (result.llt.info() == Eigen::Success) {
    return result;
  }
  for (double relative = 1e-10; relative <= 1.0001e-2; relative *= 10.0) {
    Eigen::MatrixXd jittered = a;
    jittered.diagonal().array() += relative * scale;
    result.llt.compute(jittered);
    if (result.llt.info() == Eigen::Success) {
      result.jitter = relative * scale;
      return result;
    }
  }
  throw std::runtime_error("Gaussian process: covariance matrix is not positive definite even with jitter " +
                           std::to_string(1e-2 * scale));
}

}  // namespace detail

namespace {

void check_hyperparameters(const GpHyperparameters& h) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(h.length_scale_x_m) || !positive(h.length_scale_y_m) || !positive(h.signal_variance) ||
      !positive(h.noise_variance)) {
    throw std::invalid_argument("Gaussian process: hyperparameters must be finite and > 0 (length scales " +
                                std::to_string(h.length_scale_x_m) + ", " +
                                std::to_string(h.length_scale_y_m) + " m, signal variance " +
                                std::to_string(h.signal_variance) + ", noise variance " +
                                std::to_string(h.noise_variance) + ")");
  }
}

void check_data(const Eigen::Ref<const PointsM>& points_m, const Eigen::Ref<const Eigen::VectorXd>& values) {
  if (points_m.rows() != values.size()) {
    throw std::invalid_argument("Gaussian process: " + std::to_string(points_m.rows()) + " points but " +
                                std::to_string(values.size()) + " values");
  }
  if (!points_m.allFinite() || !values.allFinite()) {
    throw std::invalid_argument("Gaussian process: points and values must be finite");
  }
}

GpKernel make_kernel(KernelType type, const GpHyperparameters& h) {
  return GpKernel(type, h.length_scale_x_m, h.length_scale_y_m, h.signal_variance);
}

}  // namespace

GpLogLikelihood log_marginal_likelihood(KernelType kernel_type, const Eigen::Ref<const PointsM>& points_m,
                                        const Eigen::Ref<const Eigen::VectorXd>& values,
                                        const GpHyperparameters& h, double mean, bool with_gradient) {
  check_hyperparameters(h);
  check_data(points_m, values);
  const Eigen::Index n = points_m.rows();
  if (n == 0) {
    throw std::invalid_argument("Gaussian process: log marginal likelihood of no data");
  }
  const GpKernel kernel = make_kernel(kernel_type, h);
  Eigen::MatrixXd k = kernel.matrix(points_m, points_m);
  k.diagonal().array() += h.noise_variance;
  const detail::JitteredCholesky chol = detail::cholesky_with_jitter(k, h.signal_variance);
  const Eigen::VectorXd residual = values.array() - mean;
  const auto lower = chol.llt.matrixL();
  const Eigen::VectorXd beta = lower.solve(residual);

  GpLogLikelihood out;
  out.jitter = chol.jitter;
  // R&W Eq. (2.30)
  out.value = -0.5 * beta.squaredNorm() - chol.llt.matrixLLT().diagonal().array().log().sum() -
              0.5 * static_cast<double>(n) * std::log(2.0 * std::numbers::pi);
  if (!with_gradient) {
    return out;
  }
  // R&W Eq. (5.9): d log p / d theta_j = 1/2 tr((alpha alpha^T - K^-1) dK/dtheta_j).
  const Eigen::VectorXd alpha = chol.llt.matrixU().solve(beta);
  Eigen::MatrixXd w = chol.llt.solve(Eigen::MatrixXd::Identity(n, n));
  w = alpha * alpha.transpose() - w;
  double g_lx = 0.0;
  double g_ly = 0.0;
  double g_s2 = 0.0;
  for (Eigen::Index b = 0; b < n; ++b) {
    for (Eigen::Index a = b + 1; a < n; ++a) {
      const GpKernel::Derivatives d =
          kernel.derivatives(points_m(a, 0) - points_m(b, 0), points_m(a, 1) - points_m(b, 1));
      // Off-diagonal pairs appear twice in the trace.
      g_lx += 2.0 * w(a, b) * d.d_log_length_x;
      g_ly += 2.0 * w(a, b) * d.d_log_length_y;
      g_s2 += 2.0 * w(a, b) * d.value;
    }
    g_s2 += w(b, b) * h.signal_variance;  // k(x, x) = s2; the length scales do not move it
  }
  out.gradient(0) = 0.5 * g_lx;
  out.gradient(1) = 0.5 * g_ly;
  out.gradient(2) = 0.5 * g_s2;
  out.gradient(3) = 0.5 * h.noise_variance * w.trace();
  out.gradient(4) = alpha.sum();  // d/dm of -(y - m)^T K^-1 (y - m) / 2
  return out;
}

GaussianProcess::GaussianProcess(KernelType kernel, const GpHyperparameters& hyperparameters, double mean)
    : kernel_type_(kernel), hyperparameters_(hyperparameters), mean_(mean) {
  check_hyperparameters(hyperparameters);
  if (!std::isfinite(mean)) {
    throw std::invalid_argument("Gaussian process: mean must be finite, got " + std::to_string(mean));
  }
}

GpKernel GaussianProcess::kernel() const { return make_kernel(kernel_type_, hyperparameters_); }

void GaussianProcess::reserve(Eigen::Index capacity) {
  if (capacity <= points_m_.rows()) {
    return;
  }
  const Eigen::Index grown = std::max<Eigen::Index>(capacity, 2 * points_m_.rows());
  points_m_.conservativeResize(grown, Eigen::NoChange);
  values_.conservativeResize(grown);
  chol_.conservativeResize(grown, grown);
  beta_.conservativeResize(grown);
}

void GaussianProcess::set_data(const Eigen::Ref<const PointsM>& points_m,
                               const Eigen::Ref<const Eigen::VectorXd>& values) {
  check_data(points_m, values);
  n_ = 0;
  reserve(points_m.rows());
  n_ = points_m.rows();
  points_m_.topRows(n_) = points_m;
  values_.head(n_) = values;
  refactor();
}

void GaussianProcess::set_hyperparameters(const GpHyperparameters& hyperparameters) {
  check_hyperparameters(hyperparameters);
  hyperparameters_ = hyperparameters;
  refactor();
}

void GaussianProcess::set_mean(double mean) { set_hyperparameters(hyperparameters_, mean); }

void GaussianProcess::set_hyperparameters(const GpHyperparameters& hyperparameters, double mean) {
  check_hyperparameters(hyperparameters);
  if (!std::isfinite(mean)) {
    throw std::invalid_argument("Gaussian process: mean must be finite, got " + std::to_string(mean));
  }
  hyperparameters_ = hyperparameters;
  mean_ = mean;
  refactor();
}

void GaussianProcess::refactor() {
  ++revision_;
  jitter_ = 0.0;
  if (n_ == 0) {
    return;
  }
  const auto x = points_m_.topRows(n_);
  Eigen::MatrixXd k = kernel().matrix(x, x);
  k.diagonal().array() += hyperparameters_.noise_variance;
  const detail::JitteredCholesky chol = detail::cholesky_with_jitter(k, hyperparameters_.signal_variance);
  jitter_ = chol.jitter;
  chol_.topLeftCorner(n_, n_) = chol.llt.matrixL();
  beta_.head(n_) = chol.llt.matrixL().solve((values_.head(n_).array() - mean_).matrix());
}

void GaussianProcess::add_observation(const Eigen::Vector2d& p_m, double value) {
  if (!p_m.allFinite() || !std::isfinite(value)) {
    throw std::invalid_argument("Gaussian process: observation must be finite");
  }
  reserve(n_ + 1);
  const Eigen::Index n = n_;
  points_m_.row(n) = p_m.transpose();
  values_(n) = value;
  n_ = n + 1;
  if (n == 0) {
    refactor();
    return;
  }
  // Extend K = L L^T by one row and column: L_new = [L 0; l^T d] with L l = k(X, x),
  // d^2 = k(x, x) + noise + jitter - l^T l.
  const Eigen::VectorXd k_col = kernel().column(points_m_.topRows(n), p_m);
  const auto lower = chol_.topLeftCorner(n, n).triangularView<Eigen::Lower>();
  const Eigen::VectorXd l = lower.solve(k_col);
  const double diag = hyperparameters_.signal_variance + hyperparameters_.noise_variance + jitter_;
  const double d2 = diag - l.squaredNorm();
  if (!(d2 > 1e-12 * diag)) {
    refactor();  // numerically singular extension: start over with jitter escalation
    return;
  }
  const double d = std::sqrt(d2);
  chol_.row(n).head(n) = l.transpose();
  chol_(n, n) = d;
  beta_(n) = (value - mean_ - l.dot(beta_.head(n))) / d;
}

Eigen::VectorXd GaussianProcess::alpha() const {
  return cholesky_factor().transpose().triangularView<Eigen::Upper>().solve(beta());
}

GpPrediction GaussianProcess::predict(const Eigen::Ref<const PointsM>& points_m) const {
  GpPrediction out;
  const Eigen::Index m = points_m.rows();
  if (n_ == 0) {
    out.mean = Eigen::VectorXd::Constant(m, mean_);
    out.variance = Eigen::VectorXd::Constant(m, hyperparameters_.signal_variance);
    return out;
  }
  // k(X, P) once; V = L^-1 k(X, P) as one triangular solve with a matrix right-hand side.
  const Eigen::MatrixXd k_xp = kernel().matrix(points_m_.topRows(n_), points_m);
  const Eigen::MatrixXd v = cholesky_factor().triangularView<Eigen::Lower>().solve(k_xp);
  out.mean = (v.transpose() * beta()).array() + mean_;
  out.variance =
      (hyperparameters_.signal_variance - v.colwise().squaredNorm().array()).cwiseMax(0.0).matrix();
  return out;
}

double GaussianProcess::log_marginal_likelihood() const {
  if (n_ == 0) {
    return 0.0;
  }
  return -0.5 * beta().squaredNorm() - cholesky_factor().diagonal().array().log().sum() -
         0.5 * static_cast<double>(n_) * std::log(2.0 * std::numbers::pi);
}

GpFitResult GaussianProcess::fit(const GpFitOptions& options) {
  const GpFitResult result =
      fit_hyperparameters(kernel_type_, points_m(), values(), hyperparameters_, mean_, options);
  hyperparameters_ = result.hyperparameters;
  mean_ = result.mean;
  refactor();
  return result;
}

}  // namespace palp::adaptive
