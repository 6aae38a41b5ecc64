#pragma once
// The [adaptive] table of a scan configuration: options of the adaptive (Gaussian-process)
// strategy, read when scan.strategy = "adaptive". Parsing is strict like the rest of the scan
// configuration: an unknown key, a wrong type or an out-of-range value throws
// palp::core::ConfigError with the full dotted key ("adaptive.seed_spacing_mm"). Every key is
// optional; the defaults were tuned on the simulator (paper phantom and seeded random phantoms
// with balls of 5-13 mm, tops 0.5-2 mm deep: tests/mapping/test_adaptive_session_acceptance.cpp).
// Seed spacing: a 5 mm ball 2 mm deep rises above the texture only within about 2 mm of its
// centre. At the 25% budget both 4 and 5 mm lattices find every ball (the acquisition fills the
// gaps), even with such balls at the centres of 5 mm lattice cells; at 15% the 5 mm lattice
// misses them and the 4 mm one does not, so 4 mm (168 seeds on 81 x 26) is the default margin.
//
// | key                                 | default    | unit   | meaning |
// |-------------------------------------|------------|--------|---------|
// | adaptive.budget_fraction            | 0.25       | -      | probe budget as a fraction of the raster's nx * ny points, seeds included, (0, 1] |
// | adaptive.stop_max_std_n_per_mm      | (none)     | N/mm   | also stop when the largest posterior std over the unprobed grid is below this, > 0 |
// | adaptive.seed_spacing_mm            | 4          | mm     | spacing of the coarse seed lattice probed first (edges included), [step, 50] |
// | adaptive.kernel                     | "matern52" | -      | GP covariance: "matern52" or "squared_exponential" |
// | adaptive.initial_length_scale_mm    | 3          | mm     | first guess of the kernel's length scale, (0, 100] |
// | adaptive.length_scale_min_mm        | 1          | mm     | lower bound of the fitted length scale, (0, length_scale_max_mm) |
// | adaptive.length_scale_max_mm        | 30         | mm     | upper bound of the fitted length scale, <= 1000 |
// | adaptive.refit_every                | 20         | probes | hyperparameters refitted by marginal likelihood every this many observations, [1, 100000] |
// | adaptive.max_fit_points             | 250        | -      | observations used by a refit (evenly strided subset), [2, 5000] |
// | adaptive.straddle_z                 | 1.96       | -      | level-set acquisition z sigma - abs(mu - threshold), [0, 10] |
// | adaptive.peak_kappa                 | 1.96       | -      | peak acquisition mu + kappa sigma - local max, [0, 10] |
// | adaptive.peak_window_mm             | 3          | mm     | half-width of the neighbourhood of the local max, [0, 50] |
// | adaptive.threshold_mad_multiple     | 4          | -      | inclusion threshold = median + max(this * 1.4826 MAD, ...), [0, 100] |
// | adaptive.threshold_range_fraction   | 0.1        | -      | ... range_fraction * (max - median)), [0, 1] |
// | adaptive.travel_penalty             | 0.05       | -      | fraction of the largest std per grid diagonal travelled, [0, 10] |

#include <optional>

#include <toml++/toml.h>

#include "palp/mapping/adaptive/adaptive_planner.hpp"

namespace palp::scan {

// The planner options of the defaults above.
[[nodiscard]] adaptive::AdaptivePlannerOptions default_adaptive_options();

// Reads the [adaptive] table (null or absent: the defaults). `grid_step_mm` is the region's step
// (the seed spacing must not be finer). Throws core::ConfigError("adaptive.<key>", reason).
[[nodiscard]] adaptive::AdaptivePlannerOptions parse_adaptive_options(const toml::table* table,
                                                                      double grid_step_mm);
[[nodiscard]] adaptive::AdaptivePlannerOptions parse_adaptive_options(const std::optional<toml::table>& table,
                                                                      double grid_step_mm);

}  // namespace palp::scan
