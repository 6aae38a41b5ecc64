// Gaussian-process regression against closed-form cases, the log-marginal-likelihood gradient
// against finite differences, and the hyperparameter fit on data drawn from a known GP.

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "eigen_testing.hpp"
#include "palp/mapping/adaptive/gaussian_process.hpp"
#include "palp/mapping/adaptive/gp_kernel.hpp"

namespace palp::adaptive {
namespace {

constexpr KernelType kKernels[] = {KernelType::squared_exponential, KernelType::matern52};

PointsM random_points_m(int n, double extent_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, extent_m);
  PointsM p(n, 2);
  for (int i = 0; i < n; ++i) {
    p(i, 0) = u(rng);
    p(i, 1) = u(rng);
  }
  return p;
}

// A draw from the GP prior (plus noise) at the given points.
Eigen::VectorXd sample_field(KernelType type, const GpHyperparameters& h, double mean, const PointsM& p,
                             unsigned seed) {
  const GpKernel k(type, h.length_scale_x_m, h.length_scale_y_m, h.signal_variance);
  Eigen::MatrixXd cov = k.matrix(p, p);
  cov.diagonal().array() += h.noise_variance;
  const Eigen::LLT<Eigen::MatrixXd> llt(cov);
  std::mt19937 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  Eigen::VectorXd w(p.rows());
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    w(i) = z(rng);
  }
  return (llt.matrixL() * w).array() + mean;
}

TEST(GpKernel, KnownValues) {
  const GpKernel se(KernelType::squared_exponential, 2e-3, 2e-3, 3.0);
  EXPECT_DOUBLE_EQ(se(Eigen::Vector2d(1e-3, 1e-3), Eigen::Vector2d(1e-3, 1e-3)), 3.0);
  EXPECT_NEAR(se(Eigen::Vector2d(0, 0), Eigen::Vector2d(2e-3, 0)), 3.0 * std::exp(-0.5), 1e-14);
  const GpKernel m52(KernelType::matern52, 2e-3, 2e-3, 3.0);
  const double r = 1.0;  // one length scale apart
  EXPECT_NEAR(m52(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 2e-3)),
              3.0 * (1.0 + std::sqrt(5.0) * r + 5.0 / 3.0) * std::exp(-std::sqrt(5.0) * r), 1e-14);
  // Anisotropic: a step of one length scale along either axis gives the same covariance.
  const GpKernel ard(KernelType::squared_exponential, 1e-3, 4e-3, 1.0);
  EXPECT_NEAR(ard(Eigen::Vector2d(0, 0), Eigen::Vector2d(1e-3, 0)),
              ard(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 4e-3)), 1e-15);
}

TEST(GpKernel, MatrixMatchesPairwiseAndColumn) {
  const PointsM a = random_points_m(7, 10e-3, 1);
  const PointsM b = random_points_m(5, 10e-3, 2);
  for (KernelType type : kKernels) {
    const GpKernel k(type, 2e-3, 3e-3, 1.7);
    const Eigen::MatrixXd km = k.matrix(a, b);
    Eigen::MatrixXd expected(a.rows(), b.rows());
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      for (Eigen::Index j = 0; j < b.rows(); ++j) {
        expected(i, j) = k(a.row(i).transpose(), b.row(j).transpose());
      }
    }
    EXPECT_MATRIX_NEAR(km, expected, 1e-13);
    EXPECT_MATRIX_NEAR(k.column(a, b.row(3).transpose()), expected.col(3), 1e-13);
  }
}

TEST(GpKernel, LengthScaleDerivativesMatchFiniteDifferences) {
  const double lx = 2e-3;
  const double ly = 3.5e-3;
  const double h = 1e-6;
  for (KernelType type : kKernels) {
    for (const Eigen::Vector2d& d :
         {Eigen::Vector2d(1e-3, -2e-3), Eigen::Vector2d(4e-3, 0.5e-3), Eigen::Vector2d(1e-9, 0.0)}) {
      const GpKernel k(type, lx, ly, 1.3);
      const auto value = [&](double log_lx, double log_ly) {
        return GpKernel(type, std::exp(log_lx), std::exp(log_ly), 1.3).derivatives(d.x(), d.y()).value;
      };
      const GpKernel::Derivatives an = k.derivatives(d.x(), d.y());
      const double fd_x =
          (value(std::log(lx) + h, std::log(ly)) - value(std::log(lx) - h, std::log(ly))) / (2 * h);
      const double fd_y =
          (value(std::log(lx), std::log(ly) + h) - value(std::log(lx), std::log(ly) - h)) / (2 * h);
      EXPECT_NEAR(an.d_log_length_x, fd_x, 1e-8) << to_string(type);
      EXPECT_NEAR(an.d_log_length_y, fd_y, 1e-8) << to_string(type);
    }
  }
}

