#pragma once
// The steps around a scan's session that every way of running a scan takes (`palpate scan`,
// the console's POST /api/scans), so that a scan has the same rows and events wherever it was
// started or resumed.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "palp/devices/factory/device_factory.hpp"
#include "palp/mapping/scan/plan/probe_sequence.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

// Records a new scan: its row (status running, create_scan_row) and its "start" event.
// Returns its id.
std::int64_t record_new_scan(storage::Repository& repository, const ScanConfig& config,
                             const ProbeSequence& sequence, std::string_view software_version);

// Logs the takeover of a scan being resumed: a "resume" warning for one still marked running
// (its process ended without marking it), and a "devices" event per moved device URI.
void record_resume(storage::Repository& repository, const storage::ScanRecord& scan,
                   const std::vector<std::string>& device_changes);

// How a run opens the stage. A resumed scan's remaining points are positions in the frame it
// started in: a stage that lost its position (reset, power cycle) is homed, never just unlocked.
devices::factory::PositionerOpenOptions stage_open_options(bool resume);

// After the database failed mid-scan (a lock held past the busy timeout, a full disk): marks the
// scan interrupted and logs `what`, if the database lets it now. False if it does not: the run
// lock, released when the run ends, then makes the scan show as interrupted.
bool mark_interrupted_after_storage_failure(storage::Repository& repository, std::int64_t scan_id,
                                            const std::string& what);

}  // namespace palp::scan
