#pragma once
// Adaptive palpation: which grid point to probe next, from a Gaussian-process model of the
// stiffness field (Garg et al., CASE 2016 / Yan et al., RA-L 2021 in spirit).
//
//   1. a coarse seed lattice (every seed_spacing_mm, edges included), serpentine;
//   2. then one probe at a time: the GP posterior on the whole grid, the acquisition of
//      acquisition.hpp, the best unprobed candidate with stage travel as a tie-breaker;
//   3. stop at the probe budget (a fraction of the raster's points) or, if asked, when the
//      largest posterior std over the unprobed grid drops below a threshold.
// The GP is extended by one Cholesky row per observation; its hyperparameters are refitted by
// marginal likelihood every refit_every observations (and once, with restarts, after the seeds).
//
// The planner is deterministic: replaying the same observations in the same order (resume)
// reproduces the same choices.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "palp/core/notation.hpp"
#include "palp/mapping/adaptive/acquisition.hpp"
#include "palp/mapping/adaptive/gaussian_process.hpp"
#include "palp/mapping/field/grid_index.hpp"

namespace palp::adaptive {

struct AdaptivePlannerOptions {
  KernelType kernel = KernelType::matern52;
  double seed_spacing_mm = 5.0;
  double budget_fraction = 0.25;  // of the raster's nx * ny points, seeds included
  std::optional<double> stop_max_std_n_per_mm;
  int refit_every = 20;
  // The marginal likelihood costs O(n^3) per evaluation: fits use at most this many
  // observations, an evenly strided subset in probing order (deterministic).
  int max_fit_points = 250;
  double initial_length_scale_mm = 3.0;
  GpFitOptions fit = default_fit_options();
  AcquisitionOptions acquisition;

  // Length scales between 1 and 30 mm, isotropic, mean fixed at the robust background.
  // constexpr, so that a configuration's key list can show these defaults.
  [[nodiscard]] static constexpr GpFitOptions default_fit_options() {
    GpFitOptions fit;
    fit.isotropic = true;
    fit.fit_mean = false;
    fit.restarts = 3;
    fit.max_evaluations = 40;
    fit.length_scale_min_m = core::mm_to_m(1.0);
    fit.length_scale_max_m = core::mm_to_m(30.0);
    return fit;
  }
};

enum class AdaptiveStopReason { none, budget, uncertainty, exhausted };

class AdaptivePlanner {
 public:
  // Throws std::invalid_argument for an invalid grid or options (naming the value).
  AdaptivePlanner(const CandidateGrid& grid, const AdaptivePlannerOptions& options);

  // The point to probe next, or std::nullopt when the scan should stop (see stop_reason()).
  // Asking again without observing returns the same point.
  [[nodiscard]] std::optional<field::GridIndex> next();
  // A measured stiffness at a grid point (any unprobed point, not only the one next() gave:
  // resume replays stored samples). Throws std::invalid_argument for a point outside the grid,
  // a point already probed or a non-finite value.
  void observe(field::GridIndex index, double stiffness_n_per_mm);
  // A point that was probed without a usable value (flagged): never picked again, not modelled.
  void skip(field::GridIndex index);

  [[nodiscard]] AdaptiveStopReason stop_reason() const { return stop_reason_; }
  [[nodiscard]] int budget() const { return budget_; }
  [[nodiscard]] int probes() const { return static_cast<int>(order_.size()); }  // observed + skipped
  [[nodiscard]] int seed_count() const { return static_cast<int>(seeds_.size()); }
  [[nodiscard]] const std::vector<field::GridIndex>& order() const { return order_; }  // in probing order
  [[nodiscard]] const CandidateGrid& grid() const { return grid_; }
  [[nodiscard]] bool probed(field::GridIndex index) const;

  // Posterior of the current model on the whole grid, nx x ny, element (ix, iy); std is the
  // latent field's (no measurement noise). Both in N/mm. Before the seeds are complete, the
  // model of the observations so far (without changing the planner's choices); with none, the
  // prior.
  [[nodiscard]] Eigen::MatrixXd posterior_mean_n_per_mm();
  [[nodiscard]] Eigen::MatrixXd posterior_std_n_per_mm();
  [[nodiscard]] const GaussianProcess& model() const { return gp_; }
  [[nodiscard]] LevelThreshold level_threshold() const;

 private:
  [[nodiscard]] Eigen::Index flat(field::GridIndex index) const;
  [[nodiscard]] Eigen::Vector2d position_m(Eigen::Index flat_index) const;
  void mark_probed(field::GridIndex index);
  [[nodiscard]] GaussianProcess make_model() const;
  void refit_model(GaussianProcess& gp, int restarts) const;
  void build_model();
  void build_model_after_seeds();
  void refit(int restarts);
  [[nodiscard]] const CandidatePosterior& current_posterior(std::optional<CandidatePosterior>& scratch);
  [[nodiscard]] std::optional<field::GridIndex> choose();

  CandidateGrid grid_;
  AdaptivePlannerOptions options_;
  int budget_ = 0;
  std::vector<field::GridIndex> seeds_;
  int seeds_remaining_ = 0;
  std::vector<bool> probed_;
  std::vector<field::GridIndex> order_;
  std::vector<Eigen::Index> observed_;  // flat indices of the modelled observations
  std::vector<double> observed_values_;
  std::optional<field::GridIndex> pending_;
  AdaptiveStopReason stop_reason_ = AdaptiveStopReason::none;
  GaussianProcess gp_;
  CandidatePosterior posterior_;
  bool model_built_ = false;
  int observations_since_fit_ = 0;
};

}  // namespace palp::adaptive
