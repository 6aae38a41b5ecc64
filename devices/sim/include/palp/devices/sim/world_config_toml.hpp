#pragma once
// Reading a WorldConfig from TOML (keys documented in sim/world_config.hpp).

#include <string>

#include <toml++/toml.h>

#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

// `table` is the simulator table itself (e.g. (*file)["simulator"].as_table()); `prefix`
// is its dotted name, used in error keys. Starts from WorldConfig{} defaults (an empty
// table gives the defaults). Throws palp::core::ConfigError(full dotted key, reason) for
// unknown keys, wrong types and out-of-range values.
WorldConfig world_config_from_toml(const toml::table& table, const std::string& prefix = "simulator");

// Parses a file and reads its [simulator] table (a file without one gives the defaults).
// Throws ConfigError (key = path for parse errors).
WorldConfig world_config_from_file(const std::string& path);

}  // namespace palp::devices::sim