TEST(GpKernel, NamesRoundTripAndUnknownNameThrows) {
  for (KernelType type : kKernels) {
    EXPECT_EQ(kernel_type_from_string(to_string(type)), type);
  }
  EXPECT_THROW((void)kernel_type_from_string("rbf"), std::invalid_argument);
  EXPECT_THROW(GpKernel(KernelType::matern52, 0.0, 1e-3, 1.0), std::invalid_argument);
}

TEST(GaussianProcess, OneObservationMatchesClosedForm) {
  for (KernelType type : kKernels) {
    const GpHyperparameters h{2e-3, 2e-3, 0.8, 0.05};
    const double m = 0.3;
    GaussianProcess gp(type, h, m);
    const Eigen::Vector2d x(1e-3, 2e-3);
    const double y = 1.4;
    gp.add_observation(x, y);
    PointsM q(3, 2);
    q << 1e-3, 2e-3, 2.5e-3, 1e-3, 8e-3, 9e-3;
    const GpPrediction pred = gp.predict(q);
    const GpKernel k = gp.kernel();
    for (Eigen::Index i = 0; i < q.rows(); ++i) {
      const double kq = k(q.row(i).transpose(), x);
      // mean = m + k (s2 + n2)^-1 (y - m),  var = s2 - k^2 / (s2 + n2)
      EXPECT_NEAR(pred.mean(i), m + kq / (h.signal_variance + h.noise_variance) * (y - m), 1e-12);
      EXPECT_NEAR(pred.variance(i), h.signal_variance - kq * kq / (h.signal_variance + h.noise_variance),
                  1e-12);
    }
    // log N(y; m, s2 + n2)
    const double s = h.signal_variance + h.noise_variance;
    EXPECT_NEAR(gp.log_marginal_likelihood(),
                -0.5 * (y - m) * (y - m) / s - 0.5 * std::log(2 * std::numbers::pi * s), 1e-12);
  }
}

TEST(GaussianProcess, NearlyNoiseFreeInterpolatesTrainingPoints) {
  const PointsM x = random_points_m(25, 20e-3, 3);
  Eigen::VectorXd y(x.rows());
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    y(i) = std::sin(300.0 * x(i, 0)) + std::cos(200.0 * x(i, 1));
  }
  for (KernelType type : kKernels) {
    GaussianProcess gp(type, {4e-3, 4e-3, 1.0, 1e-10}, 0.0);
    gp.set_data(x, y);
    const GpPrediction pred = gp.predict(x);
    EXPECT_MATRIX_NEAR(pred.mean, y, 1e-5);
    EXPECT_LT(pred.variance.maxCoeff(), 1e-6);
  }
}

TEST(GaussianProcess, FarFromDataRevertsToPrior) {
  const PointsM x = random_points_m(10, 5e-3, 4);
  const Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(10, 1.0, 3.0);
  for (KernelType type : kKernels) {
    GaussianProcess gp(type, {2e-3, 2e-3, 0.5, 1e-3}, 0.7);
    gp.set_data(x, y);
    PointsM far(1, 2);
    far << 1.0, 1.0;  // a metre away, hundreds of length scales
    const GpPrediction pred = gp.predict(far);
    EXPECT_NEAR(pred.mean(0), 0.7, 1e-12);
    EXPECT_NEAR(pred.variance(0), 0.5, 1e-12);
  }
}

TEST(GaussianProcess, IncrementalUpdateEqualsRefactoring) {
  const PointsM x = random_points_m(40, 20e-3, 5);
  const Eigen::VectorXd y = sample_field(KernelType::matern52, {3e-3, 3e-3, 1.0, 1e-2}, 0.2, x, 6);
  const PointsM q = random_points_m(30, 20e-3, 7);
  for (KernelType type : kKernels) {
    const GpHyperparameters h{3e-3, 2.5e-3, 1.0, 1e-2};
    GaussianProcess batch(type, h, 0.2);
    batch.set_data(x, y);
    GaussianProcess incremental(type, h, 0.2);
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      incremental.add_observation(x.row(i).transpose(), y(i));
    }
    EXPECT_EQ(incremental.revision(), 1u);  // factorised from scratch only for the first point
    const Eigen::MatrixXd l_batch = batch.cholesky_factor().triangularView<Eigen::Lower>();
    const Eigen::MatrixXd l_inc = incremental.cholesky_factor().triangularView<Eigen::Lower>();
    EXPECT_MATRIX_NEAR(l_inc, l_batch, 1e-10);
    EXPECT_MATRIX_NEAR(incremental.predict(q).mean, batch.predict(q).mean, 1e-10);
    EXPECT_MATRIX_NEAR(incremental.predict(q).variance, batch.predict(q).variance, 1e-10);
    EXPECT_NEAR(incremental.log_marginal_likelihood(), batch.log_marginal_likelihood(), 1e-9);
  }
}

