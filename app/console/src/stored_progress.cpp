#include "palp/console/stored_progress.hpp"

#include <optional>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::console {
namespace {

using nlohmann::json;

// The lines a continuous scan slides along `axis`: one per grid column for lines along y, one
// per grid row for lines along x. Nothing for a stored configuration this version cannot read.
std::optional<int> planned_lines(const storage::ScanRecord& scan, const std::string& axis) {
  try {
    const scan::ScanConfig config =
        scan::parse_scan_config(scan.config_text, fmt::format("scan {}", scan.id));
    return axis == "y" ? config.region.nx() : config.region.ny();
  } catch (const core::ConfigError&) {
    return std::nullopt;
  }
}

}  // namespace

json stored_progress(storage::Repository& repo, const storage::ScanRecord& scan, std::int64_t samples,
                     std::int64_t readings) {
  if (scan.strategy != scan::to_string(scan::Strategy::kContinuous))
    return {{"done", samples}, {"planned", scan.planned_points}, {"unit", "points"}, {"readings", 0}};
  const auto lines = repo.list_lines(scan.id);
  const std::optional<int> planned = lines.empty() ? std::nullopt : planned_lines(scan, lines.front().axis);
  return {{"done", lines.size()},
          {"planned", planned ? json(*planned) : json(nullptr)},
          {"unit", "lines"},
          {"readings", readings}};
}

}  // namespace palp::console
