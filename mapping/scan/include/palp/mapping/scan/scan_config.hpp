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
// | key                                  | default                 | unit      | meaning |
// |--------------------------------------|-------------------------|-----------|---------|
// | devices.stage                        | "sim"                   | URI       | XYZ stage: `serial:///dev/ttyUSB0?baud=115200`, `tcp://host:port` or `sim` |
// | devices.actuators                    | "sim"                   | URI       | the robot's actuation unit (GRBL, X/Y/Z = backbones 1-3) |
// | devices.loadcells                    | "sim"                   | URI       | the three-channel load-cell board |
// | simulator.*                          | see sim/world_config.hpp|           | the simulated world (phantom, true robot, stage, noise) |
// | stage.min_mm / stage.max_mm          | world's stage / required| mm        | travel of X, Y, Z (MPos), [-100000, 100000]; not allowed with a `sim` stage (set simulator.stage) |
// | stage.max_rate_mm_per_min            | world's / [500]*3       | mm/min    | GRBL $110-$112, [1, 100000] |
// | stage.acceleration_mm_per_s2         | world's / [10]*3        | mm/s^2    | GRBL $120-$122, [1, 100000] |
// | loadcells.rate_hz                    | world's / 80            | Hz        | readings per second, [1, 1000] |
// | loadcells.latency_ms                 | world's / 20            | ms        | how long after the force a reading arrives (HX711 at 80 Hz: about 20), [0, 1000]; readings younger than it are not averaged, sliding readings are placed back by it |
// | loadcells.gain_g_per_count           | world's / required      | g/count   | grams = (counts - offset) * gain, != 0 |
// | loadcells.offset_counts              | world's / required      | count     | |
// | robot.length_mm                      | 50                      | mm        | L, primary backbone (Table II), [1, 1000] |
// | robot.pitch_radius_mm                | 3                       | mm        | r, [0.1, 100] |
// | robot.division_angle_deg             | 120                     | deg       | beta |
// | robot.youngs_modulus_primary_gpa     | 62                      | GPa       | E_p, (0, 1200] |
// | robot.youngs_modulus_secondary_gpa   | 62                      | GPa       | E_s, (0, 1200] |
// | robot.outer_diameter_primary_mm      | 0.889                   | mm        | d_op, (0, 20] |
// | robot.inner_diameter_primary_mm      | 0.762                   | mm        | d_ip, (0, 20], < d_op |
// | robot.outer_diameter_secondary_mm    | 0.889                   | mm        | d_os, (0, 20] |
// | robot.inner_diameter_secondary_mm    | 0.762                   | mm        | d_is, (0, 20], < d_os |
// | robot.kappa                          | 1.0                     | -         | calibration, Eqs. (32)-(33) (paper's rig: 1.169), [0.5, 2] |
// | robot.theta_c_deg                    | 0                       | deg       | calibration theta_c (paper's rig: 15.21) |
// | robot.theta_l_min_deg                | 0                       | deg       | most bent theta_L accepted |
// | robot.configuration                  | "auto"                  | -         | "auto" (best sensing for the contact normal), or a table: |
// | robot.configuration.theta_deg        | (required in the table) | deg       | theta_L held while probing, [theta_l_min_deg, 180], not within 2 deg of 90 (straight: rank 1) |
// | robot.configuration.delta_deg        | (required in the table) | deg       | delta, [-360, 360] |
// | geometry.stage_rpy_deg               | world's mount / required| deg       | R_BS = Rz(yaw) Ry(pitch) Rx(roll): stage frame S in base frame B |
// | geometry.stage_origin_mm             | world's mount / required| mm        | p_BS_B: origin of S in B, [-100000, 100000] |
// | geometry.contact_normal              | R_BS [0, 0, 1]          | -         | unit contact normal in B (force of the tissue on the tip); normalised, not zero |
// | region.origin_mm                     | (required)              | mm        | [x, y] of grid point (0, 0): stage MPos, or sample coordinates with a registration (below) |
// | region.size_mm                       | (required)              | mm        | [width, height] in [0, 200000]; nx = floor(width / step) + 1; nx * ny <= 4,000,000 |
// | region.step_mm                       | 1.0                     | mm        | grid step, [0.05, 50] |
// | region.safe_z_mm                     | (required)              | mm        | stage Z known to be clear of the sample: first lateral moves and first search start here |
// | probe.clearance_mm                   | 2.0                     | mm        | lift below the last contact height for lateral moves, (0, 50], >= 0.001 (the stage's resolution) |
// | probe.approach_feed_mm_per_min       | 60                      | mm/min    | contact search and indentation feed, [1, stage Z max rate] |
// | probe.approach_step_mm               | 0.05                    | mm        | contact search step, (0, clearance_mm], >= 0.001 |
// | probe.search_range_mm                | 10                      | mm        | search beyond the start before flagging no_contact, (0, 100], >= 0.001 |
// | probe.contact_threshold_g            | 5                       | g         | sensed normal force that means contact, (0, 10000] |
// | probe.depth_mm                       | 0.5                     | mm        | indentation from contact, (0, 5], >= 0.001 |
// | probe.settle_s                       | 0.2                     | s         | wait after indenting, [0, 60] |
// | probe.readings                       | 8                       | -         | load-cell readings averaged, [1, 1000] |
// | probe.safety_force_limit_g           | 500                     | g         | any sensed force above it stops, retracts, flags, > contact_threshold_g, <= 10000 |
// | probe.on_safety_limit                | "skip"                  | -         | "skip" (flag the point, go on) or "abort" (end the scan as failed) |
// | probe.jog_force_limit_g              | min(100, safety / 2)    | g         | sensed force that stops a jog of the console's rig panel, (0, safety_force_limit_g] |
// | tare.policy                          | "every_row"             | -         | "every_point", "every_row", "once" or "never" |
// | tare.readings                        | 16                      | -         | readings averaged for a tare, [1, 1000] |
// | calibration.rig                      | "default"               | -         | the rig's name the calibration records were stored under |
// | calibration.kinematics               | (none)                  | -         | "latest" or a record id: kappa, theta_c from `palpate calibrate kinematics` |
// | calibration.loadcells                | (none)                  | -         | "latest" or a record id: gains, offsets from `palpate calibrate loadcells` |
// | calibration.registration             | (none)                  | -         | "latest" or a record id from `palpate register`: the region, the samples and the maps are in sample coordinates |
// | scan.operator                        | ""                      | -         | who runs the scan (no control characters) |
// | scan.sample                          | ""                      | -         | sample name (image title, listings; no control characters) |
// | scan.notes                           | ""                      | -         | free text (tabs and line breaks, no other control characters) |
// | scan.strategy                        | "raster"                | -         | "raster", "adaptive" or "continuous" (sliding palpation, continuous_scan.hpp) |
// | adaptive.*                           | (passed through)        |           | adaptive-sampling options, read by the adaptive strategy |
// | continuous.speed_mm_per_s            | 15                      | mm/s      | sliding speed along the lines, [1/60 (GRBL's 1 mm/min), 100], at most the stage's X/Y max rate (the default is capped at it) |
// | continuous.bin_mm                    | 0.5                     | mm        | along-line bin of the map: a grid point's value is the mean of the readings within half a bin, [0.001, region.step_mm] |
// | continuous.registration_step_mm      | 10                      | mm        | largest spacing of the surface registration's contact lattice, [0.5, 200]; a continuous scan's lattice over region.size_mm has at most 2,500 points |
// | continuous.max_depth_error_mm        | 0.05                    | mm        | lines are split into straight segments until the fitted surface departs from each by at most this, [0.001, 5] |
//
// "world's / X": from the simulated world when there is one, else X ("required": no default).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <toml++/toml.h>

