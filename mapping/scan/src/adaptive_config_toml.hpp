#pragma once
// The [adaptive] reader over the parsed tree (scan_config.cpp reads the table once, at load).

#include "palp/config/toml_document.hpp"

#include "palp/mapping/adaptive/adaptive_planner.hpp"

namespace palp::scan {

// `table` null: the defaults. Throws core::ConfigError("adaptive.<key>", reason).
adaptive::AdaptivePlannerOptions read_adaptive_options(const toml::table* table, double grid_step_mm);

}  // namespace palp::scan
