#pragma once
// Reading a WorldConfig from TOML (the keys: world_key_tables(), printed in
// docs/configuration-reference.md).

#include <string>
#include <vector>

#include <toml++/toml.h>

#include "palp/config/document.hpp"
#include "palp/config/key_list.hpp"
#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

// `table` is the simulator table itself (e.g. (*file)["simulator"].as_table()); `prefix`
// is its dotted name, used in error keys. Starts from WorldConfig{} defaults (an empty
// table gives the defaults). Throws palp::core::ConfigError(full dotted key, reason) for
// unknown keys, wrong types and out-of-range values. `faults_allowed`: the table may hold
// a `faults` sub-table (read by simulator_config_from_toml, not here).
WorldConfig world_config_from_toml(const toml::table& table, const std::string& prefix, bool faults_allowed);
WorldConfig world_config_from_toml(const toml::table& table, const std::string& prefix = "simulator");

// The [simulator] table of a parsed file; nullptr when it has none; a non-table throws.
const toml::table* simulator_table_of(const config::Document& document);

// Reads a file (config::parse_toml) and its [simulator] table (a file without one gives the
// defaults). Throws ConfigError (syntax errors keyed "path:line:column").
WorldConfig world_config_from_file(const std::string& path);

// The key lists of [simulator] and its subtables ([simulator.faults]: fault_key_tables()).
std::vector<const config::KeyTable*> world_key_tables();

}  // namespace palp::devices::sim
