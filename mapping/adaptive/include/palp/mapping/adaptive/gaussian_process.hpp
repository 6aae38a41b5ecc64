#pragma once
// Gaussian-process regression of a scalar field over the stage's XY plane (positions in metres,
// values in the caller's units, N/mm for stiffness), after Rasmussen & Williams, "Gaussian
// Processes for Machine Learning" (2006), Algorithms 2.1 and Eqs. (2.30), (5.9):
//
//   y = f(p) + e,   f ~ GP(m, k),   e ~ N(0, noise_variance)
//   K = k(X, X) + noise_variance I (+ jitter I if needed),  K = L L^T
//   beta = L^-1 (y - m),  alpha = L^-T beta
//   mean(p*) = m + k(p*, X) alpha,   var(p*) = k(p*, p*) - |L^-1 k(X, p*)|^2
//   log p(y | X) = -beta^T beta / 2 - sum_i log L_ii - n/2 log(2 pi)
//
// Adding one observation extends L by one row (O(n^2)) instead of refactoring (O(n^3)).
// Hyperparameters are fitted by maximising the log marginal likelihood over log length scales,
// log variances and optionally the constant mean, with its analytic gradient (R&W Eq. 5.9)
// and a bounded quasi-Newton ascent with backtracking and restarts.

#include <cstdint>

#include <Eigen/Core>

#include "palp/mapping/adaptive/gp_kernel.hpp"

namespace palp::adaptive {

struct GpHyperparameters {
  double length_scale_x_m = 3e-3;
  double length_scale_y_m = 3e-3;
  double signal_variance = 1.0;  // squared units of the observations
  double noise_variance = 1e-4;  // squared units of the observations
};

struct GpPrediction {
  Eigen::VectorXd mean;
  Eigen::VectorXd variance;  // of the latent field f (no observation noise), >= 0
};

// Log marginal likelihood and, on request, its gradient with respect to
// [log l_x, log l_y, log signal_variance, log noise_variance, mean] (always 5 entries).
struct GpLogLikelihood {
  double value = 0.0;
  Eigen::Matrix<double, 5, 1> gradient = Eigen::Matrix<double, 5, 1>::Zero();
  double jitter = 0.0;  // added to the diagonal to make the Cholesky factorisation succeed
};

// Throws std::invalid_argument for mismatched sizes or no points, std::runtime_error if K cannot
// be factorised even with the largest jitter (1e-2 signal_variance).
[[nodiscard]] GpLogLikelihood log_marginal_likelihood(KernelType kernel,
                                                      const Eigen::Ref<const PointsM>& points_m,
                                                      const Eigen::Ref<const Eigen::VectorXd>& values,
                                                      const GpHyperparameters& hyperparameters, double mean,
                                                      bool with_gradient);

struct GpFitOptions {
  bool isotropic = true;     // one length scale for x and y
  bool fit_mean = false;     // otherwise the mean given to the fit is kept
  int restarts = 3;          // starting points: the given hyperparameters, then a log-spaced sweep
  int max_evaluations = 60;  // likelihood evaluations per start
  double length_scale_min_m = 0.5e-3;
  double length_scale_max_m = 50e-3;
  // Variance bounds relative to the sample variance of the values (scale-free).
  double signal_variance_min_rel = 1e-2;
  double signal_variance_max_rel = 1e2;
  double noise_variance_min_rel = 1e-6;
  double noise_variance_max_rel = 1.0;
};

struct GpFitResult {
  GpHyperparameters hyperparameters;
  double mean = 0.0;
  double log_marginal_likelihood = 0.0;
  int evaluations = 0;
};

// Maximises the log marginal likelihood. Throws std::invalid_argument for fewer than 2 points,
// mismatched sizes or inconsistent bounds.
[[nodiscard]] GpFitResult fit_hyperparameters(KernelType kernel, const Eigen::Ref<const PointsM>& points_m,
                                              const Eigen::Ref<const Eigen::VectorXd>& values,
                                              const GpHyperparameters& initial, double initial_mean,
                                              const GpFitOptions& options);

class GaussianProcess {
 public:
  GaussianProcess(KernelType kernel, const GpHyperparameters& hyperparameters, double mean);

