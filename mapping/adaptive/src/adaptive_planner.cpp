#include "palp/mapping/adaptive/adaptive_planner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "palp/core/notation.hpp"

namespace palp::adaptive {

namespace {

std::vector<int> lattice(int n, int spacing) {
  std::vector<int> v;
  for (int i = 0; i < n; i += spacing) {
    v.push_back(i);
  }
  if (v.back() != n - 1) {
    v.push_back(n - 1);  // cover the far edge as well
  }
  return v;
}

PointsM grid_points_m(const CandidateGrid& grid) {
  PointsM p(grid.size(), 2);
  for (Eigen::Index i = 0; i < grid.size(); ++i) {
    p(i, 0) = core::mm_to_m(grid.ix(i) * grid.step_mm);
    p(i, 1) = core::mm_to_m(grid.iy(i) * grid.step_mm);
  }
  return p;
}

void require(bool ok, const std::string& what) {
  if (!ok) {
    throw std::invalid_argument("adaptive planner: " + what);
  }
}

}  // namespace

AdaptivePlanner::AdaptivePlanner(const CandidateGrid& grid, const AdaptivePlannerOptions& options)
    : grid_(grid),
      options_(options),
      gp_(options.kernel,
          {core::mm_to_m(options.initial_length_scale_mm), core::mm_to_m(options.initial_length_scale_mm),
           1.0, 1e-2},
          0.0),
      posterior_((grid.validate(), grid_points_m(grid))) {
  require(std::isfinite(options.seed_spacing_mm) && options.seed_spacing_mm >= grid.step_mm,
          "seed_spacing_mm must be at least the grid step, got " + std::to_string(options.seed_spacing_mm));
  require(options.budget_fraction > 0.0 && options.budget_fraction <= 1.0,
          "budget_fraction must be in (0, 1], got " + std::to_string(options.budget_fraction));
  require(!options.stop_max_std_n_per_mm || *options.stop_max_std_n_per_mm > 0.0,
          "stop_max_std_n_per_mm must be > 0");
  require(options.refit_every >= 1, "refit_every must be >= 1, got " + std::to_string(options.refit_every));
  require(options.max_fit_points >= 2,
          "max_fit_points must be >= 2, got " + std::to_string(options.max_fit_points));
  require(options.initial_length_scale_mm > 0.0, "initial_length_scale_mm must be > 0");
  budget_ =
      std::max(1, static_cast<int>(std::floor(options.budget_fraction * static_cast<double>(grid.size()))));
  probed_.assign(static_cast<std::size_t>(grid.size()), false);
  const int spacing = std::max(1, static_cast<int>(std::lround(options.seed_spacing_mm / grid.step_mm)));
  const std::vector<int> xs = lattice(grid.nx, spacing);
  const std::vector<int> ys = lattice(grid.ny, spacing);
  // Serpentine, like the raster, so that seeding costs little travel.
  for (std::size_t row = 0; row < ys.size(); ++row) {
    for (std::size_t k = 0; k < xs.size(); ++k) {
      const int ix = row % 2 == 0 ? xs[k] : xs[xs.size() - 1 - k];
      seeds_.push_back({ix, ys[row]});
    }
  }
  seeds_remaining_ = static_cast<int>(seeds_.size());
}

Eigen::Index AdaptivePlanner::flat(field::GridIndex index) const {
  require(index.ix >= 0 && index.iy >= 0 && index.ix < grid_.nx && index.iy < grid_.ny,
          "grid point (" + std::to_string(index.ix) + ", " + std::to_string(index.iy) + ") is outside the " +
              std::to_string(grid_.nx) + " x " + std::to_string(grid_.ny) + " grid");
  return grid_.index(index.ix, index.iy);
}

Eigen::Vector2d AdaptivePlanner::position_m(Eigen::Index i) const {
  return posterior_.candidates_m().row(i).transpose();
}

bool AdaptivePlanner::probed(field::GridIndex index) const {
  return probed_[static_cast<std::size_t>(flat(index))];
}

void AdaptivePlanner::mark_probed(field::GridIndex index) {
  const Eigen::Index i = flat(index);
  require(!probed_[static_cast<std::size_t>(i)], "grid point (" + std::to_string(index.ix) + ", " +
                                                     std::to_string(index.iy) + ") was already probed");
  probed_[static_cast<std::size_t>(i)] = true;
  order_.push_back(index);
  if (pending_ && *pending_ == index) {
    pending_.reset();
  }
  if (std::find(seeds_.begin(), seeds_.end(), index) != seeds_.end()) {
    --seeds_remaining_;
  }
}

void AdaptivePlanner::build_model_after_seeds() {
  // Built as soon as the last seed is in, whether the observations came through next() or are
  // replayed on resume, so that both paths run the same sequence of updates and refits.
  if (!model_built_ && seeds_remaining_ == 0) {
    build_model();
  }
}

void AdaptivePlanner::observe(field::GridIndex index, double stiffness_n_per_mm) {
  require(std::isfinite(stiffness_n_per_mm), "stiffness must be finite");
  mark_probed(index);
  const Eigen::Index i = flat(index);
  observed_.push_back(i);
  observed_values_.push_back(stiffness_n_per_mm);
  if (model_built_) {
    gp_.add_observation(position_m(i), stiffness_n_per_mm);
    if (++observations_since_fit_ >= options_.refit_every) {
      refit(1);  // warm start from the current hyperparameters
    }
  }
  build_model_after_seeds();
}

void AdaptivePlanner::skip(field::GridIndex index) {
  mark_probed(index);
  build_model_after_seeds();
}

LevelThreshold AdaptivePlanner::level_threshold() const {
  if (observed_values_.empty()) {
    return {};
  }
  const Eigen::Map<const Eigen::VectorXd> y(observed_values_.data(),
                                            static_cast<Eigen::Index>(observed_values_.size()));
  return robust_level_threshold(y, options_.acquisition);
}

void AdaptivePlanner::refit(int restarts) {
  observations_since_fit_ = 0;
  refit_model(gp_, restarts);
}

void AdaptivePlanner::refit_model(GaussianProcess& gp, int restarts) const {
  // Without a fitted mean, the prior is the tissue's background stiffness.
  const double mean = options_.fit.fit_mean ? gp.mean() : level_threshold().background;
  const Eigen::Index n = gp.size();
  if (n < 2) {
    gp.set_mean(mean);
    return;
  }
  GpFitOptions fit = options_.fit;
  fit.restarts = restarts;
  GpFitResult r;
  if (n <= options_.max_fit_points) {
    r = fit_hyperparameters(gp.kernel_type(), gp.points_m(), gp.values(), gp.hyperparameters(), mean, fit);
  } else {
    const Eigen::Index m = options_.max_fit_points;
    PointsM x(m, 2);
    Eigen::VectorXd y(m);
    for (Eigen::Index k = 0; k < m; ++k) {
      const Eigen::Index i = k * n / m;
      x.row(k) = gp.points_m().row(i);
      y(k) = gp.values()(i);
    }
    r = fit_hyperparameters(gp.kernel_type(), x, y, gp.hyperparameters(), mean, fit);
  }
  gp.set_hyperparameters(r.hyperparameters, r.mean);
}

GaussianProcess AdaptivePlanner::make_model() const {
  GaussianProcess gp = gp_;
  PointsM x(static_cast<Eigen::Index>(observed_.size()), 2);
  for (std::size_t k = 0; k < observed_.size(); ++k) {
    x.row(static_cast<Eigen::Index>(k)) = position_m(observed_[k]).transpose();
  }
  const Eigen::Map<const Eigen::VectorXd> y(observed_values_.data(),
                                            static_cast<Eigen::Index>(observed_values_.size()));
  if (!observed_values_.empty()) {
    // Start from the data's own scale so that the first fit begins somewhere sensible.
    GpHyperparameters h = gp.hyperparameters();
    const double var = std::max((y.array() - y.mean()).square().mean(), 1e-12);
    h.signal_variance = var;
    h.noise_variance = 1e-2 * var;
    gp.set_hyperparameters(h, gp.mean());
  }
  gp.set_data(x, y);
  refit_model(gp, options_.fit.restarts);
  return gp;
}

void AdaptivePlanner::build_model() {
  gp_ = make_model();
  model_built_ = true;
  observations_since_fit_ = 0;
}

std::optional<field::GridIndex> AdaptivePlanner::next() {
  if (pending_) {
    return pending_;
  }
  stop_reason_ = AdaptiveStopReason::none;
  if (probes() >= budget_) {
    stop_reason_ = AdaptiveStopReason::budget;
    return std::nullopt;
  }
  for (const field::GridIndex& seed : seeds_) {
    if (!probed_[static_cast<std::size_t>(flat(seed))]) {
      pending_ = seed;
      return pending_;
    }
  }
  pending_ = choose();
  return pending_;
}

std::optional<field::GridIndex> AdaptivePlanner::choose() {
  posterior_.sync(gp_);
  const Eigen::VectorXd std_dev = posterior_.standard_deviation();
  if (options_.stop_max_std_n_per_mm) {
    double max_std = 0.0;
    for (Eigen::Index i = 0; i < grid_.size(); ++i) {
      if (!probed_[static_cast<std::size_t>(i)]) {
        max_std = std::max(max_std, std_dev(i));
      }
    }
    if (max_std < *options_.stop_max_std_n_per_mm) {
      stop_reason_ = AdaptiveStopReason::uncertainty;
      return std::nullopt;
    }
  }
  const double threshold = level_threshold().threshold;
  const Eigen::VectorXd scores =
      acquisition_scores(grid_, posterior_.mean(), std_dev, threshold, options_.acquisition);
  std::optional<Eigen::Index> current;
  if (!order_.empty()) {
    current = flat(order_.back());
  }
  const std::optional<Eigen::Index> best =
      select_candidate(grid_, scores, std_dev, probed_, current, options_.acquisition);
  if (!best) {
    stop_reason_ = AdaptiveStopReason::exhausted;
    return std::nullopt;
  }
  return field::GridIndex{grid_.ix(*best), grid_.iy(*best)};
}

const CandidatePosterior& AdaptivePlanner::current_posterior(std::optional<CandidatePosterior>& scratch) {
  if (model_built_) {
    posterior_.sync(gp_);
    return posterior_;
  }
  // Still seeding: a model of the seeds so far, without changing the planner's own state (so
  // that looking at the maps does not change what is probed next).
  scratch.emplace(posterior_.candidates_m());
  scratch->sync(make_model());
  return *scratch;
}

Eigen::MatrixXd AdaptivePlanner::posterior_mean_n_per_mm() {
  std::optional<CandidatePosterior> scratch;
  const CandidatePosterior& p = current_posterior(scratch);
  return Eigen::Map<const Eigen::MatrixXd>(p.mean().data(), grid_.nx, grid_.ny);
}

Eigen::MatrixXd AdaptivePlanner::posterior_std_n_per_mm() {
  std::optional<CandidatePosterior> scratch;
  const Eigen::VectorXd s = current_posterior(scratch).standard_deviation();
  return Eigen::Map<const Eigen::MatrixXd>(s.data(), grid_.nx, grid_.ny);
}

}  // namespace palp::adaptive
