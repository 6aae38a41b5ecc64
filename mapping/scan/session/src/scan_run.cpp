#include "palp/mapping/scan/session/scan_run.hpp"

#include <fmt/format.h>

#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::scan {

std::int64_t record_new_scan(storage::Repository& repository, const ScanConfig& config,
                             const ProbeSequence& sequence, std::string_view software_version) {
  const std::int64_t id = create_scan_row(repository, config, sequence, software_version);
  const int points = sequence.planned_points();
  repository.log_event(
      id, storage::EventLevel::kInfo, "start",
      fmt::format("{} point{} planned, config {}", points, points == 1 ? "" : "s", config.source));
  return id;
}

void record_resume(storage::Repository& repository, const storage::ScanRecord& scan,
                   const std::vector<std::string>& device_changes) {
  if (scan.status == storage::ScanStatus::kRunning) {
    repository.log_event(scan.id, storage::EventLevel::kWarning, "resume",
                         "left running by a process that ended without marking it; taken over");
  }
  for (const auto& change : device_changes) {
    repository.log_event(scan.id, storage::EventLevel::kInfo, "devices", "device moved: " + change);
  }
}

devices::factory::PositionerOpenOptions stage_open_options(bool resume) {
  devices::factory::PositionerOpenOptions options;
  options.home_if_locked = resume;
  return options;
}

bool mark_interrupted_after_storage_failure(storage::Repository& repository, std::int64_t scan_id,
                                            const std::string& what) {
  bool marked = false;
  try {
    repository.set_status(scan_id, storage::ScanStatus::kInterrupted);
    marked = true;
    repository.log_event(scan_id, storage::EventLevel::kError, "storage", what);
  } catch (const storage::StorageError&) {
  }
  return marked;
}

}  // namespace palp::scan