  // Replaces all data and refactors. Throws std::invalid_argument for mismatched sizes or
  // non-finite values.
  void set_data(const Eigen::Ref<const PointsM>& points_m, const Eigen::Ref<const Eigen::VectorXd>& values);
  // Appends one observation by extending the Cholesky factor by one row; refactors from scratch
  // (with jitter escalation) only if the extension is numerically singular.
  void add_observation(const Eigen::Vector2d& p_m, double value);
  // Both refactor (the factor depends on them).
  void set_hyperparameters(const GpHyperparameters& hyperparameters);
  void set_mean(double mean);
  void set_hyperparameters(const GpHyperparameters& hyperparameters, double mean);  // one refactor
  // Fits the hyperparameters (and the mean if asked) to the current data, starting from the
  // current ones, applies them and returns the fit.
  GpFitResult fit(const GpFitOptions& options);

  [[nodiscard]] GpPrediction predict(const Eigen::Ref<const PointsM>& points_m) const;
  [[nodiscard]] double log_marginal_likelihood() const;

  [[nodiscard]] Eigen::Index size() const { return n_; }
  [[nodiscard]] KernelType kernel_type() const { return kernel_type_; }
  [[nodiscard]] GpKernel kernel() const;
  [[nodiscard]] const GpHyperparameters& hyperparameters() const { return hyperparameters_; }
  [[nodiscard]] double mean() const { return mean_; }
  [[nodiscard]] double jitter() const { return jitter_; }
  [[nodiscard]] auto points_m() const { return points_m_.topRows(n_); }
  [[nodiscard]] auto values() const { return values_.head(n_); }
  // Lower-triangular Cholesky factor of K (only the lower triangle is meaningful).
  [[nodiscard]] auto cholesky_factor() const { return chol_.topLeftCorner(n_, n_); }
  // beta = L^-1 (y - mean).
  [[nodiscard]] auto beta() const { return beta_.head(n_); }
  [[nodiscard]] Eigen::VectorXd alpha() const;
  // Incremented by every factorisation from scratch; an unchanged revision and a size one larger
  // mean that exactly one row was appended to the factor (see CandidatePosterior).
  [[nodiscard]] std::uint64_t revision() const { return revision_; }

 private:
  void reserve(Eigen::Index capacity);
  void refactor();

  KernelType kernel_type_;
  GpHyperparameters hyperparameters_;
  double mean_;
  double jitter_ = 0.0;
  Eigen::Index n_ = 0;
  PointsM points_m_;
  Eigen::VectorXd values_;
  Eigen::MatrixXd chol_;
  Eigen::VectorXd beta_;
  std::uint64_t revision_ = 0;
};

// The posterior of a GaussianProcess on a fixed set of candidate points (the scan's grid),
// kept up to date incrementally: with V = L^-1 k(X, C), a new observation adds one row
// v = (k(x_new, C) - l^T V) / d to V, so the mean and variance on all candidates update in
// O(n m) instead of O(n^2 m) for a fresh prediction.
class CandidatePosterior {
 public:
  explicit CandidatePosterior(PointsM candidates_m);

  // Brings the posterior up to date with gp: one row if gp has grown by exactly one
  // observation since the last sync and was not refactored, a full rebuild otherwise.
  void sync(const GaussianProcess& gp);

  [[nodiscard]] const PointsM& candidates_m() const { return candidates_m_; }
  [[nodiscard]] const Eigen::VectorXd& mean() const { return mean_; }
  [[nodiscard]] const Eigen::VectorXd& variance() const { return variance_; }
  [[nodiscard]] Eigen::VectorXd standard_deviation() const { return variance_.cwiseMax(0.0).cwiseSqrt(); }

 private:
  void rebuild(const GaussianProcess& gp);

  PointsM candidates_m_;
  Eigen::MatrixXd v_transposed_;  // m x capacity; column i is row i of V
  Eigen::VectorXd mean_;
  Eigen::VectorXd variance_;
  Eigen::Index n_ = -1;
  std::uint64_t revision_ = 0;
};

}  // namespace palp::adaptive
