// Type-II maximum likelihood for the GP hyperparameters (R&W Sec. 5.4.1): maximise the log
// marginal likelihood over log length scale(s), log signal and noise variances and optionally
// the constant mean, inside a box, with NLopt's bounded L-BFGS, restarted from a few
// deterministic starting points.

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <nlopt.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "palp/mapping/adaptive/gaussian_process.hpp"

namespace palp::adaptive {

namespace {

struct Evaluation {
  double value = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd gradient;
};

using Objective = std::function<Evaluation(const Eigen::VectorXd&)>;

struct BoxAscentResult {
  Eigen::VectorXd x;
  double value = -std::numeric_limits<double>::infinity();
  int evaluations = 0;
};

// One bounded L-BFGS ascent: NLopt's LD_LBFGS (Luksan's limited-memory variable metric with
// simple bounds). Where the likelihood cannot be evaluated the objective is the lowest finite
// value with a zero gradient, so that the line search backs off; should NLopt then give up,
// the best point evaluated stands.
BoxAscentResult maximise_in_box(const Objective& f, const Eigen::VectorXd& x0, const Eigen::VectorXd& lo,
                                const Eigen::VectorXd& hi, int max_evaluations) {
  const auto n = static_cast<unsigned>(x0.size());
  struct Context {
    const Objective* f;
    BoxAscentResult best;
  } context{&f, {}};
  context.best.x = x0.cwiseMax(lo).cwiseMin(hi);
  nlopt::opt opt(nlopt::LD_LBFGS, n);
  opt.set_lower_bounds(std::vector<double>(lo.data(), lo.data() + lo.size()));
  opt.set_upper_bounds(std::vector<double>(hi.data(), hi.data() + hi.size()));
  opt.set_vector_storage(6);  // L-BFGS memory
  opt.set_ftol_rel(1e-10);
  opt.set_maxeval(max_evaluations);
  opt.set_max_objective(
      [](unsigned dim, const double* x, double* grad, void* data) -> double {
        auto& c = *static_cast<Context*>(data);
        const Eigen::Map<const Eigen::VectorXd> xv(x, dim);
        const Evaluation e = (*c.f)(xv);
        ++c.best.evaluations;
        if (!std::isfinite(e.value)) {
          if (grad != nullptr) std::fill(grad, grad + dim, 0.0);
          return -std::numeric_limits<double>::max();
        }
        if (grad != nullptr) Eigen::Map<Eigen::VectorXd>(grad, dim) = e.gradient;
        if (e.value > c.best.value) {
          c.best.value = e.value;
          c.best.x = xv;
        }
        return e.value;
      },
      &context);
  std::vector<double> x(context.best.x.data(), context.best.x.data() + n);
  double value = 0.0;
  try {
    opt.optimize(x, value);
  } catch (const std::runtime_error&) {
    // roundoff-limited, or a line search that failed next to where the likelihood is undefined
  }
  return context.best;
}

double sample_variance(const Eigen::Ref<const Eigen::VectorXd>& values) {
  const double mean = values.mean();
  const double var = (values.array() - mean).square().sum() / static_cast<double>(values.size());
  // A constant field still needs a usable scale for the variance bounds.
  const double floor = std::max(1e-12, 1e-6 * mean * mean);
  return std::max(var, floor);
}

}  // namespace

GpFitResult fit_hyperparameters(KernelType kernel, const Eigen::Ref<const PointsM>& points_m,
                                const Eigen::Ref<const Eigen::VectorXd>& values,
                                const GpHyperparameters& initial, double initial_mean,
                                const GpFitOptions& options) {
  if (points_m.rows() != values.size() || points_m.rows() < 2) {
    throw std::invalid_argument("fit_hyperparameters: needs at least 2 points with one value each, got " +
                                std::to_string(points_m.rows()) + " points and " +
                                std::to_string(values.size()) + " values");
  }
  if (!(options.length_scale_min_m > 0.0 && options.length_scale_min_m <= options.length_scale_max_m) ||
      !(options.signal_variance_min_rel > 0.0 &&
        options.signal_variance_min_rel <= options.signal_variance_max_rel) ||
      !(options.noise_variance_min_rel > 0.0 &&
        options.noise_variance_min_rel <= options.noise_variance_max_rel) ||
      options.restarts < 1 || options.max_evaluations < 1) {
    throw std::invalid_argument("fit_hyperparameters: inconsistent bounds or counts in GpFitOptions");
  }
  const double var = sample_variance(values);
  // Parameter vector: [log l_x, (log l_y unless isotropic), log s2, log n2, (mean if fitted)].
  const bool iso = options.isotropic;
  const Eigen::Index n_len = iso ? 1 : 2;
  const Eigen::Index dim = n_len + 2 + (options.fit_mean ? 1 : 0);
  Eigen::VectorXd lo(dim);
  Eigen::VectorXd hi(dim);
  lo.head(n_len).setConstant(std::log(options.length_scale_min_m));
  hi.head(n_len).setConstant(std::log(options.length_scale_max_m));
  lo(n_len) = std::log(options.signal_variance_min_rel * var);
  hi(n_len) = std::log(options.signal_variance_max_rel * var);
  lo(n_len + 1) = std::log(options.noise_variance_min_rel * var);
  hi(n_len + 1) = std::log(options.noise_variance_max_rel * var);
  if (options.fit_mean) {
    lo(dim - 1) = values.minCoeff();
    hi(dim - 1) = values.maxCoeff();
  }

  const auto unpack = [&](const Eigen::VectorXd& x, GpHyperparameters& h, double& mean) {
    h.length_scale_x_m = std::exp(x(0));
    h.length_scale_y_m = std::exp(x(iso ? 0 : 1));
    h.signal_variance = std::exp(x(n_len));
    h.noise_variance = std::exp(x(n_len + 1));
    mean = options.fit_mean ? x(dim - 1) : initial_mean;
  };
  const auto pack = [&](const GpHyperparameters& h, double mean) {
    Eigen::VectorXd x(dim);
    x(0) = std::log(iso ? std::sqrt(h.length_scale_x_m * h.length_scale_y_m) : h.length_scale_x_m);
    if (!iso) {
      x(1) = std::log(h.length_scale_y_m);
    }
    x(n_len) = std::log(h.signal_variance);
    x(n_len + 1) = std::log(h.noise_variance);
    if (options.fit_mean) {
      x(dim - 1) = mean;
    }
    return x;
  };
  const Objective objective = [&](const Eigen::VectorXd& x) {
    GpHyperparameters h;
    double mean = 0.0;
    unpack(x, h, mean);
    Evaluation e;
    GpLogLikelihood lml;
    try {
      lml = log_marginal_likelihood(kernel, points_m, values, h, mean, true);
    } catch (const std::runtime_error&) {
      return e;  // not factorisable here: -inf makes the line search back off
    }
    e.value = lml.value;
    e.gradient.resize(dim);
    if (iso) {
      e.gradient(0) = lml.gradient(0) + lml.gradient(1);  // l_x = l_y = l
    } else {
      e.gradient(0) = lml.gradient(0);
      e.gradient(1) = lml.gradient(1);
    }
    e.gradient(n_len) = lml.gradient(2);
    e.gradient(n_len + 1) = lml.gradient(3);
    if (options.fit_mean) {
      e.gradient(dim - 1) = lml.gradient(4);
    }
    return e;
  };

  std::vector<Eigen::VectorXd> starts;
  starts.push_back(pack(initial, initial_mean));
  for (int r = 1; r < options.restarts; ++r) {
    const double t = static_cast<double>(r) / static_cast<double>(options.restarts);
    GpHyperparameters h;
    h.length_scale_x_m = h.length_scale_y_m = std::exp(lo(0) + t * (hi(0) - lo(0)));
    h.signal_variance = var;
    h.noise_variance = 1e-2 * var;
    starts.push_back(pack(h, options.fit_mean ? values.mean() : initial_mean));
  }

  GpFitResult best;
  best.log_marginal_likelihood = -std::numeric_limits<double>::infinity();
  int evaluations = 0;
  for (const Eigen::VectorXd& start : starts) {
    const BoxAscentResult r = maximise_in_box(objective, start, lo, hi, options.max_evaluations);
    evaluations += r.evaluations;
    if (r.value > best.log_marginal_likelihood) {
      best.log_marginal_likelihood = r.value;
      unpack(r.x, best.hyperparameters, best.mean);
    }
  }
  if (!std::isfinite(best.log_marginal_likelihood)) {
    throw std::runtime_error("fit_hyperparameters: the likelihood could not be evaluated at any start");
  }
  best.evaluations = evaluations;
  return best;
}

}  // namespace palp::adaptive