TEST(GaussianProcess, DuplicatePointsWithTinyNoiseStayFinite) {
  PointsM x(12, 2);
  x.setConstant(1e-3);
  const Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(12, 0.9, 1.1);
  GaussianProcess gp(KernelType::squared_exponential, {2e-3, 2e-3, 1.0, 1e-300}, 0.0);
  gp.set_data(x, y);
  for (int i = 0; i < 5; ++i) {
    gp.add_observation(Eigen::Vector2d(1e-3, 1e-3), 1.0);
  }
  const GpPrediction pred = gp.predict(x.topRows(1));
  ASSERT_TRUE(pred.mean.allFinite());
  EXPECT_NEAR(pred.mean(0), y.mean() * 12.0 / 17.0 + 5.0 / 17.0, 1e-3);  // the average of the data
  EXPECT_GE(pred.variance(0), 0.0);
  EXPECT_GE(gp.jitter(), 0.0);
}

TEST(GaussianProcess, LogLikelihoodMatchesDenseFormula) {
  const PointsM x = random_points_m(15, 10e-3, 8);
  const Eigen::VectorXd y = sample_field(KernelType::squared_exponential, {2e-3, 2e-3, 1.0, 0.1}, 0.0, x, 9);
  for (KernelType type : kKernels) {
    const GpHyperparameters h{2.2e-3, 1.8e-3, 1.3, 0.07};
    const double m = 0.1;
    const GpKernel k(type, h.length_scale_x_m, h.length_scale_y_m, h.signal_variance);
    Eigen::MatrixXd cov = k.matrix(x, x);
    cov.diagonal().array() += h.noise_variance;
    const Eigen::VectorXd r = y.array() - m;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(cov);
    const double expected = -0.5 * r.dot(ldlt.solve(r)) - 0.5 * ldlt.vectorD().array().log().sum() -
                            0.5 * 15.0 * std::log(2.0 * std::numbers::pi);
    EXPECT_NEAR(log_marginal_likelihood(type, x, y, h, m, false).value, expected, 1e-9);
    GaussianProcess gp(type, h, m);
    gp.set_data(x, y);
    EXPECT_NEAR(gp.log_marginal_likelihood(), expected, 1e-9);
  }
}

TEST(GaussianProcess, LogLikelihoodGradientMatchesFiniteDifferences) {
  const PointsM x = random_points_m(30, 15e-3, 10);
  const Eigen::VectorXd y = sample_field(KernelType::matern52, {3e-3, 3e-3, 0.6, 0.02}, 0.4, x, 11);
  for (KernelType type : kKernels) {
    const Eigen::Matrix<double, 5, 1> theta(std::log(2.5e-3), std::log(4e-3), std::log(0.8), std::log(0.03),
                                            0.35);
    const auto lml = [&](const Eigen::Matrix<double, 5, 1>& t) {
      const GpHyperparameters h{std::exp(t(0)), std::exp(t(1)), std::exp(t(2)), std::exp(t(3))};
      return log_marginal_likelihood(type, x, y, h, t(4), false).value;
    };
    const GpHyperparameters h{std::exp(theta(0)), std::exp(theta(1)), std::exp(theta(2)), std::exp(theta(3))};
    const Eigen::Matrix<double, 5, 1> analytic =
        log_marginal_likelihood(type, x, y, h, theta(4), true).gradient;
    Eigen::Matrix<double, 5, 1> numeric;
    const double step = 1e-5;
    for (int j = 0; j < 5; ++j) {
      Eigen::Matrix<double, 5, 1> up = theta;
      Eigen::Matrix<double, 5, 1> down = theta;
      up(j) += step;
      down(j) -= step;
      numeric(j) = (lml(up) - lml(down)) / (2 * step);
    }
    EXPECT_MATRIX_NEAR(analytic, numeric, 1e-5 * (1.0 + numeric.cwiseAbs().maxCoeff()));
  }
}

