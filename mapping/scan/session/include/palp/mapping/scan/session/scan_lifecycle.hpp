#pragma once
// The life of a scan, written once for every way of running one (`palpate scan`, the console's
// POST /api/scans, `palpate compare`):
//
//   1. prepare   plan the grid, the probe sequence and the probing configuration (prepare_scan);
//                nothing opened, nothing written: a bad config is refused here
//   2. begin     refuse a database that cannot be written; take over a stored scan (its run lock
//                first) or, once the rig is open, record a new one and take its lock; open the rig
//                through the front end's opener (the console keeps its rig open between scans)
//   3. run       the config's strategy (make_session) under the front end's stop, pause and
//                listeners; a database failure mid-scan ends it with the tip out of the sample
//                and the scan marked interrupted where the database still lets it
//   4. map       a complete scan's map files (make_scan_map)
//   5. end       the run lock released with the lifecycle; the status is the database's
//
// Front ends keep only what is theirs: flags and messages (the CLI), HTTP codes and the live
// hub (the console), scoring against the phantom (compare).

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "palp/devices/device_error.hpp"
#include "palp/devices/factory/device_factory.hpp"
#include "palp/mapping/rig/rig.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/maps/scan_map.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::scan {

// Why a scan was not started or resumed. Nothing moved and nothing was written.
class ScanRefused : public std::runtime_error {
 public:
  enum class Reason {
    kNoScan,              // no scan of that id in the database
    kComplete,            // already complete, with its map
    kCompleteWithoutMap,  // already complete, its map not made yet
    kBeingRun,            // another process holds its run lock
  };
  ScanRefused(Reason reason, std::int64_t scan_id, const std::string& message)
      : std::runtime_error(message), reason_(reason), scan_id_(scan_id) {}
  Reason reason() const { return reason_; }
  std::int64_t scan_id() const { return scan_id_; }

 private:
  Reason reason_;
  std::int64_t scan_id_;
};

// A stored scan to resume, looked up by reading only: its row, and its config with the
// calibration records it started with (whatever is latest now).
struct ScanToResume {
  storage::ScanRecord record;
  ScanConfig config;
};

// Throws ScanRefused (kNoScan, kComplete, kCompleteWithoutMap), StorageError for a database
// that cannot be read (kNotFound for a missing file), core::ConfigError for a stored config or
// calibration that is no longer usable.
ScanToResume find_scan_to_resume(const std::string& db_path, std::int64_t scan_id);

// The run lock of scan `scan_id`, or ScanRefused(kBeingRun) naming its holder.
storage::ScanRunLock take_scan_run_lock(const std::string& db_path, std::int64_t scan_id);

// What a front end hands the running scan.
struct ScanControls {
  const std::atomic<bool>* stop = nullptr;   // required: the operator's stop (or a signal's)
  const std::atomic<bool>* pause = nullptr;  // optional: the operator's pause
  SessionCore::ProgressCallback on_progress;
  SessionCore::EventCallback on_event;
  // A database failure that ended the run, told at once, before the scan is marked interrupted
  // (a lock the operator can release then lets the mark through).
  std::function<void(const storage::StorageError&)> on_storage_failure;
};

// How a run ended: the session's result, and a database failure that ended it.
struct ScanOutcome {
  ScanResult result;
  std::optional<storage::StorageError> storage_failure;
  // With a storage failure: the scan could be marked interrupted now (else the released run
  // lock makes it show so). Never tried on a database file that was replaced.
  bool marked_interrupted = false;
};

class ScanLifecycle {
 public:
  // Opens (or hands out the already open) rig for the config; `stage` says how to treat a stage
  // that comes up locked (a resume homes it). May throw a front end's own error.
  using RigOpener = std::function<devices::Expected<rig::Rig>(
      const ScanConfig& config, const devices::factory::PositionerOpenOptions& stage)>;

  // A new scan of `config` (calibrations applied) into the database at `db_path`.
  ScanLifecycle(ScanConfig config, std::string db_path, std::string software_version);
  // A resume of `stored`; `device_changes` are the URIs that moved ("stage a -> b"), logged.
  ScanLifecycle(ScanToResume stored, std::vector<std::string> device_changes, std::string db_path,
                std::string software_version);
  ScanLifecycle(ScanLifecycle&&) noexcept;
  ScanLifecycle& operator=(ScanLifecycle&&) noexcept;
  ~ScanLifecycle();

  const ScanConfig& config() const { return *config_; }
  const ScanStart& start() const { return start_; }
  bool resuming() const { return resumed_.has_value(); }
  // The scan's id: the resumed one's, else 0 until begin() has recorded it.
  std::int64_t scan_id() const { return scan_id_; }

  // Step 2. A device failure comes back as the error (logged in a resumed scan's events); a
  // read-only database throws StorageError before the rig is opened; ScanRefused(kBeingRun) when
  // another process runs the scan.
  devices::Expected<std::int64_t> begin(const RigOpener& opener);
  // Step 3, after begin().
  ScanOutcome run(const ScanControls& controls);
  // Step 4: the map of the (complete) scan. Throws NothingToMapError, or std::runtime_error for a
  // file or record that cannot be written.
  MapReport make_map(MapRequest request);
  // The database the scan is in, after begin().
  storage::Repository& repository() { return *repository_; }
  // The scan's status as stored now ("interrupted" when the database cannot tell).
  std::string stored_status();

 private:
  std::unique_ptr<ScanConfig> config_;  // stable address: the session holds a reference
  ScanStart start_;
  std::string db_path_;
  std::string software_version_;
  std::optional<storage::ScanRecord> resumed_;
  std::vector<std::string> device_changes_;
  std::int64_t scan_id_ = 0;
  std::unique_ptr<rig::Rig> rig_;  // borrowed devices: owned by the front end's opener
  std::unique_ptr<storage::Database> database_;
  std::unique_ptr<storage::Repository> repository_;
  std::optional<storage::ScanRunLock> run_lock_;
};

// The opener of a front end that opens its own rig for the scan (the CLI, compare): open_rig
// with the wall clock, what it opened kept in `opened` for as long as the caller needs it.
ScanLifecycle::RigOpener open_rig_into(std::optional<rig::OpenedRig>& opened);

}  // namespace palp::scan
