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
#include "palp/mapping/scan/plan/probe_sequence.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

class ScanSession final : public SessionCore {
 public:
  ScanSession(const ScanConfig& config, rig::Rig rig, storage::Repository& repository, std::int64_t scan_id);

  // Sets psi on the robot, replays stored samples into `sequence`, probes until the
  // sequence ends, `stop` becomes true, a device fails, or the safety policy aborts.
  // Sets the scan's status accordingly. Storage errors propagate (StorageError).
  ScanResult run(ProbeSequence& sequence, const core::Configuration& psi, const std::atomic<bool>& stop,
                 const ProgressCallback& on_progress = {});

  // The strategy's run on a prepared start: its sequence and probing configuration.
  ScanResult run(ScanStart& start, const std::atomic<bool>& stop,
                 const ProgressCallback& on_progress) override;

 private:
  // Retracts and waits while the pause request is set; a failed retraction is the error.
  devices::Status hold_while_paused(const std::atomic<bool>& stop, ProbeCycle& cycle);
};

// The stage position (mm) of grid point (ix, iy) of the region.
std::pair<double, double> grid_point_mm(const RegionConfig& region, int ix, int iy);

}  // namespace palp::scan
