#include "palp/mapping/scan/adaptive_config.hpp"

#include <fmt/format.h>

#include "palp/config/strict_table.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"

namespace palp::scan {

using config::Range;
using config::StrictTable;

adaptive::AdaptivePlannerOptions default_adaptive_options() {
  adaptive::AdaptivePlannerOptions o;
  o.seed_spacing_mm = 4.0;
  return o;
}

adaptive::AdaptivePlannerOptions parse_adaptive_options(const toml::table* table, double grid_step_mm) {
  adaptive::AdaptivePlannerOptions o = default_adaptive_options();
  StrictTable t(table, "adaptive");
  o.budget_fraction = t.number("budget_fraction", o.budget_fraction, {0.0, 1.0, true, false});
  o.stop_max_std_n_per_mm = t.number("stop_max_std_n_per_mm", Range::positive());
  o.seed_spacing_mm = t.number("seed_spacing_mm", o.seed_spacing_mm, {0.0, 50.0, true, false});
  if (o.seed_spacing_mm < grid_step_mm) {
    throw core::ConfigError(
        t.key("seed_spacing_mm"),
        fmt::format("must be at least region.step_mm ({:g}), got {:g}", grid_step_mm, o.seed_spacing_mm));
  }
  o.kernel = adaptive::kernel_type_from_string(
      t.choice("kernel", std::string(to_string(o.kernel)), {"matern52", "squared_exponential"}));
  o.initial_length_scale_mm =
      t.number("initial_length_scale_mm", o.initial_length_scale_mm, Range::positive(100.0));
  const double l_min_mm =
      t.number("length_scale_min_mm", core::m_to_mm(o.fit.length_scale_min_m), Range::positive(1000.0));
  const double l_max_mm =
      t.number("length_scale_max_mm", core::m_to_mm(o.fit.length_scale_max_m), Range::positive(1000.0));
  if (!(l_min_mm < l_max_mm)) {
    throw core::ConfigError(
        t.key("length_scale_min_mm"),
        fmt::format("must be below adaptive.length_scale_max_mm ({:g}), got {:g}", l_max_mm, l_min_mm));
  }
  o.fit.length_scale_min_m = core::mm_to_m(l_min_mm);
  o.fit.length_scale_max_m = core::mm_to_m(l_max_mm);
  o.refit_every = t.integer("refit_every", o.refit_every, 1, 100000);
  o.max_fit_points = t.integer("max_fit_points", o.max_fit_points, 2, 5000);
  adaptive::AcquisitionOptions& a = o.acquisition;
  a.straddle_z = t.number("straddle_z", a.straddle_z, Range::non_negative(10.0));
  a.peak_kappa = t.number("peak_kappa", a.peak_kappa, Range::non_negative(10.0));
  a.peak_window_mm = t.number("peak_window_mm", a.peak_window_mm, Range::non_negative(50.0));
  a.threshold_mad_multiple =
      t.number("threshold_mad_multiple", a.threshold_mad_multiple, Range::non_negative(100.0));
  a.threshold_range_fraction =
      t.number("threshold_range_fraction", a.threshold_range_fraction, Range::non_negative(1.0));
  a.travel_penalty = t.number("travel_penalty", a.travel_penalty, Range::non_negative(10.0));
  t.finish();
  return o;
}

adaptive::AdaptivePlannerOptions parse_adaptive_options(const std::optional<toml::table>& table,
                                                        double grid_step_mm) {
  return parse_adaptive_options(table ? &*table : nullptr, grid_step_mm);
}

}  // namespace palp::scan
