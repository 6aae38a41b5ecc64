#pragma once
// The scan configuration: one TOML file describing the devices, the robot, the geometry,
// the region to scan, the probe cycle and the session. Parsing is strict: an unknown key,
// a missing required key, a wrong type, an out-of-range value or a region outside the
// stage's travel throws palp::core::ConfigError(full dotted key, reason), and the CLI
// exits 2 without writing anything. The original text is kept (stored with the scan).
//
// Conventions: stage coordinates are GRBL MPos in the stage frame S (mm). Stage +Z presses
// the sample into the robot's tip (the simulator's convention): contact search moves +Z,
// retracting moves -Z. "The world" below is the [simulator] table (its defaults when the
// table is absent); it supplies defaults only when the devices are the simulator
// ("sim") or a [simulator] table is given (e.g. simulated servers over TCP).
//
// The keys of every table (name, type, unit, range, default, doc) are listed once
// (scan_config_keys.hpp; every table: scan_config_key_tables()), printed in
// docs/configuration-reference.md; the structs below take their defaults from them. The rig's
// tables ([devices], [stage], [loadcells], [robot], [geometry], [simulator]) are the rig's
// (palp/mapping/rig/rig_config.hpp); a ScanConfig is a rig::RigConfig and the scan's own tables.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <vector>

#include "palp/config/key_list.hpp"
#include "palp/core/contact_fit.hpp"
#include "palp/core/indentation.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/core/sample_registration.hpp"
#include "palp/core/types.hpp"
#include "palp/devices/motion_limits.hpp"
#include "palp/mapping/adaptive/adaptive_planner.hpp"
#include "palp/mapping/rig/rig_config.hpp"
#include "palp/mapping/scan/scan_config_keys.hpp"

namespace palp::scan {

using rig::Array2;
using rig::Array3;

// The most grid points (nx * ny) a region may have: 2000 x 2000, about two months of probing
// at the paper's 1.4 s a point, and a plan of about 100 MB. A larger region is refused
// (region.size_mm) before anything is planned or written.
inline constexpr long long kMaxGridPoints = 4'000'000;

// The rig's tables, read by the rig room (rig_config.hpp).
using rig::DevicesConfig;
using rig::GeometryConfig;
using rig::LoadCellCalibration;
using rig::RobotSetup;
using rig::StageLimits;

struct RegionConfig {
  rig::Array2 origin_mm{0.0, 0.0};
  rig::Array2 size_mm{0.0, 0.0};
  double step_mm = keys::kStepMm.fallback;
  double safe_z_mm = 0.0;

