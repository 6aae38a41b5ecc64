#pragma once
// What guards a scan run of `palpate scan`: device URIs that moved since the scan started, and
// a database that fails mid-scan.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "command_context.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::cli {

// The devices' URIs now, for a resume (a restarted `palpate sim`, a renumbered port).
struct DeviceUris {
  std::optional<std::string> stage;
  std::optional<std::string> actuators;
  std::optional<std::string> loadcells;
};

// Points the stored config at the devices' new URIs; returns one line per change
// ("stage tcp://a -> tcp://b"). Throws UsageError for an empty or malformed URI or a mix of
// the built-in simulator and real devices.
std::vector<std::string> move_devices(scan::DevicesConfig& devices, const DeviceUris& now);

// Reports a database failure mid-scan, its error already told (the lifecycle has marked the scan interrupted where the
// database let it: `marked`), names the resume; returns the exit code. A database file that was
// replaced or removed is not written to again.
int storage_failure(const storage::StorageError& e, bool marked, std::int64_t scan_id,
                    const std::string& db_path, CommandContext& ctx);

}  // namespace palp::cli
