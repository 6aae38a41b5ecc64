#pragma once
// A scan's session, one run loop for every strategy: the scan it runs for, the rig, the database,
// the events log (stored, then told to a listener), and the loop itself. Each turn it checks the
// operator's stop, the operator's pause (the unit in progress finished, the tip taken out, a hold
// on the rig clock, "pause" and "resume" logged) and the hold watch (a feed hold longer than
// scan.max_hold_s ends the run, interrupted, once released), then asks its strategy
// (session_strategy.hpp) for the next unit of work: a point for raster and adaptive
// (point_strategy), a line for continuous (line_strategy). It ends the run complete, interrupted
// (stop, device failure, a hold too long: resumable) or failed (safety abort, no surface), with
// the tip taken out of the sample on every short end, and reports as it goes (ScanProgress) and
// how it ended (ScanResult). make_session gives the config's strategy.
//
// Feed holds (hold_watch.hpp): the events log (kind "hold") and the progress callback
// (ScanProgress::paused) say "paused (feed hold)" when one begins and "resumed" when it ends. A
// stop during a hold gives the held move up (positioner.hpp) and retracts. Resuming: the strategy
// reads what the scan stored before the run starts, and does only what is left.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "palp/devices/device_error.hpp"
#include "palp/mapping/rig/rig.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

struct ScanProgress {
  int done = 0;  // points with a stored sample
  int planned = 0;
  int done_at_start = 0;  // of them, stored before this run (a resumed scan's): for rates
  double last_stiffness_n_per_mm = storage::kMissing;
  double physical_elapsed_s = 0.0;  // session clock (simulated time for a simulator)
  // The sample just stored (after the first probe of a run): where, what it measured.
  int ix = -1;
  int iy = -1;
  double x_mm = storage::kMissing;
  double y_mm = storage::kMissing;
  double normal_force_n = storage::kMissing;
  std::uint32_t flags = 0;
  bool paused = false;  // the stage is in a feed hold (told when it begins and ends)
  // A continuous scan counts lines, not points: done and planned are lines, and `readings` the
  // load-cell readings stored so far.
  bool counts_lines = false;
  std::int64_t readings = 0;
};

// kNoSurface: a continuous scan's surface registration found too few contacts to fit (failed).
enum class ScanEnd { kComplete, kInterrupted, kDeviceFailure, kSafetyAbort, kNoSurface };
const char* to_string(ScanEnd end);

struct ScanResult {
  ScanEnd end = ScanEnd::kComplete;
  int probed_this_run = 0;
  int total_samples = 0;
  double physical_duration_s = 0.0;           // session clock time of this run
  double registration_s = 0.0;                // continuous: of it, the surface registration
  std::optional<devices::DeviceError> error;  // for kDeviceFailure
  std::string failure;                        // for kNoSurface: why
  // The retract after the run ended short failed as well: the tip may still be on the sample.
  std::optional<devices::DeviceError> retract_error;
};

class SessionStrategy;

class SessionCore final {
 public:
  using ProgressCallback = std::function<void(const ScanProgress&)>;
  // Called with every event the session logs, after it is stored.
  using EventCallback =
      std::function<void(storage::EventLevel level, const std::string& kind, const std::string& message)>;

  SessionCore(const ScanConfig& config, rig::Rig rig, storage::Repository& repository, std::int64_t scan_id,
              std::unique_ptr<SessionStrategy> strategy);
  ~SessionCore();
  SessionCore(const SessionCore&) = delete;
  SessionCore& operator=(const SessionCore&) = delete;

  // Sets the probing configuration on the robot and runs the strategy on `start` until it ends:
  // all done, `stop` set, a device failure, the safety policy's abort; sets the scan's status
  // accordingly. Storage errors propagate (StorageError), the tip out of the sample first.
  ScanResult run(ScanStart& start, const std::atomic<bool>& stop, const ProgressCallback& on_progress = {});

  // While `pause` is set, the session finishes the probe or line in progress, takes the tip out
  // of the sample and holds on the rig clock (logging "pause" and "resume"); a stop request ends
  // the hold. Must outlive the session.
  void set_pause_request(const std::atomic<bool>* pause) { pause_ = pause; }
  void set_event_listener(EventCallback listener) { on_event_ = std::move(listener); }

 private:
  // Stores the event, then tells the listener.
  void log(storage::EventLevel level, const std::string& kind, const std::string& message);
  bool pause_requested() const { return pause_ != nullptr && pause_->load(); }

  const ScanConfig& config_;
  rig::Rig rig_;
  storage::Repository& repository_;
  std::int64_t scan_id_;
  const std::atomic<bool>* pause_ = nullptr;
  EventCallback on_event_;
  std::unique_ptr<SessionStrategy> strategy_;
};

// The session of scan `scan_id` with the config's strategy (the sequence it probes, or the lines
// it slides, come from the ScanStart its run is handed).
std::unique_ptr<SessionCore> make_session(const ScanConfig& config, rig::Rig rig,
                                          storage::Repository& repository, std::int64_t scan_id);

}  // namespace palp::scan
