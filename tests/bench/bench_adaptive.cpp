// Speed of adaptive palpation's inner loop on the 80 x 25 mm region's 2,000-point candidate grid
// with 300 observations. BM_AdaptiveStep (one observation folded into the GP and the posterior
// on all candidates, then the acquisition and the pick) has a target of under 20 ms; the others
// show what the incremental posterior saves and what a hyperparameter refit costs (every
// refit_every steps).

#include <cmath>
#include <random>

#include <benchmark/benchmark.h>

#include "palp/core/notation.hpp"
#include "palp/mapping/adaptive/adaptive_planner.hpp"
#include "palp/mapping/adaptive/gaussian_process.hpp"

namespace {

using namespace palp::field;
using namespace palp::adaptive;

const CandidateGrid kGrid{80, 25, 1.0};  // 2,000 candidates
constexpr int kObservations = 300;

double phantom_n_per_mm(int ix, int iy) {
  const double bumps[3][3] = {{14.0, 12.5, 6.34}, {38.0, 12.0, 9.51}, {64.0, 13.0, 12.69}};
  double k = 0.25;
  for (const auto& b : bumps) {
    const double s = b[2] / 4.0;
    k += 0.8 * std::exp(-((ix - b[0]) * (ix - b[0]) + (iy - b[1]) * (iy - b[1])) / (2.0 * s * s));
  }
  return k;
}

AdaptivePlannerOptions bench_options() {
  AdaptivePlannerOptions options;
  options.refit_every = 25;  // refits at 102 + 25 k observations: none in the 301st step
  return options;
}

// A planner that has chosen and observed kObservations points on the paper-like phantom.
const AdaptivePlanner& planner_with_300_observations() {
  static const AdaptivePlanner planner = [] {
    AdaptivePlanner p(kGrid, bench_options());
    std::mt19937 rng(1);
    std::normal_distribution<double> noise(0.0, 0.02);
    while (p.probes() < kObservations) {
      const GridIndex next = *p.next();
      p.observe(next, phantom_n_per_mm(next.ix, next.iy) + noise(rng));
    }
    (void)p.next();  // the pending point of the timed step
    return p;
  }();
  return planner;
}

void BM_AdaptiveStep(benchmark::State& state) {
  const AdaptivePlanner& base = planner_with_300_observations();
  for (auto _ : state) {
    state.PauseTiming();
    AdaptivePlanner planner = base;
    const GridIndex probe = *planner.next();
    const std::uint64_t revision = planner.model().revision();
    state.ResumeTiming();
    planner.observe(probe, phantom_n_per_mm(probe.ix, probe.iy));
    const auto next = planner.next();
    benchmark::DoNotOptimize(next);
    state.PauseTiming();
    if (planner.model().revision() != revision || planner.model().size() != kObservations + 1) {
      state.SkipWithError("the step refitted or rebuilt the model: not the incremental path");
    }
    state.ResumeTiming();
  }
  state.counters["candidates"] = static_cast<double>(kGrid.size());
  state.counters["observations"] = kObservations;
}
BENCHMARK(BM_AdaptiveStep)->Unit(benchmark::kMillisecond);

// The same posterior from scratch: k(C, X) and one blocked triangular solve per step.
void BM_GpPredictFullGrid(benchmark::State& state) {
  const GaussianProcess& gp = planner_with_300_observations().model();
  PointsM candidates(kGrid.size(), 2);
  for (Eigen::Index i = 0; i < kGrid.size(); ++i) {
    candidates(i, 0) = palp::core::mm_to_m(kGrid.ix(i));
    candidates(i, 1) = palp::core::mm_to_m(kGrid.iy(i));
  }
  for (auto _ : state) {
    const GpPrediction p = gp.predict(candidates);
    benchmark::DoNotOptimize(p.mean.data());
  }
}
BENCHMARK(BM_GpPredictFullGrid)->Unit(benchmark::kMillisecond);

// One marginal-likelihood refit on 250 of the 300 observations (the planner's default
// max_fit_points), as done every refit_every steps, warm-started from hyperparameters a little
// off the optimum (length scale x1.5, noise x3), as after the field has been probed further.
void BM_AdaptiveRefit(benchmark::State& state) {
  const GaussianProcess& model = planner_with_300_observations().model();
  GpFitOptions fit = AdaptivePlannerOptions::default_fit_options();
  fit.restarts = 1;
  const Eigen::Index m = 250;
  PointsM x(m, 2);
  Eigen::VectorXd y(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    x.row(k) = model.points_m().row(k * model.size() / m);
    y(k) = model.values()(k * model.size() / m);
  }
  GpHyperparameters start = model.hyperparameters();
  start.length_scale_x_m *= 1.5;
  start.length_scale_y_m *= 1.5;
  start.noise_variance *= 3.0;
  int evaluations = 0;
  for (auto _ : state) {
    const GpFitResult r = fit_hyperparameters(model.kernel_type(), x, y, start, model.mean(), fit);
    evaluations = r.evaluations;
    benchmark::DoNotOptimize(r.log_marginal_likelihood);
  }
  state.counters["evaluations"] = evaluations;
}
BENCHMARK(BM_AdaptiveRefit)->Unit(benchmark::kMillisecond);

}  // namespace
