#pragma once
// Continuous (sliding) palpation of a scan's region: the procedure the "continuous" strategy
// runs on the rig, as the session core's strategy (line_strategy in src/: the registration and
// the baseline its preparation, each line a unit of work).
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
// Resuming: the stored registration contacts are not searched again (a complete lattice is
// refitted, a partial one searched on from the first point without a contact), and the lines
// already stored are not slid again; a line cut short by a stop is never stored, so a resumed
// scan slides exactly the lines it has not stored.

#include <vector>

#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/scan/plan/continuous_plan.hpp"
#include "palp/mapping/scan/probe/sliding_segment.hpp"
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

// The stored form of a line's readings: places in the scan's coordinates (through the
// registration, if any) beside the stage's, grams for the load cells, sample_flags::kFeedHold on
// those read while the stage stood in a feed hold.
std::vector<storage::ReadingRecord> reading_records(const ContinuousLine& line,
                                                    const CalibrationConfig& calibration);

}  // namespace palp::scan
