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
// The keys (name, type, unit, range, default, doc): adaptive_key_table(), printed in
// docs/configuration-reference.md. The table is read once, when the scan configuration is
// (ScanConfig::adaptive).

#include <string>

#include "palp/config/key_list.hpp"
#include "palp/mapping/adaptive/adaptive_planner.hpp"

namespace palp::scan {

// The planner options of the defaults above.
[[nodiscard]] adaptive::AdaptivePlannerOptions default_adaptive_options();

// Reads the body of an [adaptive] table given as TOML text (tools and tests; a scan
// configuration's is read with the file). `grid_step_mm` is the region's step (the seed spacing
// must not be finer). Throws core::ConfigError("adaptive.<key>", reason).
[[nodiscard]] adaptive::AdaptivePlannerOptions parse_adaptive_options(std::string text, double grid_step_mm);

// The [adaptive] table's keys.
const config::KeyTable& adaptive_key_table();

}  // namespace palp::scan
