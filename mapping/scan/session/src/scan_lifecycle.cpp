#include "palp/mapping/scan/session/scan_lifecycle.hpp"

#include <optional>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "palp/mapping/scan/plan/calibration_choice.hpp"
#include "palp/mapping/scan/session/scan_run.hpp"
#include "palp/storage/calibration_repository.hpp"

namespace palp::scan {

ScanToResume find_scan_to_resume(const std::string& db_path, std::int64_t scan_id) {
  storage::Database reader = storage::Database::open(db_path, {storage::OpenOptions::Mode::kRead});
  storage::Repository lookup(reader);
  auto found = lookup.get_scan(scan_id);
  if (!found)
    throw ScanRefused(ScanRefused::Reason::kNoScan, scan_id,
                      fmt::format("no scan {} in {}", scan_id, db_path));
  if (found->status == storage::ScanStatus::kComplete) {
    const bool has_map = !lookup.list_maps(found->id).empty();
    throw ScanRefused(has_map ? ScanRefused::Reason::kComplete : ScanRefused::Reason::kCompleteWithoutMap,
                      scan_id, fmt::format("scan {} is already complete", scan_id));
  }
  ScanToResume out{*found, parse_scan_config(found->config_text, fmt::format("scan {}", found->id))};
  // A resumed scan measures as its stored samples did: one made before the curve method was the
  // default (its file names no probe.method) goes on at the threshold, not half and half.
  if (const std::optional<std::string> method = lookup.first_contact_method(found->id))
    out.config.probe.method = *method == "threshold" ? ProbeMethod::kThreshold : ProbeMethod::kCurve;
  // The calibrations it started with, whatever is latest now.
  storage::CalibrationRepository calibrations(reader);
  apply_stored_calibrations(out.config, calibrations, found->kinematics_calibration_id,
                            found->loadcells_calibration_id, found->registration_calibration_id, db_path);
  return out;
}

storage::ScanRunLock take_scan_run_lock(const std::string& db_path, std::int64_t scan_id) {
  storage::RunLockHolder who;
  auto lock = storage::ScanRunLock::try_acquire(db_path, scan_id, &who);
  if (lock) return std::move(*lock);
  throw ScanRefused(ScanRefused::Reason::kBeingRun, scan_id,
                    who.pid > 0
                        ? fmt::format("scan {} is being run by pid {} since {}", scan_id, who.pid, who.since)
                        : fmt::format("scan {} is being run by another process", scan_id));
}

ScanLifecycle::ScanLifecycle(ScanConfig config, std::string db_path, std::string software_version)
    : config_(std::make_unique<ScanConfig>(std::move(config))),
      start_(prepare_scan(*config_)),
      db_path_(std::move(db_path)),
      software_version_(std::move(software_version)) {}

ScanLifecycle::ScanLifecycle(ScanToResume stored, std::vector<std::string> device_changes,
                             std::string db_path, std::string software_version)
    : config_(std::make_unique<ScanConfig>(std::move(stored.config))),
      start_(prepare_scan(*config_)),
      db_path_(std::move(db_path)),
      software_version_(std::move(software_version)),
      resumed_(std::move(stored.record)),
      device_changes_(std::move(device_changes)),
      scan_id_(resumed_->id) {}

ScanLifecycle::ScanLifecycle(ScanLifecycle&&) noexcept = default;
ScanLifecycle& ScanLifecycle::operator=(ScanLifecycle&&) noexcept = default;
ScanLifecycle::~ScanLifecycle() = default;

devices::Expected<std::int64_t> ScanLifecycle::begin(const RigOpener& opener) {
  if (resumed_) {
    database_ = std::make_unique<storage::Database>(
        storage::Database::open(db_path_, {storage::OpenOptions::Mode::kExisting}));
    repository_ = std::make_unique<storage::Repository>(*database_);
    run_lock_.emplace(take_scan_run_lock(db_path_, scan_id_));
    auto opened = opener(*config_, stage_open_options(true));
    if (!opened) {
      repository_->log_event(scan_id_, storage::EventLevel::kError, "device", opened.error().describe());
      return opened.error();
    }
    rig_ = std::make_unique<rig::Rig>(*opened);
    // Recorded once the devices are open: a resume refused at them (in use, unreachable) took
    // over nothing and moved no device.
    record_resume(*repository_, *resumed_, device_changes_);
    return scan_id_;
  }
  // A database on a read-only medium is refused before any device is touched.
  storage::Database::check_writable(db_path_);
  auto opened = opener(*config_, stage_open_options(false));
  if (!opened) return opened.error();
  rig_ = std::make_unique<rig::Rig>(*opened);
  database_ = std::make_unique<storage::Database>(storage::Database::open(db_path_));
  repository_ = std::make_unique<storage::Repository>(*database_);
  scan_id_ = record_new_scan(*repository_, *config_, *start_.sequence, software_version_);
  run_lock_.emplace(take_scan_run_lock(db_path_, scan_id_));
  return scan_id_;
}

ScanOutcome ScanLifecycle::run(const ScanControls& controls) {
  ScanOutcome outcome;
  std::unique_ptr<SessionCore> session = make_session(*config_, *rig_, *repository_, scan_id_);
  session->set_pause_request(controls.pause);
  if (controls.on_event) session->set_event_listener(controls.on_event);
  try {
    outcome.result = session->run(start_, *controls.stop, controls.on_progress);
  } catch (const storage::StorageError& e) {
    // The session has taken the tip out of the sample. Whatever is at the path of a replaced
    // file now is someone else's: nothing is written to it.
    outcome.storage_failure = e;
    outcome.result.end = ScanEnd::kInterrupted;
    if (controls.on_storage_failure) controls.on_storage_failure(e);
    if (e.kind() != storage::StorageError::Kind::kReplaced)
      outcome.marked_interrupted = mark_interrupted_after_storage_failure(*repository_, scan_id_, e.what());
  }
  return outcome;
}

MapReport ScanLifecycle::make_map(MapRequest request) {
  request.scan_id = scan_id_;
  return make_scan_map(*repository_, request);
}

std::string ScanLifecycle::stored_status() {
  try {
    if (repository_) {
      if (auto s = repository_->get_scan(scan_id_)) return storage::to_string(s->status);
    }
  } catch (const storage::StorageError&) {
    // A database that fails now cannot say: the released run lock makes the scan show as
    // interrupted (live_status).
  }
  return storage::to_string(storage::ScanStatus::kInterrupted);
}

ScanLifecycle::RigOpener open_rig_into(std::optional<rig::OpenedRig>& opened) {
  return [&opened](const ScanConfig& config,
                   const devices::factory::PositionerOpenOptions& stage) -> devices::Expected<rig::Rig> {
    auto o = rig::open_rig(config, nullptr, stage);
    if (!o) return o.error();
    opened.emplace(std::move(*o));
    return opened->rig();
  };
}

}  // namespace palp::scan