TEST(GaussianProcess, FitRecoversLengthScaleOfSampledField) {
  const PointsM x = random_points_m(250, 40e-3, 12);
  for (KernelType type : kKernels) {
    const GpHyperparameters truth{4e-3, 4e-3, 1.0, 1e-3};
    const Eigen::VectorXd y = sample_field(type, truth, 0.0, x, 13);
    GaussianProcess gp(type, {1e-3, 1e-3, 0.2, 0.1}, 0.0);
    gp.set_data(x, y);
    const double before = gp.log_marginal_likelihood();
    GpFitOptions options;
    options.fit_mean = true;
    const GpFitResult fit = gp.fit(options);
    EXPECT_GT(fit.log_marginal_likelihood, before);
    EXPECT_NEAR(gp.log_marginal_likelihood(), fit.log_marginal_likelihood, 1e-6);
    const double ratio = fit.hyperparameters.length_scale_x_m / truth.length_scale_x_m;
    EXPECT_GT(ratio, 0.75) << to_string(type);
    EXPECT_LT(ratio, 1.33) << to_string(type);
    EXPECT_GT(fit.hyperparameters.noise_variance, 0.2e-3);
    EXPECT_LT(fit.hyperparameters.noise_variance, 5e-3);
  }
}

TEST(GaussianProcess, AnisotropicFitSeparatesTheAxes) {
  const PointsM x = random_points_m(300, 40e-3, 14);
  const GpHyperparameters truth{2.5e-3, 8e-3, 1.0, 1e-3};
  const Eigen::VectorXd y = sample_field(KernelType::squared_exponential, truth, 0.0, x, 15);
  GaussianProcess gp(KernelType::squared_exponential, {4e-3, 4e-3, 1.0, 1e-2}, 0.0);
  gp.set_data(x, y);
  GpFitOptions options;
  options.isotropic = false;
  const GpFitResult fit = gp.fit(options);
  EXPECT_NEAR(fit.hyperparameters.length_scale_x_m / truth.length_scale_x_m, 1.0, 0.3);
  EXPECT_NEAR(fit.hyperparameters.length_scale_y_m / truth.length_scale_y_m, 1.0, 0.3);
}

TEST(GaussianProcess, BadInputsThrow) {
  EXPECT_THROW(GaussianProcess(KernelType::matern52, {1e-3, 1e-3, 1.0, 0.0}, 0.0), std::invalid_argument);
  GaussianProcess gp(KernelType::matern52, {1e-3, 1e-3, 1.0, 1e-3}, 0.0);
  EXPECT_THROW(gp.set_data(PointsM::Zero(3, 2), Eigen::VectorXd::Zero(2)), std::invalid_argument);
  EXPECT_THROW(gp.add_observation(Eigen::Vector2d(0, 0), std::nan("")), std::invalid_argument);
  EXPECT_THROW((void)fit_hyperparameters(KernelType::matern52, PointsM::Zero(1, 2), Eigen::VectorXd::Zero(1),
                                         gp.hyperparameters(), 0.0, {}),
               std::invalid_argument);
}

TEST(CandidatePosterior, IncrementalSyncMatchesFreshPrediction) {
  const PointsM c = random_points_m(200, 20e-3, 16);
  const PointsM x = random_points_m(30, 20e-3, 17);
  const Eigen::VectorXd y = sample_field(KernelType::matern52, {3e-3, 3e-3, 1.0, 1e-2}, 0.5, x, 18);
  GaussianProcess gp(KernelType::matern52, {3e-3, 3e-3, 1.0, 1e-2}, 0.5);
  CandidatePosterior posterior(c);
  posterior.sync(gp);
  EXPECT_MATRIX_NEAR(posterior.mean(), Eigen::VectorXd::Constant(200, 0.5), 0.0);
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    gp.add_observation(x.row(i).transpose(), y(i));
    posterior.sync(gp);
  }
  const GpPrediction fresh = gp.predict(c);
  EXPECT_MATRIX_NEAR(posterior.mean(), fresh.mean, 1e-10);
  EXPECT_MATRIX_NEAR(posterior.variance(), fresh.variance, 1e-10);
  gp.set_hyperparameters({2e-3, 2e-3, 0.7, 1e-2});  // refactor: the next sync rebuilds
  posterior.sync(gp);
  EXPECT_MATRIX_NEAR(posterior.mean(), gp.predict(c).mean, 1e-10);
  EXPECT_MATRIX_NEAR(posterior.standard_deviation(), gp.predict(c).variance.cwiseSqrt(), 1e-8);
}

}  // namespace
}  // namespace palp::adaptive