  int nx() const;  // grid points along x: floor(size / step) + 1 (with a tolerance for rounding)
  int ny() const;
};

enum class SafetyPolicy { kSkip, kAbort };
enum class TarePolicy { kEveryPoint, kEveryRow, kOnce, kNever };
enum class Strategy { kRaster, kAdaptive, kContinuous };
// How a probe measures (probe_cycle.hpp): a fitted force-indentation curve, or the reading at
// depth_mm past the threshold crossing (the definition of scans stored before curves).
enum class ProbeMethod { kCurve, kThreshold };

const char* to_string(SafetyPolicy policy);
const char* to_string(TarePolicy policy);
const char* to_string(Strategy strategy);
const char* to_string(ProbeMethod method);

// A curve's force at depth_mm is read off its readings within this of that depth: at 120 mm/min
// and 80 Hz a reading every 0.025 mm, so about 4 readings each side.
inline constexpr double kReadOffHalfWindowMm = 0.05;

struct ProbeConfig {
  double clearance_mm = keys::kClearanceMm.fallback;
  double approach_feed_mm_per_min = keys::kApproachFeed.fallback;
  double approach_step_mm = keys::kApproachStep.fallback;
  double search_range_mm = keys::kSearchRange.fallback;
  double contact_threshold_g = keys::kContactThreshold.fallback;
  double depth_mm = keys::kDepthMm.fallback;
  double settle_s = keys::kSettleS.fallback;
  int readings = keys::kProbeReadings.fallback_int();
  double safety_force_limit_g = keys::kSafetyLimit.fallback;
  SafetyPolicy on_safety_limit = SafetyPolicy::kSkip;  // keys::kOnSafetyLimit ("skip")
  // A jog from the console's rig panel stops when the sensed force passes this: lower than
  // the scan's safety limit by default, since the operator drives the stage by hand (when the
  // file does not set it: 100 g, or half the safety limit when that is lower).
  double jog_force_limit_g = keys::kJogLimit.fallback;
  ProbeMethod method = ProbeMethod::kCurve;  // keys::kProbeMethod ("curve")
  // The force-indentation curve (probe_cycle.hpp): one stroke at this constant feed while the
  // load cells stream, from curve_lead_mm above the expected contact to depth_mm past it.
  double curve_feed_mm_per_min = keys::kCurveFeed.fallback;
  double curve_lead_mm = keys::kCurveLead.fallback;
  // The stroke slows, not below curve_min_feed_mm_per_min, until a fitted contact's stated
  // uncertainty is about curve_contact_sigma_mm (stroke_feed.hpp); 0: always curve_feed.
  double curve_contact_sigma_mm = keys::kCurveContactSigma.fallback;
  double curve_min_feed_mm_per_min = keys::kCurveMinFeed.fallback;
};

// [sample]: what the modulus fit needs to know of the sample (core/indentation.hpp).
struct SampleConfig {
  // The layer over a rigid substrate (its thickness at the probed points); absent: a
  // half-space, no thin-layer correction.
  std::optional<double> thickness_mm;
  double poisson_ratio = keys::kPoissonRatio.fallback;
  bool bonded = true;  // keys::kBonded
};

struct TareConfig {
  TarePolicy policy = TarePolicy::kEveryRow;  // keys::kTarePolicy ("every_row")
  int readings = keys::kTareReadings.fallback_int();
};

struct SessionConfig {
  std::string rig;  // keys::kScanRig; the host name when the config names none
  std::string operator_name;
  std::string sample_name;
  std::string notes;
  Strategy strategy = Strategy::kRaster;  // keys::kStrategy ("raster")
  // A feed hold longer than this ends the scan (interrupted, resumable) once it is released.
  double max_hold_s = keys::kMaxHoldS.fallback;
};

// [continuous]: the sliding-palpation strategy's options (read whatever the strategy, so that a
// bad value is refused before anything runs).
struct ContinuousConfig {
  double speed_mm_per_s = keys::kSpeed.fallback;
  double bin_mm = keys::kBinMm.fallback;
  double registration_step_mm = keys::kRegistrationStep.fallback;
  bool adaptive_registration = true;  // registration = "adaptive" (else "lattice")
  double registration_contact_sigma_mm = keys::kRegistrationContactSigma.fallback;
  double max_depth_error_mm = keys::kMaxDepthError.fallback;
  double tare_interval_s = keys::kTareInterval.fallback;
  int tare_readings = static_cast<int>(keys::kLineTareReadings.fallback);
};

// Which calibration record ([calibration] kinematics / loadcells) a scan runs with.
struct CalibrationChoice {
  enum class Mode { kNone, kLatest, kId };
  Mode mode = Mode::kNone;  // kNone: the [robot] / [loadcells] values as written
  std::int64_t id = 0;      // for kId
  bool selected() const { return mode != Mode::kNone; }
};

// [calibration]: rig (the name the records were stored under), kinematics and loadcells
// ("latest" or a record id). A choice and explicit values of the same calibration
// (robot.kappa / robot.theta_c_deg, loadcells.gain_g_per_count / loadcells.offset_counts)
// are refused as a conflict: the calibration is given in one place. The ids are filled in by
// apply_calibrations (calibration_choice.hpp) once the records are looked up.
//
// registration: the sample's registration record (`palpate register`). With one, the region
// is in sample coordinates (frame K, mm from the sample's origin): the grid is planned on the
// sample, each point is reached at the stage position the registration gives, and samples,
// maps and peaks are in sample coordinates. Its region is checked against the stage's travel
// once the record is applied.
struct CalibrationConfig {
  std::string rig{keys::kCalibrationRig.text_fallback()};
  CalibrationChoice kinematics;
  CalibrationChoice loadcells;
  CalibrationChoice registration;
  std::optional<std::int64_t> kinematics_id;  // the record applied, once resolved
  std::optional<std::int64_t> loadcells_id;
  std::optional<std::int64_t> registration_id;
  // The registration applied: sample coordinates -> stage position.
  std::optional<core::SampleRegistration> sample_frame;
  // The robot's configuration the registration was made with (the tip's place over the
  // stage depends on it): a scan must probe with it.
  std::optional<core::Configuration> registration_psi;
};

// The stage position (mm) at which the scan probes its point (x_mm, y_mm): through the
// registration when there is one, else the point itself.
rig::Array2 stage_xy_mm(const CalibrationConfig& calibration, double x_mm, double y_mm);
// Its inverse: the scan's coordinates (the sample's with a registration) of a stage position.
rig::Array2 scan_xy_mm(const CalibrationConfig& calibration, double stage_x_mm, double stage_y_mm);

// With a registration: throws core::ConfigError(region.size_mm) when a grid corner of the
// sample's region lies outside the stage's travel. (Without one, parsing checked it.)
void check_region_in_travel(const RegionConfig& region, const rig::StageLimits& stage,
                            const CalibrationConfig& calibration);

// The rig's tables (devices, stage, loadcells, robot, geometry, the simulator behind an
// opaque pointer) and the scan's own, every one read once.
struct ScanConfig : rig::RigConfig {
  std::string text;    // the file's exact text
  std::string source;  // file path or a label, for messages
  RegionConfig region;
  ProbeConfig probe;
  TareConfig tare;
  SessionConfig scan;
  CalibrationConfig calibration;
  adaptive::AdaptivePlannerOptions adaptive;  // [adaptive], read at load (the defaults when absent)
  ContinuousConfig continuous;
  SampleConfig sample;

  // The indentation model of the probed sample: [sample] with [robot].tip_radius_mm.
  core::IndentedSample indented_sample() const;
  // How a probe's force-indentation curve is fitted and refused: the rise of
  // probe.contact_threshold_g, and a contact more uncertain than a fifth of probe.depth_mm.
  core::ContactFitOptions curve_fit_options() const;
};

// Throws core::ConfigError. Syntax errors: key "<source>:<line>:<column>".
ScanConfig parse_scan_config(std::string text, std::string source = "<config>");
// Reads the file and parses it; an unreadable file throws ConfigError(path, reason).
ScanConfig load_scan_config(const std::filesystem::path& path);

// The key lists of every table a scan configuration may hold, the file's root first (the
// rig's tables, the simulator's and the scan's, [adaptive] included).
std::vector<const config::KeyTable*> scan_config_key_tables();

}  // namespace palp::scan
