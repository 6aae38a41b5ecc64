#pragma once
// A scan session: probes the points of a ProbeSequence one by one with a ProbeCycle,
// commits each sample before the next probe starts, logs events, and ends with the scan
// marked complete, interrupted (operator stop, device failure) or failed (safety abort).
// Resuming replays the stored samples into the sequence first, so the completed points
// are skipped and an adaptive strategy sees what it saw before.
//
// Feed holds (hold_watch.hpp): the events log (kind "hold") and the progress callback
// (ScanProgress::paused) say "paused (feed hold)" when one begins and "resumed" when it
// ends; a probe whose indentation or readings a hold interrupted is measured again
// (probe_cycle.hpp); a hold longer than scan.max_hold_s ends the scan, interrupted, once
// released. A stop during a hold gives the held move up (positioner.hpp) and retracts.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "palp/devices/device_error.hpp"
#include "palp/mapping/scan/probe_cycle.hpp"
#include "palp/mapping/scan/probe_sequence.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/repository.hpp"

namespace palp::mapping {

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
  std::optional<devices::DeviceError> error;  // for kDeviceFailure
  std::string failure;                        // for kNoSurface: why
  // The retract after the run ended short failed as well: the tip may still be on the sample.
  std::optional<devices::DeviceError> retract_error;
};

class ScanSession {
 public:
  using ProgressCallback = std::function<void(const ScanProgress&)>;
  // Called with every event the session logs, after it is stored.
  using EventCallback =
      std::function<void(storage::EventLevel level, const std::string& kind, const std::string& message)>;

  ScanSession(const ScanConfig& config, Rig rig, storage::Repository& repository, std::int64_t scan_id);

  // Sets psi on the robot, replays stored samples into `sequence`, probes until the
  // sequence ends, `stop` becomes true, a device fails, or the safety policy aborts.
  // Sets the scan's status accordingly. Storage errors propagate (StorageError).
  ScanResult run(ProbeSequence& sequence, const core::Configuration& psi, const std::atomic<bool>& stop,
                 const ProgressCallback& on_progress = {});

  // While `pause` is set, the session finishes the probe in progress, retracts and holds
  // between points (logging "pause" and "resume"); a stop request ends the hold. Must outlive
  // the session.
  void set_pause_request(const std::atomic<bool>* pause) { pause_ = pause; }
  void set_event_listener(EventCallback listener) { on_event_ = std::move(listener); }

 private:
  void log(storage::EventLevel level, const std::string& kind, const std::string& message);
  // Retracts and waits while the pause request is set; a failed retraction is the error.
  devices::Status hold_while_paused(const std::atomic<bool>& stop, ProbeCycle& cycle);

  const ScanConfig& config_;
  Rig rig_;
  storage::Repository& repository_;
  std::int64_t scan_id_;
  const std::atomic<bool>* pause_ = nullptr;
  EventCallback on_event_;
};

// The stage position (mm) of grid point (ix, iy) of the region.
std::pair<double, double> grid_point_mm(const RegionConfig& region, int ix, int iy);

}  // namespace palp::mapping
