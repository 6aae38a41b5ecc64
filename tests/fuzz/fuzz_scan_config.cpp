// libFuzzer target: the scan configuration, from TOML text to a validated ScanConfig. Any
// text must either parse into a config whose every bound holds or be refused with a
// core::ConfigError naming a key; no other exception, crash, hang or unbounded allocation.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "palp/core/config_error.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace {

// Planning is linear in the points; beyond this a run would be slow, not wrong.
constexpr long long kPlannedPointsChecked = 20000;

void check(const palp::scan::ScanConfig& c) {
  using palp::scan::kMaxGridPoints;
  const long long points = static_cast<long long>(c.region.nx()) * c.region.ny();
  if (c.region.nx() < 1 || c.region.ny() < 1 || points > kMaxGridPoints) std::abort();
  if (!(c.region.step_mm >= palp::scan::kStageResolutionMm)) std::abort();
  if (!(c.probe.approach_step_mm >= palp::scan::kStageResolutionMm)) std::abort();
  if (!(c.probe.depth_mm >= palp::scan::kStageResolutionMm)) std::abort();
  if (!(c.loadcells.rate_hz > 0.0)) std::abort();
  if (!(c.scan.max_hold_s >= 0.0 && c.scan.max_hold_s <= palp::scan::kMaxHoldLimitS)) std::abort();
  if (points > kPlannedPointsChecked) return;
  const palp::scan::ScanPlan plan = palp::scan::plan_scan(c);
  if (static_cast<long long>(plan.points.size()) != points) std::abort();
  if (!std::isfinite(plan.duration.total_s) || plan.duration.total_s < 0.0) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  try {
    check(palp::scan::parse_scan_config(std::move(text), "fuzz.toml"));
  } catch (const palp::core::ConfigError& e) {
    if (std::string(e.key()).empty()) std::abort();  // every refusal names a key
  }
  return 0;
}
