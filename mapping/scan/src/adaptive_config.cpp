#include "palp/mapping/scan/adaptive_config.hpp"

#include <fmt/format.h>

#include "adaptive_config_toml.hpp"
#include "palp/config/document.hpp"
#include "palp/config/strict_table.hpp"
#include "palp/config/toml_document.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"

namespace palp::scan {
namespace {

using config::Key;
using config::KeyTable;
using config::Range;
using config::StrictTable;
using config::Type;

// Every key is optional; the defaults were tuned on the simulator (paper phantom and seeded
// random phantoms with balls of 5-13 mm, tops 0.5-2 mm deep:
// tests/mapping/test_adaptive_session_acceptance.cpp). Seed spacing: a 5 mm ball 2 mm deep
// rises above the texture only within about 2 mm of its centre. At the 25% budget both 4 and
// 5 mm lattices find every ball (the acquisition fills the gaps), even with such balls at the
// centres of 5 mm lattice cells; at 15% the 5 mm lattice misses them and the 4 mm one does
// not, so 4 mm (168 seeds on 81 x 26) is the default margin.
//
// The defaults are the planner's own (AdaptivePlannerOptions, which cannot see a key list), but
// for the seed spacing: the planner's 5 mm is its callers' default, a scan's is this 4 mm.
constexpr adaptive::AdaptivePlannerOptions kPlanner{};
constexpr std::string_view kKernels[] = {"matern52", "squared_exponential"};
constexpr Key kBudget{.name = "budget_fraction",
                      .range = {0.0, 1.0, true, false},
                      .fallback = kPlanner.budget_fraction,
                      .doc = "probe budget as a fraction of the raster's nx * ny points, seeds included"};
constexpr Key kStopStd{
    .name = "stop_max_std_n_per_mm",
    .unit = "N/mm",
    .range = Range::positive(),
    .default_text = "(none)",
    .doc = "also stop when the largest posterior std over the unprobed grid is below this"};
constexpr Key kSeedSpacing{.name = "seed_spacing_mm",
                           .unit = "mm",
                           .range = {0.0, 50.0, true, false},
                           .fallback = 4.0,
                           .doc = "spacing of the coarse seed lattice probed first (edges included)",
                           .range_note = ">= region.step_mm"};
constexpr Key kKernel{.name = "kernel",
                      .type = Type::kChoice,
                      .default_text = "\"matern52\"",
                      .doc = "GP covariance",
                      .choices = kKernels};
constexpr Key kInitialLength{.name = "initial_length_scale_mm",
                             .unit = "mm",
                             .range = Range::positive(100.0),
                             .fallback = kPlanner.initial_length_scale_mm,
                             .doc = "first guess of the kernel's length scale"};
constexpr Key kLengthMin{.name = "length_scale_min_mm",
                         .unit = "mm",
                         .range = Range::positive(1000.0),
                         .fallback = core::m_to_mm(kPlanner.fit.length_scale_min_m),
                         .doc = "lower bound of the fitted length scale",
                         .range_note = "< length_scale_max_mm"};
constexpr Key kLengthMax{.name = "length_scale_max_mm",
                         .unit = "mm",
                         .range = Range::positive(1000.0),
                         .fallback = core::m_to_mm(kPlanner.fit.length_scale_max_m),
                         .doc = "upper bound of the fitted length scale"};
constexpr Key kRefitEvery{
    .name = "refit_every",
    .type = Type::kInteger,
    .unit = "probes",
    .range = {1.0, 100000.0},
    .fallback = kPlanner.refit_every,
    .doc = "hyperparameters refitted by marginal likelihood every this many observations"};
constexpr Key kMaxFitPoints{.name = "max_fit_points",
                            .type = Type::kInteger,
                            .range = {2.0, 5000.0},
                            .fallback = kPlanner.max_fit_points,
                            .doc = "observations used by a refit (evenly strided subset)"};
constexpr Key kStraddleZ{.name = "straddle_z",
                         .range = Range::non_negative(10.0),
                         .fallback = kPlanner.acquisition.straddle_z,
                         .doc = "level-set acquisition z sigma - abs(mu - threshold)"};
constexpr Key kPeakKappa{.name = "peak_kappa",
                         .range = Range::non_negative(10.0),
                         .fallback = kPlanner.acquisition.peak_kappa,
                         .doc = "peak acquisition mu + kappa sigma - local max"};
constexpr Key kPeakWindow{.name = "peak_window_mm",
                          .unit = "mm",
                          .range = Range::non_negative(50.0),
                          .fallback = kPlanner.acquisition.peak_window_mm,
                          .doc = "half-width of the neighbourhood of the local max"};
constexpr Key kMadMultiple{.name = "threshold_mad_multiple",
                           .range = Range::non_negative(100.0),
                           .fallback = kPlanner.acquisition.threshold_mad_multiple,
                           .doc = "inclusion threshold = median + max(this * 1.4826 MAD, ...)"};
constexpr Key kRangeFraction{.name = "threshold_range_fraction",
                             .range = Range::non_negative(1.0),
                             .fallback = kPlanner.acquisition.threshold_range_fraction,
                             .doc = "... range_fraction * (max - median))"};
constexpr Key kTravelPenalty{.name = "travel_penalty",
                             .range = Range::non_negative(10.0),
                             .fallback = kPlanner.acquisition.travel_penalty,
                             .doc = "fraction of the largest std per grid diagonal travelled"};
constexpr Key kAdaptiveKeys[] = {kBudget,    kStopStd,    kSeedSpacing, kKernel,        kInitialLength,
                                 kLengthMin, kLengthMax,  kRefitEvery,  kMaxFitPoints,  kStraddleZ,
                                 kPeakKappa, kPeakWindow, kMadMultiple, kRangeFraction, kTravelPenalty};
constexpr KeyTable kAdaptiveTable{
    "adaptive", "the adaptive (Gaussian-process) strategy, read when scan.strategy = \"adaptive\"",
    kAdaptiveKeys};

}  // namespace

adaptive::AdaptivePlannerOptions read_adaptive_options(const toml::table* table, double grid_step_mm) {
  adaptive::AdaptivePlannerOptions o;
  StrictTable t(table, kAdaptiveTable);
  o.budget_fraction = t.value(kBudget);
  o.stop_max_std_n_per_mm = t.number(kStopStd);
  o.seed_spacing_mm = t.value(kSeedSpacing);
  if (o.seed_spacing_mm < grid_step_mm) {
    throw core::ConfigError(
        t.key(kSeedSpacing),
        fmt::format("must be at least region.step_mm ({:g}), got {:g}", grid_step_mm, o.seed_spacing_mm));
  }
  o.kernel = adaptive::kernel_type_from_string(t.choice(kKernel));
  o.initial_length_scale_mm = t.value(kInitialLength);
  const double l_min_mm = t.value(kLengthMin);
  const double l_max_mm = t.value(kLengthMax);
  if (!(l_min_mm < l_max_mm)) {
    throw core::ConfigError(
        t.key(kLengthMin),
        fmt::format("must be below adaptive.length_scale_max_mm ({:g}), got {:g}", l_max_mm, l_min_mm));
  }
  o.fit.length_scale_min_m = core::mm_to_m(l_min_mm);
  o.fit.length_scale_max_m = core::mm_to_m(l_max_mm);
  o.refit_every = t.integer_value(kRefitEvery);
  o.max_fit_points = t.integer_value(kMaxFitPoints);
  adaptive::AcquisitionOptions& a = o.acquisition;
  a.straddle_z = t.value(kStraddleZ);
  a.peak_kappa = t.value(kPeakKappa);
  a.peak_window_mm = t.value(kPeakWindow);
  a.threshold_mad_multiple = t.value(kMadMultiple);
  a.threshold_range_fraction = t.value(kRangeFraction);
  a.travel_penalty = t.value(kTravelPenalty);
  t.finish();
  return o;
}

adaptive::AdaptivePlannerOptions default_adaptive_options() { return read_adaptive_options(nullptr, 0.0); }

adaptive::AdaptivePlannerOptions parse_adaptive_options(std::string text, double grid_step_mm) {
  const config::Document document = config::parse_toml(std::move(text), "adaptive");
  return read_adaptive_options(&config::toml_root(document), grid_step_mm);
}

const config::KeyTable& adaptive_key_table() { return kAdaptiveTable; }

}  // namespace palp::scan
