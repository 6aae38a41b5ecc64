#include "scan_run_guards.hpp"

#include <ostream>

#include <fmt/format.h>

#include "device_command.hpp"

namespace palp::cli {

std::vector<std::string> move_devices(scan::DevicesConfig& devices, const DeviceUris& opt) {
  std::vector<std::string> changes;
  const auto apply = [&](const char* name, std::string& uri, const std::optional<std::string>& now) {
    if (!now || *now == uri) return;
    if (now->empty()) throw UsageError(fmt::format("--{}: empty device URI", name));
    // Checked before anything is written: a refused resume leaves no "device moved" event.
    (void)parse_uri_flag(fmt::format("--{}", name).c_str(), *now);
    changes.push_back(fmt::format("{} {} -> {}", name, uri, *now));
    uri = *now;
  };
  apply("stage", devices.stage, opt.stage);
  apply("actuators", devices.actuators, opt.actuators);
  apply("loadcells", devices.loadcells, opt.loadcells);
  const int sims = (devices.stage == "sim") + (devices.actuators == "sim") + (devices.loadcells == "sim");
  if (sims != 0 && sims != 3) {
    throw UsageError(
        "--stage/--actuators/--loadcells: the simulator ('sim') cannot be mixed with real devices");
  }
  devices.simulated = sims == 3;
  if (!changes.empty()) devices.named = true;
  return changes;
}

// The database failed mid-scan (a lock held past the busy timeout, a full disk): the
// session has retracted the tip. If the scan could not be marked interrupted, the run lock,
// released when this process ends, makes it show so.
int storage_failure(const storage::StorageError& e, bool marked, std::int64_t scan_id,
                    const std::string& db_path, CommandContext& ctx) {
  if (e.kind() == storage::StorageError::Kind::kReplaced) {
    // Whatever is at the path now is someone else's file: nothing is written to it, and the
    // scan cannot be resumed from it.
    ctx.err << fmt::format(
        "palpate: scan {} stopped with the tip retracted; the file now at {} was left as it is, and "
        "the scan's records went with the file that was moved away or removed\n",
        scan_id, db_path);
    return kExitStorage;
  }
  if (!marked) {
    ctx.err << fmt::format(
        "palpate: scan {} could not be marked interrupted; it shows as interrupted once this "
        "process has ended\n",
        scan_id);
  }
  ctx.err << fmt::format("palpate: scan {} interrupted; continue with: palpate scan --resume {} --db {}\n",
                         scan_id, scan_id, db_path);
  return kExitStorage;
}

}  // namespace palp::cli