#include "palp/core/robot_parameters.hpp"
#include "palp/core/sample_registration.hpp"
#include "palp/core/types.hpp"
#include "palp/devices/motion_limits.hpp"
#include "palp/devices/sim/world_config.hpp"

namespace palp::scan {

using Array2 = std::array<double, 2>;
using Array3 = std::array<double, 3>;

// The most grid points (nx * ny) a region may have: 2000 x 2000, about two months of probing
// at the paper's 1.4 s a point, and a plan of about 100 MB. A larger region is refused
// (region.size_mm) before anything is planned or written.
inline constexpr long long kMaxGridPoints = 4'000'000;
// No motion step or distance of the probe cycle (probe.approach_step_mm, depth_mm,
// clearance_mm, search_range_mm) may be below what the stage can move.
inline constexpr double kStageResolutionMm = devices::kGrblResolutionMm;
// The fastest slide of a continuous scan (continuous.speed_mm_per_s): the load cells' 80 Hz
// then give a reading every 1.25 mm, already more than a 1 mm grid step.
inline constexpr double kMaxSlidingSpeedMmPerS = 100.0;

struct DevicesConfig {
  std::string stage = "sim";
  std::string actuators = "sim";
  std::string loadcells = "sim";
  bool simulated = true;  // all three are the in-process simulator (mixing is refused)
  bool named = false;     // the file has a [devices] table (else the simulator by default)
  // stage.reset_on_connect: soft-reset the stage when connecting (aborts whatever it runs);
  // by default the driver learns its state with '?' and leaves it as it is.
  bool stage_reset_on_connect = false;
  bool all_simulated() const { return simulated; }
};

struct StageLimits {
  Array3 min_mm{0.0, 0.0, 0.0};
  Array3 max_mm{0.0, 0.0, 0.0};
  Array3 max_rate_mm_per_min{500.0, 500.0, 500.0};
  Array3 acceleration_mm_per_s2{10.0, 10.0, 10.0};
};

struct LoadCellCalibration {
  double rate_hz = 80.0;
  double latency_ms = 20.0;
  Array3 gain_g_per_count{1.0, 1.0, 1.0};
  Array3 offset_counts{0.0, 0.0, 0.0};
};

struct RobotSetup {
  core::RobotParameters parameters;                  // SI, validated
  std::optional<core::Configuration> configuration;  // empty: "auto"
};

struct GeometryConfig {
  Array3 stage_rpy_deg{0.0, 0.0, 0.0};
  Array3 stage_origin_mm{0.0, 0.0, 0.0};
  core::Vector3 contact_normal_B = core::Vector3::UnitZ();  // unit length

