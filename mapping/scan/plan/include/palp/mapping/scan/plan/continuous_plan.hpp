#pragma once
// The plan of a continuous (sliding) scan, known before anything runs: its options from the
// config's [continuous] table, the axis its lines run along (the one the sensor resolves the
// sliding friction best on), the lines themselves, and the rig time they take (`palpate plan`).

#include <vector>

#include "palp/core/types.hpp"
#include "palp/mapping/field/reading_bins.hpp"
#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/scan/probe/sliding_segment.hpp"
#include "palp/mapping/scan/probe/surface_registration.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {

// How far above the fitted surface the baseline between two lines is taken: 6 times the scatter
// of the softest silicone's fitted contacts (0.05 mm on 30 kPa), so the tip is surely free of the
// sample, yet a climb of only 0.8 mm from the probe depth and back.
inline constexpr double kHoverGapMm = 0.3;

struct ContinuousOptions {
  double speed_mm_per_s = 38.0;  // sliding speed along the lines
  double bin_mm = 0.5;           // along-line bin of the map (ReadingBins)
  SurfaceRegistrationOptions registration;
  field::RowSegmentOptions segments;
  SlidingOptions sliding;  // safety_force_limit_N is taken from probe.safety_force_limit_g
  // The first line to end this long (s) after the last baseline lifts just clear for a new one.
  double tare_interval_s = 30.0;
  int tare_readings = 64;  // averaged for each of those baselines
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
field::RowAxis best_row_axis(const core::RobotParameters& params, const core::Configuration& psi,
                             const core::Matrix3& R_BS, const core::Vector3& normal_S,
                             const core::Vector3& x_axis_S = core::Vector3::UnitX(),
                             const core::Vector3& y_axis_S = core::Vector3::UnitY());

// One line of the grid along the row axis, in the serpentine direction; ends in the region's
// coordinates (the sample's with a registration) and on the stage.
struct PlannedLine {
  int index = 0;
  Array2 from{}, to{};            // region coordinates, mm
  Array2 from_S_mm{}, to_S_mm{};  // stage, mm
};

// The grid's lines along `axis`, serpentine, their ends through the registration if any.
std::vector<PlannedLine> planned_lines(const RegionConfig& region, const CalibrationConfig& calibration,
                                       field::RowAxis axis);

// The direction in S of the region's axis (dx, dy) (unit): the stage's own without a registration.
core::Vector3 region_axis_S(const CalibrationConfig& calibration, double dx, double dy);

// The rig time of the procedure before it runs (`palpate plan`), from the stage's rates and
// accelerations: the registration's lattice (an adaptive registration's coarse one, as on a flat
// sample; a lateral move, a contact search from the clearance and the lift at each point), the
// tare, and the lines (each a trapezoidal move at
// the sliding speed, the step to the next line in contact). The lines' axis is the one
// best_row_axis picks for the config's contact normal (a flat sample); a tilted or curved
// sample adds segments and registration searches the estimate does not see.
struct ContinuousEstimate {
  int lattice_points = 0;
  int lines = 0;
  field::RowAxis axis = field::RowAxis::kX;
  double registration_s = 0.0;
  double sliding_s = 0.0;       // along the lines
  double line_changes_s = 0.0;  // from each line's end to the next one's start
  double tare_s = 0.0;
  double total_s = 0.0;
};
ContinuousEstimate estimate_continuous(const ScanConfig& config, const core::Configuration& psi);

}  // namespace palp::scan
