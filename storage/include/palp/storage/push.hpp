#pragma once
// Pushing a rig's own scan database into a lab's (`palpate db push`): the source's scans, with
// their samples and curves, surface contacts, lines and readings, events, maps and peaks, and the
// calibrations they name, copied into the target row for row (times and values as stored; only
// the integer ids differ, mapped between the two databases).
//
// Idempotent: a scan is the same scan in both when its uuid is; a row already in the target is
// not copied again (a sample by its grid point, a contact by its lattice order, a line by its
// index, an event or a map by its whole content, counted as often as the source has it; a
// calibration by its whole content). Resumable: the new rows go in transactions of bounded size,
// a sample with its curve, a line with its readings, a map with its peaks always in one, so a push
// cut at any moment keeps what it committed and a rerun adds exactly the rest. The target's scan
// row mirrors the source's (status, finished_at, ...), written after the rows it covers: a scan
// first copied from a complete source says `interrupted` until its last row is in, never
// `complete` before.
//
// The source is only read. An SQLite source is opened read-only and may be written meanwhile by
// the scan that runs on it (WAL): each pass copies what that scan has committed so far.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "palp/storage/database.hpp"
#include "palp/storage/records.hpp"
#include "palp/storage/run_lock.hpp"

namespace palp::storage {

namespace detail {
struct Row;
}

// The rows a pass added to the target, by table.
struct PushedRows {
  std::int64_t samples = 0;
  std::int64_t curve_readings = 0;
  std::int64_t surface_contacts = 0;
  std::int64_t lines = 0;
  std::int64_t readings = 0;
  std::int64_t events = 0;
  std::int64_t maps = 0;
  std::int64_t peaks = 0;
  std::int64_t total() const {
    return samples + curve_readings + surface_contacts + lines + readings + events + maps + peaks;
  }
};

struct ScanPush {
  std::string uuid;
  std::string rig;
  std::int64_t source_id = 0;
  std::int64_t target_id = 0;                // 0 when skipped before the scan reached the target
  ScanStatus status = ScanStatus::kRunning;  // the source's, as the target now says
  bool created = false;                      // the scan was new in the target
  bool scan_row_updated = false;             // the target's scan row changed (e.g. its status)
  // Samples the target had whose numbers the source has since read again (at the surface
  // through the scan's contacts, as a raster or adaptive scan does when it completes).
  std::int64_t samples_updated = 0;
  // Another process holds the scan in the target (another push): nothing of it was copied.
  std::optional<RunLockHolder> held_by;
  PushedRows added;
  // The pass wrote something of this scan into the target.
  bool changed() const { return created || scan_row_updated || samples_updated > 0 || added.total() > 0; }
};

struct PushPass {
  std::vector<ScanPush> scans;  // in the source's id order
  std::int64_t calibrations_added = 0;
  bool stopped = false;  // Options::stop ended the pass before it had copied everything
  // The pass wrote something into the target.
  bool changed() const {
    return calibrations_added > 0 ||
           std::any_of(scans.begin(), scans.end(), [](const ScanPush& s) { return s.changed(); });
  }
};

class Pusher {
 public:
  struct Options {
    std::optional<std::int64_t> scan_id;  // the source's id of the one scan to push; all when empty
    // New rows per transaction, about: a sample with its curve, a line with its readings or a map
    // with its peaks is never split, so a transaction can hold one such group more.
    std::size_t rows_per_transaction = 2000;
    // While the source's scan is live (its run lock held by the process scanning), hold the
    // target's run lock of that scan between passes, so that readers of the target see it
    // running; a pusher that follows sets this. Otherwise the lock is held only during a pass.
    bool hold_live_scans = false;
    // Checked at each commit: once set, the pass ends there (what it committed stays).
    const std::atomic<bool>* stop = nullptr;
  };

  // Both databases must outlive the pusher; the source should be opened read-only
  // (OpenOptions::Mode::kReadOnly). Throws std::invalid_argument when both are one database.
  Pusher(Database& source, Database& target, Options options);
  Pusher(Database& source, Database& target) : Pusher(source, target, Options{}) {}
  ~Pusher();
  Pusher(const Pusher&) = delete;
  Pusher& operator=(const Pusher&) = delete;

  // One pass: copies what the target lacks. Throws StorageError (the target or the source lost,
  // refused, ...); what was committed before stays. Every pass reaches the target at least once,
  // so a pass with nothing to copy still finds a lost server. A scan of this uuid in the target that is
  // not the same scan (another start time or configuration) throws StorageError(kConstraint).
  PushPass push();

 private:
  struct Pushed {
    std::string state;  // the source scan's row and row counts when it was last pushed whole
    std::int64_t target_id = 0;
  };
  ScanPush push_scan(std::int64_t source_id);
  // Copies the scan's rows the target lacks, then its row; false when stopped on the way.
  bool copy_rows(ScanPush& out, const detail::Row& existing, const detail::Row& wanted);
  std::optional<std::int64_t> target_calibration(const std::optional<std::int64_t>& source_id,
                                                 std::int64_t& added);
  Database& source_;
  Database& target_;
  Options options_;
  std::map<std::int64_t, std::int64_t> calibrations_;  // source id -> target id
  std::map<std::int64_t, Pushed> unchanged_;           // source scan id -> when last pushed whole
  std::map<std::int64_t, ScanRunLock> held_;           // target scan id -> its run lock (live scans)
  std::int64_t calibrations_added_ = 0;
};

// Pushes, then waits `interval` (checking `stop` as it waits), again and again until `stop` is
// set; `on_pass` sees each pass. Returns when stopped; throws as Pusher::push does.
void follow(Pusher& pusher, std::chrono::milliseconds interval, const std::atomic<bool>& stop,
            const std::function<void(const PushPass&)>& on_pass);

}  // namespace palp::storage
