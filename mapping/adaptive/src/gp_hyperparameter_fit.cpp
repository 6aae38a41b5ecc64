// Type-II maximum likelihood for the GP hyperparameters (R&W Sec. 5.4.1): maximise the log
// marginal likelihood over log length scale(s), log signal and noise variances and optionally
// the constant mean, inside a box, with a projected L-BFGS ascent and backtracking line search,
// restarted from a few deterministic starting points.

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "palp/mapping/adaptive/gaussian_process.hpp"

namespace palp::mapping {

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

// Gradient components that would push a variable sitting on its bound outwards are zeroed.
Eigen::VectorXd projected_gradient(const Eigen::VectorXd& x, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                                   const Eigen::VectorXd& hi) {
  Eigen::VectorXd pg = g;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if ((x(i) <= lo(i) && g(i) < 0.0) || (x(i) >= hi(i) && g(i) > 0.0)) {
      pg(i) = 0.0;
    }
  }
  return pg;
}

BoxAscentResult maximise_in_box(const Objective& f, Eigen::VectorXd x, const Eigen::VectorXd& lo,
                                const Eigen::VectorXd& hi, int max_iterations) {
  constexpr int kMemory = 6;
  constexpr double kMaxStep = 2.0;  // in log units: a factor e^2 per iteration at most
  x = x.cwiseMax(lo).cwiseMin(hi);
  BoxAscentResult out;
  Evaluation current = f(x);
  ++out.evaluations;
  if (!std::isfinite(current.value)) {
    out.x = x;
    return out;
  }
  std::deque<Eigen::VectorXd> s_hist;
  std::deque<Eigen::VectorXd> y_hist;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    const Eigen::VectorXd pg = projected_gradient(x, current.gradient, lo, hi);
    if (pg.lpNorm<Eigen::Infinity>() < 1e-6) {
      break;
    }
    // L-BFGS two-loop recursion on -f (so y = -(g_new - g_old) has positive curvature).
    Eigen::VectorXd d = pg;
    std::vector<double> rho(s_hist.size());
    std::vector<double> a(s_hist.size());
    for (int i = static_cast<int>(s_hist.size()) - 1; i >= 0; --i) {
      rho[i] = 1.0 / y_hist[i].dot(s_hist[i]);
      a[i] = rho[i] * s_hist[i].dot(d);
      d -= a[i] * y_hist[i];
    }
    if (!s_hist.empty()) {
      d *= s_hist.back().dot(y_hist.back()) / y_hist.back().squaredNorm();
    }
    for (std::size_t i = 0; i < s_hist.size(); ++i) {
      const double b = rho[i] * y_hist[i].dot(d);
      d += s_hist[i] * (a[i] - b);
    }
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      if (pg(i) == 0.0 && current.gradient(i) != 0.0) {
        d(i) = 0.0;  // blocked by its bound
      }
    }
    if (!(d.dot(pg) > 0.0)) {
      d = pg;  // not an ascent direction: fall back to the gradient and forget the history
      s_hist.clear();
      y_hist.clear();
    }
    if (s_hist.empty()) {
      d /= std::max(1.0, d.lpNorm<Eigen::Infinity>());
    }
    if (d.lpNorm<Eigen::Infinity>() > kMaxStep) {
      d *= kMaxStep / d.lpNorm<Eigen::Infinity>();
    }
    bool accepted = false;
    Eigen::VectorXd x_new;
    Evaluation next;
    for (double t = 1.0; t > 1e-8; t *= 0.5) {
      x_new = (x + t * d).cwiseMax(lo).cwiseMin(hi);
      next = f(x_new);
      ++out.evaluations;
      // Armijo condition along the projected path.
      if (std::isfinite(next.value) && next.value >= current.value + 1e-4 * pg.dot(x_new - x)) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      break;
    }
    const Eigen::VectorXd s = x_new - x;
    const Eigen::VectorXd y = current.gradient - next.gradient;
    const double previous_value = current.value;
    x = x_new;
    current = next;
    if (s.dot(y) > 1e-12 * s.norm() * y.norm()) {
      s_hist.push_back(s);
      y_hist.push_back(y);
      if (static_cast<int>(s_hist.size()) > kMemory) {
        s_hist.pop_front();
        y_hist.pop_front();
      }
    }
    if (std::abs(current.value - previous_value) < 1e-10 * (1.0 + std::abs(current.value))) {
      break;
    }
  }
  out.x = x;
  out.value = current.value;
  return out;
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
                                const Eigen::Ref<const Eigen::VectorXd>& values, const GpHyperparameters& initial,
                                double initial_mean, const GpFitOptions& options) {
  if (points_m.rows() != values.size() || points_m.rows() < 2) {
    throw std::invalid_argument("fit_hyperparameters: needs at least 2 points with one value each, got " +
                                std::to_string(points_m.rows()) + " points and " + std::to_string(values.size()) +
                                " values");
  }
  if (!(options.length_scale_min_m > 0.0 && options.length_scale_min_m <= options.length_scale_max_m) ||
      !(options.signal_variance_min_rel > 0.0 && options.signal_variance_min_rel <= options.signal_variance_max_rel) ||
      !(options.noise_variance_min_rel > 0.0 && options.noise_variance_min_rel <= options.noise_variance_max_rel) ||
      options.restarts < 1 || options.max_iterations < 1) {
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
    const BoxAscentResult r = maximise_in_box(objective, start, lo, hi, options.max_iterations);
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

}  // namespace palp::mapping
