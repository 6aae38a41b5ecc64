#pragma once
// What guards a scan run of `palpate scan`: a database that fails mid-scan. (Device URIs that
// moved since the scan started: rig::move_devices.)

#include <cstdint>
#include <string>

#include "command_context.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::cli {

// Reports a database failure mid-scan, its error already told (the lifecycle has marked the scan interrupted where the
// database let it: `marked`), names the resume; returns the exit code. A database file that was
// replaced or removed is not written to again.
int storage_failure(const storage::StorageError& e, bool marked, std::int64_t scan_id,
                    const std::string& db_path, CommandContext& ctx);

}  // namespace palp::cli