  core::Matrix3 R_BS() const;    // Rz(yaw) Ry(pitch) Rx(roll)
  core::Vector3 p_BS_B() const;  // metres
};

struct RegionConfig {
  Array2 origin_mm{0.0, 0.0};
  Array2 size_mm{0.0, 0.0};
  double step_mm = 1.0;
  double safe_z_mm = 0.0;

  int nx() const;  // grid points along x: floor(size / step) + 1 (with a tolerance for rounding)
  int ny() const;
};

enum class SafetyPolicy { kSkip, kAbort };
enum class TarePolicy { kEveryPoint, kEveryRow, kOnce, kNever };
enum class Strategy { kRaster, kAdaptive, kContinuous };

const char* to_string(SafetyPolicy policy);
const char* to_string(TarePolicy policy);
const char* to_string(Strategy strategy);

struct ProbeConfig {
  double clearance_mm = 2.0;
  double approach_feed_mm_per_min = 60.0;
  double approach_step_mm = 0.05;
  double search_range_mm = 10.0;
  double contact_threshold_g = 5.0;
  double depth_mm = 0.5;
  double settle_s = 0.2;
  int readings = 8;
  double safety_force_limit_g = 500.0;
  SafetyPolicy on_safety_limit = SafetyPolicy::kSkip;
  // A jog from the console's rig panel stops when the sensed force passes this: lower than
  // the scan's safety limit by default, since the operator drives the stage by hand.
  double jog_force_limit_g = 100.0;
};

// probe.jog_force_limit_g when the file does not set it: 100 g, or half the safety limit
// when that is lower.
inline constexpr double kDefaultJogForceLimitG = 100.0;

struct TareConfig {
  TarePolicy policy = TarePolicy::kEveryRow;
  int readings = 16;
};

// The longest scan.max_hold_s: a day.
inline constexpr double kMaxHoldLimitS = 86400.0;

struct SessionConfig {
  std::string operator_name;
  std::string sample_name;
  std::string notes;
  Strategy strategy = Strategy::kRaster;
  // A feed hold longer than this ends the scan (interrupted, resumable) once it is released.
  double max_hold_s = 300.0;
};

// [continuous]: the sliding-palpation strategy's options (read whatever the strategy, so that a
// bad value is refused before anything runs).
struct ContinuousConfig {
  double speed_mm_per_s = 15.0;
  double bin_mm = 0.5;
  double registration_step_mm = 10.0;
  double max_depth_error_mm = 0.05;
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
  std::string rig = "default";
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
Array2 stage_xy_mm(const CalibrationConfig& calibration, double x_mm, double y_mm);
// Its inverse: the scan's coordinates (the sample's with a registration) of a stage position.
Array2 scan_xy_mm(const CalibrationConfig& calibration, double stage_x_mm, double stage_y_mm);

// With a registration: throws core::ConfigError(region.size_mm) when a grid corner of the
// sample's region lies outside the stage's travel. (Without one, parsing checked it.)
void check_region_in_travel(const RegionConfig& region, const StageLimits& stage,
                            const CalibrationConfig& calibration);

struct ScanConfig {
  std::string text;    // the file's exact text
  std::string source;  // file path or a label, for messages
  DevicesConfig devices;
  // The simulated world, when the devices are simulated or a [simulator] table is given.
  std::optional<devices::sim::WorldConfig> world;
  std::optional<toml::table> simulator_table;  // the raw [simulator] table, if given
  StageLimits stage;
  LoadCellCalibration loadcells;
  RobotSetup robot;
  GeometryConfig geometry;
  RegionConfig region;
  ProbeConfig probe;
  TareConfig tare;
  SessionConfig scan;
  CalibrationConfig calibration;
  std::optional<toml::table> adaptive;  // the raw [adaptive] table, if given
  ContinuousConfig continuous;
};

// Throws core::ConfigError. Syntax errors: key "<source>:<line>:<column>".
ScanConfig parse_scan_config(std::string text, std::string source = "<config>");
// Reads the file and parses it; an unreadable file throws ConfigError(path, reason).
ScanConfig load_scan_config(const std::filesystem::path& path);

}  // namespace palp::scan
