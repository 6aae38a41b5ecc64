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
// The region is in stage coordinates (MPos); a scan registered to sample coordinates is not
// supported here yet (throws std::invalid_argument).

#include <atomic>
#include <vector>

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/mapping/field/reading_bins.hpp"
#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/scan/probe_cycle.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/sliding_segment.hpp"
#include "palp/mapping/scan/surface_registration.hpp"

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

// Noise gain of the point-contact-with-friction prior for contact normal n_n_B and sliding
// direction n_t_B: the root-sum-square change of the sensed (normal, friction) per unit (1 N)
// change of each backbone's force. Lower is better; very large where the two are not told apart.
double sliding_noise_gain(const core::RobotParameters& params, const core::Configuration& psi,
                          const core::Vector3& n_n_B, const core::Vector3& n_t_B);

// The stage axis (x or y) whose sliding direction has the lower sliding_noise_gain.
RowAxis best_row_axis(const core::RobotParameters& params, const core::Configuration& psi,
                      const core::Matrix3& R_BS, const core::Vector3& normal_S);

struct ContinuousLine {
  int index = 0;  // grid column (rows along y) or row (rows along x)
  std::vector<SlidingReading> readings;
  int segments = 0;
  bool over_limit = false;  // a segment tripped the force limit (the rest of the line skipped)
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

// Runs the procedure. `psi` is held (already set) while sliding. Device failures come back as
// the error, the tip lifted clear first where the stage still answers.
devices::Expected<ContinuousResult> run_continuous(const ScanConfig& config, Rig rig,
                                                   const core::Configuration& psi,
                                                   const ContinuousOptions& options,
                                                   const std::atomic<bool>* stop);

// The readings on the scan's grid: stiffness = normal force / probe depth (N/mm), and the
// friction ratio (friction / normal, an estimate of mu) where the normal force is positive.
struct ContinuousBins {
  ReadingBins stiffness;
  ReadingBins friction_ratio;
};
ContinuousBins bin_continuous(const ContinuousResult& result, const FieldGeometry& grid, double bin_mm,
                              double depth_mm);

}  // namespace palp::mapping
