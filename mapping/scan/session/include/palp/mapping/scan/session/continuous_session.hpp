#pragma once
// A continuous (sliding) scan's session: runs the procedure of continuous_scan.hpp with its
// results going into the database as they come, and ends with the scan marked complete,
// interrupted (operator stop, device failure, a feed hold longer than scan.max_hold_s) or
// failed (the force limit with probe.on_safety_limit = "abort", no surface to register).
//
// What is stored, and when (a kill -9 loses at most the contact search or the line in progress):
//   - each of the registration's lattice contacts as its search ends, committed before the
//     next search starts, and once the lattice is complete a "registration" event giving the
//     fit and its residual (and a warning for each point that found no contact, left out of
//     the fit);
//   - each line with all its readings in one transaction as the line ends (storage::LineRecord,
//     storage::ReadingRecord), flagged safety_limit when it tripped the force limit (the rest
//     of it skipped) and feed_hold when readings were taken during a hold (those are left out
//     of the map).
// Resuming searches only the lattice points without a stored contact (none when the lattice is
// complete), fits the surface once the lattice is, and slides only the lines not stored, along
// the same axis.

#include <atomic>
#include <cstdint>
#include <string>

#include "palp/mapping/field/reading_bins.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

class ContinuousSession final : public SessionCore {
 public:
  ContinuousSession(const ScanConfig& config, rig::Rig rig, storage::Repository& repository,
                    std::int64_t scan_id);

  // Sets psi on the robot and runs until every line is stored, `stop` becomes true, a device
  // fails or the safety policy aborts; sets the scan's status accordingly. ScanResult counts
  // lines (probed_this_run: slid this run; total_samples: readings stored). Storage errors
  // propagate (StorageError), the tip lifted clear first. Too few registration contacts to fit
  // a surface end it kNoSurface, the scan failed.
  ScanResult run(const core::Configuration& psi, const std::atomic<bool>& stop,
                 const ProgressCallback& on_progress = {});

  // The strategy's run on a prepared start (its probing configuration; the lines are planned
  // once the surface is registered).
  ScanResult run(ScanStart& start, const std::atomic<bool>& stop,
                 const ProgressCallback& on_progress) override;
};

// The lines a continuous scan of `config` slides (one per grid column for lines along y, one per
// grid row for lines along x): for progress before the axis is known, the larger count.
int continuous_line_count(const RegionConfig& region, field::RowAxis axis);

}  // namespace palp::scan
