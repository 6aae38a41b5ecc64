#pragma once
// The whole text of a configuration file (a scan config, a validation plan, a CSV of
// measurements), read before it is parsed so that the parser can quote it.

#include <filesystem>
#include <string>
#include <string_view>

namespace palp::config {

// Throws core::ConfigError keyed by the path: "cannot open the <what>" / "cannot read the <what>".
std::string read_config_file(const std::filesystem::path& path, std::string_view what);

}  // namespace palp::config
