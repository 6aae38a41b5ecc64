#pragma once
// Continuous (sliding) palpation of a scan's region: the procedure the "continuous" strategy
// runs on the rig.
//
//   1. surface registration: contact searches on a coarse lattice and the fitted surface
//      (surface_registration.hpp);
//   2. the baseline tau out of contact at the probing configuration (as a discrete probe's tare);
//   3. the grid's lines along the row axis, serpentine, each one sliding move at the fitted
//      surface plus the probe depth, split where the surface bends (row_segments.hpp), the load
//      cells streaming throughout (sliding_segment.hpp); from one line to the next the tip stays
//      in contact (a step of one grid pitch), so a line change costs a short move, not a lift;
//   4. a segment that trips the force limit is halted at once, the tip lifted clear and put
//      down again at the next line's start (skip) or the scan ended (abort).
//
// Row axis: the friction prior, Eq. (21), needs the friction's direction to load the backbones
// differently from the normal force. Sliding along the base's bending plane puts the friction
// along the chord from base to tip, which the load cells hardly see (Eq. (30)), so the rows run
// along the stage axis whose sliding direction the sensor resolves best (best_row_axis).
//
// With a registration (calibration.registration) the region, its lines and the readings' places
// are in sample coordinates: a line's ends are taken to the stage through the registration (a
// straight line on the sample is one on the stage), the row axis is the sample's, and each
// reading's stage position is taken back to the sample.
//
// Resuming (ContinuousResume): the stored registration contacts are not searched again (a
// complete lattice is refitted, a partial one searched on from the first point without a
// contact), and the lines already stored are not slid again; a line cut short by a stop is never handed out
// (ContinuousHooks::on_line), so a resumed scan slides exactly the lines it has not stored.

#include <atomic>
#include <functional>
#include <optional>
#include <set>
#include <span>
#include <vector>

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/scan/maps/continuous_bins.hpp"
#include "palp/mapping/scan/plan/continuous_plan.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "palp/mapping/scan/probe/sliding_segment.hpp"
#include "palp/mapping/scan/probe/surface_registration.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"

namespace palp::scan {

struct ContinuousLine {
  int index = 0;  // grid column (rows along y) or row (rows along x)
  field::RowAxis axis = field::RowAxis::kX;
  std::vector<SlidingReading> readings;
  int segments = 0;
  bool over_limit = false;  // a segment tripped the force limit (the rest of the line skipped)
  bool stopped = false;     // the stop request cut it short (slid again on resume)
  double started_s = 0.0;   // rig clock when the tip set off along it, s
  double finished_s = 0.0;  // and when it ended
};

struct ContinuousResult {
  SurfaceRegistration surface;
  field::RowAxis axis = field::RowAxis::kX;
  std::vector<ContinuousLine> lines;
  double registration_s = 0.0;  // rig time of the registration
  double duration_s = 0.0;      // rig time of the whole procedure
  bool stopped = false;         // the stop request ended it (tip lifted clear)
  bool aborted = false;         // force limit with probe.on_safety_limit = "abort"
  [[nodiscard]] std::size_t readings() const;
};

// What a resumed scan already has.
struct ContinuousResume {
  // The registration's contacts stored so far, the lattice's first points in its order: all of
  // them (refitted, nothing searched), some (the search goes on after them) or none.
  std::vector<LatticeContact> contacts;
  std::optional<field::RowAxis> axis;  // set: the axis its stored lines run along
  std::set<int> done_lines;            // lines stored: not slid again
};

// Told as the procedure goes; an exception from a hook (a storage failure) ends it, the tip
// lifted clear first, and reaches the caller.
struct ContinuousHooks {
  // Each lattice point as its contact search ends, before the next one starts (to be stored).
  ContactFound on_contact;
  // A registration whose lattice this run completed (not one refitted whole from storage),
  // before the first line.
  std::function<void(const SurfaceRegistration&, field::RowAxis)> on_registered;
  // A line that ended: slid to its end, or cut by the force limit. Not one the stop cut short.
  std::function<void(const ContinuousLine&)> on_line;
  // Set (by a HoldWatch) once a feed hold lasted too long: the procedure stops as on `stop`.
  const std::atomic<bool>* hold_stop = nullptr;
  // The operator's pause: seen between lines, where the tip is lifted clear and held until the
  // pause is cleared or a stop comes; told (true, then false when it goes on).
  const std::atomic<bool>* pause = nullptr;
  std::function<void(bool paused)> on_pause;
  // After a device failure, the lift that should have taken the tip out of the sample failed
  // too: told with its error (the tip may still be on the sample).
  std::function<void(const devices::DeviceError&)> on_lift_failed;
};

// Runs the procedure. `psi` is held (already set) while sliding. Device failures come back as
// the error, the tip lifted clear first where the stage still answers (else
// hooks.on_lift_failed is told).
devices::Expected<ContinuousResult> run_continuous(
    const ScanConfig& config, rig::Rig rig, const core::Configuration& psi, const ContinuousOptions& options,
    const std::atomic<bool>* stop, const ContinuousResume& resume = {}, const ContinuousHooks& hooks = {});

// The stored form of a line's readings: places in the scan's coordinates (through the
// registration, if any) beside the stage's, grams for the load cells, sample_flags::kFeedHold on
// those read while the stage stood in a feed hold.
std::vector<storage::ReadingRecord> reading_records(const ContinuousLine& line,
                                                    const CalibrationConfig& calibration);

ContinuousBins bin_continuous(const ContinuousResult& result, const field::FieldGeometry& grid, double bin_mm,
                              double depth_mm, const CalibrationConfig& calibration = {});

}  // namespace palp::scan
