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
#include "palp/mapping/field/reading_bins.hpp"
#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/scan/probe_cycle.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/sliding_segment.hpp"
#include "palp/mapping/scan/surface_registration.hpp"
#include "palp/storage/records.hpp"

namespace palp::mapping {

struct ContinuousOptions {
  double speed_mm_per_s = 15.0;  // sliding speed along the lines
  double bin_mm = 0.5;           // along-line bin of the map (ReadingBins)
  SurfaceRegistrationOptions registration;
  RowSegmentOptions segments;
  SlidingOptions sliding;  // safety_force_limit_N is taken from probe.safety_force_limit_g
  // Throws std::invalid_argument naming the key (continuous.speed_mm_per_s, continuous.bin_mm).
  void validate() const;
};

// The options of the config's [continuous] table.
ContinuousOptions continuous_options(const ScanConfig& config);

// Noise gain of the point-contact-with-friction prior for contact normal n_n_B and sliding
// direction n_t_B: the root-sum-square change of the sensed (normal, friction) per unit (1 N)
// change of each backbone's force. Lower is better; very large where the two are not told apart.
double sliding_noise_gain(const core::RobotParameters& params, const core::Configuration& psi,
                          const core::Vector3& n_n_B, const core::Vector3& n_t_B);

// The region axis (x or y) whose sliding direction has the lower sliding_noise_gain; the axes'
// directions in S are the stage's unless given (a registered sample's, rotated on the stage).
RowAxis best_row_axis(const core::RobotParameters& params, const core::Configuration& psi,
                      const core::Matrix3& R_BS, const core::Vector3& normal_S,
                      const core::Vector3& x_axis_S = core::Vector3::UnitX(),
                      const core::Vector3& y_axis_S = core::Vector3::UnitY());

struct ContinuousLine {
  int index = 0;  // grid column (rows along y) or row (rows along x)
  RowAxis axis = RowAxis::kX;
  std::vector<SlidingReading> readings;
  int segments = 0;
  bool over_limit = false;  // a segment tripped the force limit (the rest of the line skipped)
  bool stopped = false;     // the stop request cut it short (slid again on resume)
  double started_s = 0.0;   // rig clock when the tip set off along it, s
  double finished_s = 0.0;  // and when it ended
};

struct ContinuousResult {
  SurfaceRegistration surface;
  RowAxis axis = RowAxis::kX;
  std::vector<ContinuousLine> lines;
  double registration_s = 0.0;  // rig time of the registration
  double duration_s = 0.0;      // rig time of the whole procedure
  bool stopped = false;         // the stop request ended it (tip lifted clear)
  bool aborted = false;         // force limit with probe.on_safety_limit = "abort"
  [[nodiscard]] std::size_t readings() const;
};

// The rig time of the procedure before it runs (`palpate plan`), from the stage's rates and
// accelerations: the registration's lattice (a lateral move, a contact search from the
// clearance and the lift at each point), the tare, and the lines (each a trapezoidal move at
// the sliding speed, the step to the next line in contact). The lines' axis is the one
// best_row_axis picks for the config's contact normal (a flat sample); a tilted or curved
// sample adds segments and registration searches the estimate does not see.
struct ContinuousEstimate {
  int lattice_points = 0;
  int lines = 0;
  RowAxis axis = RowAxis::kX;
  double registration_s = 0.0;
  double sliding_s = 0.0;       // along the lines
  double line_changes_s = 0.0;  // from each line's end to the next one's start
  double tare_s = 0.0;
  double total_s = 0.0;
};
ContinuousEstimate estimate_continuous(const ScanConfig& config, const core::Configuration& psi);

// What a resumed scan already has.
struct ContinuousResume {
  // The registration's contacts stored so far, the lattice's first points in its order: all of
  // them (refitted, nothing searched), some (the search goes on after them) or none.
  std::vector<LatticeContact> contacts;
  std::optional<RowAxis> axis;  // set: the axis its stored lines run along
  std::set<int> done_lines;     // lines stored: not slid again
};

// Told as the procedure goes; an exception from a hook (a storage failure) ends it, the tip
// lifted clear first, and reaches the caller.
struct ContinuousHooks {
  // Each lattice point as its contact search ends, before the next one starts (to be stored).
  ContactFound on_contact;
  // A registration whose lattice this run completed (not one refitted whole from storage),
  // before the first line.
  std::function<void(const SurfaceRegistration&, RowAxis)> on_registered;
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
    const ScanConfig& config, Rig rig, const core::Configuration& psi, const ContinuousOptions& options,
    const std::atomic<bool>* stop, const ContinuousResume& resume = {}, const ContinuousHooks& hooks = {});

// The stored form of a line's readings: places in the scan's coordinates (through the
// registration, if any) beside the stage's, grams for the load cells, sample_flags::kFeedHold on
// those read while the stage stood in a feed hold.
std::vector<storage::ReadingRecord> reading_records(const ContinuousLine& line,
                                                    const CalibrationConfig& calibration);

// The readings on the scan's grid: stiffness = normal force / probe depth (N/mm), and the
// friction ratio (friction / normal, an estimate of mu) where the normal force is positive.
// Flagged readings (a feed hold) are left out.
struct ContinuousBins {
  ReadingBins stiffness;
  ReadingBins friction_ratio;
};
ContinuousBins bin_readings(std::span<const storage::ReadingRecord> readings, const FieldGeometry& grid,
                            double bin_mm, double depth_mm, RowAxis axis);
ContinuousBins bin_continuous(const ContinuousResult& result, const FieldGeometry& grid, double bin_mm,
                              double depth_mm, const CalibrationConfig& calibration = {});

}  // namespace palp::mapping
