#pragma once
// Plain records stored in and read from the scan database. Units are in the field
// names (mm, g, N, N/mm, rad, s) as in the table columns. A measurement that does not
// exist (no contact, safety stop) is NaN in memory and NULL in the database.

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace palp::storage {

inline constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

enum class ScanStatus { kRunning, kComplete, kInterrupted, kFailed };
const char* to_string(ScanStatus status);                     // "running", "complete", ...
ScanStatus scan_status_from_string(const std::string& text);  // throws std::invalid_argument

// Bits of SampleRecord::flags. Stable values: they are stored in the database.
namespace sample_flags {
inline constexpr std::uint32_t kSafetyLimit = 1u << 0;   // force above the safety limit, retracted
inline constexpr std::uint32_t kNoContact = 1u << 1;     // surface not found within the search range
inline constexpr std::uint32_t kDeviceError = 1u << 2;   // a device failed during this point
inline constexpr std::uint32_t kHighResidual = 1u << 3;  // the wrench fit disagrees with the prior
inline constexpr std::uint32_t kSaturated = 1u << 4;     // a load cell reading at its range limit
inline constexpr std::uint32_t kFeedHold = 1u << 5;  // read while the stage stood in a feed hold, not sliding
// The force-indentation curve was too noisy for its contact point and modulus to mean anything
// (core/contact_fit.hpp): stored with its curve, but no number.
inline constexpr std::uint32_t kTooNoisy = 1u << 6;
inline constexpr std::uint32_t kAll = (1u << 7) - 1;
// Names in bit order, for summaries and exports ("safety_limit", "no_contact", ...).
inline constexpr std::array<const char*, 7> kNames = {
    "safety_limit", "no_contact", "device_error", "high_residual", "saturated", "feed_hold", "too_noisy"};
}  // namespace sample_flags

// What the caller supplies to start a scan.
struct NewScan {
  std::string rig;  // the rig that runs the scan ([scan] rig): several share one database
  std::string operator_name;
  std::string sample_name;
  std::string notes;
  std::string strategy = "raster";  // "raster" | "adaptive" | "continuous"
  std::string config_text;          // the full TOML text the scan ran with
  std::string software_version;
  std::int64_t planned_points = 0;  // grid points in the plan (for progress and listings)
  // The calibration records the scan runs with (calibration_repository.hpp), if any.
  std::optional<std::int64_t> kinematics_calibration_id;
  std::optional<std::int64_t> loadcells_calibration_id;
  // With a registration the scan's coordinates are the sample's (frame K), else the stage's.
  std::optional<std::int64_t> registration_calibration_id;
};

struct ScanRecord {
  std::int64_t id = 0;
  std::string uuid;         // random version-4 UUID, stable across copies of the file
  std::string started_at;   // UTC, ISO 8601 with milliseconds: 2026-12-12T05:21:33.123Z
  std::string finished_at;  // empty while running
  ScanStatus status = ScanStatus::kRunning;
  std::string rig;  // the rig that ran it; empty for scans stored before schema version 10
  std::string operator_name;
  std::string sample_name;
  std::string notes;
  std::string strategy;
  std::string config_text;
  std::string config_hash;  // config_hash(config_text), see hash.hpp
  std::string software_version;
  std::int64_t planned_points = 0;
  std::optional<std::int64_t> kinematics_calibration_id;
  std::optional<std::int64_t> loadcells_calibration_id;
  std::optional<std::int64_t> registration_calibration_id;  // set: x_mm, y_mm are the sample's
};

struct ScanListing {
  ScanRecord scan;
  std::int64_t sample_count = 0;
  std::int64_t reading_count = 0;  // readings of a continuous scan, over all its lines
};

struct GridIndex {
  int ix = 0;
  int iy = 0;
  friend bool operator==(const GridIndex&, const GridIndex&) = default;
  // NOLINTNEXTLINE(modernize-use-nullptr): tidy sees the synthesized comparison with 0
  friend auto operator<=>(const GridIndex&, const GridIndex&) = default;
};

// One probed grid point.
struct SampleRecord {
  std::int64_t id = 0;  // assigned by insert_sample
  std::int64_t scan_id = 0;
  int ix = 0;  // grid column (x) index
  int iy = 0;  // grid row (y) index
  // The probed point in the scan's coordinates: the sample's (frame K) when the scan has a
  // registration, else the stage position (S).
  double x_mm = kMissing;
  double y_mm = kMissing;
  // The stage position (S) it was probed at; missing (NULL) for a scan without a
  // registration, whose x_mm, y_mm are that position.
  double stage_x_mm = kMissing;
  double stage_y_mm = kMissing;
  // Stage Z of contact: with contact_method "fit" the contact point fitted to the probe's
  // force-indentation curve (core/contact_fit.hpp); "threshold" (scans stored before curves)
  // where the sensed force crossed probe.contact_threshold_g.
  double contact_z_mm = kMissing;
  std::string contact_method = "fit";
  double contact_sigma_mm = kMissing;  // standard uncertainty of a fitted contact
  // The surface through the scan's fitted contacts at this point (stage Z) and its standard
  // uncertainty (mapping/scan/maps/stiffness_surface.hpp). Set: normal_force_n, stiffness,
  // modulus, baseline and fit residual are read at it from the curve; missing: at contact_z_mm.
  double surface_z_mm = kMissing;
  double surface_sigma_mm = kMissing;
  double depth_mm = kMissing;  // indentation from contact the force is read at
  std::array<double, 3> tau_before_g{kMissing, kMissing, kMissing};   // out of contact (tare)
  std::array<double, 3> tau_contact_g{kMissing, kMissing, kMissing};  // averaged, indented
  double theta_l_rad = kMissing;  // psi = [theta_L, delta] held while probing
  double delta_rad = kMissing;
  std::array<double, 3> force_n{kMissing, kMissing, kMissing};  // sensed force F_T_B (N)
  // The normal force at depth_mm past contact (over the curve's baseline when fitted), and it
  // divided by depth_mm.
  double normal_force_n = kMissing;
  double stiffness_n_per_mm = kMissing;
  // Young's modulus of a Hertz fit of the curve (core/indentation.hpp: the tip's sphere, the
  // sample's Poisson ratio and thin-layer correction), kPa; missing without a curve.
  double modulus_kpa = kMissing;
  double baseline_n = kMissing;  // the curve's force before contact
  double fit_rms_n = kMissing;   // residual RMS of the curve's fit
  double residual = kMissing;    // consistency of the wrench estimate (N m)
  std::uint32_t flags = 0;       // sample_flags bits
  std::int64_t probe_order = 0;  // 0-based order in which the point was probed/chosen
  std::string strategy = "raster";
  double started_s = kMissing;  // session clock (simulated or physical) at start/end of the cycle
  double finished_s = kMissing;
  std::string recorded_at;  // UTC wall time of the insert (set by insert_sample)
};

// One load-cell reading of a probe's force-indentation curve (stored with its sample).
struct CurveReadingRecord {
  double time_s = 0.0;      // session clock when its force acted
  double stage_z_mm = 0.0;  // stage Z then, on the stage's track
  std::array<double, 3> tau_g{0.0, 0.0, 0.0};
  double normal_force_n = 0.0;  // sensed, along the contact normal
};

// A curve reading with the sample it belongs to, for exports.
struct ScanCurveReading {
  std::int64_t sample_id = 0;
  int ix = 0;
  int iy = 0;
  double x_mm = kMissing;  // the sample's point in the scan's coordinates
  double y_mm = kMissing;
  // The contact the sample's numbers were read at: its surface_z_mm when set, else its
  // contact_z_mm (missing: none found).
  double contact_z_mm = kMissing;
  CurveReadingRecord reading;
};

// One point of a continuous scan's surface registration lattice, as searched.
struct SurfaceContactRecord {
  std::int64_t id = 0;  // assigned by insert_surface_contact / store_surface_contacts
  std::int64_t scan_id = 0;
  int point_order = 0;  // 0-based order in which the lattice was searched
  int ix = 0;           // lattice column (x) index
  int iy = 0;           // lattice row (y) index
  // The lattice point in the scan's coordinates (the sample's, frame K, with a registration,
  // else the stage's) and the stage position (S) the search ran at.
  double x_mm = kMissing;
  double y_mm = kMissing;
  double stage_x_mm = kMissing;
  double stage_y_mm = kMissing;
  double contact_z_mm = kMissing;  // stage Z at contact; missing (NULL): no contact found there
  // A contact fitted to a force-indentation curve: its stated standard uncertainty, mm. Missing
  // (NULL) for a threshold crossing, no contact, or a row stored before schema version 9.
  double contact_sigma_mm = kMissing;
  std::string recorded_at;  // UTC wall time of the insert (set on insert; empty for older rows)
};

// One slid line of a continuous scan: a grid column (axis "y") or row (axis "x"), stored with
// all its readings in one transaction (insert_line).
struct LineRecord {
  std::int64_t id = 0;  // assigned by insert_line
  std::int64_t scan_id = 0;
  int line_index = 0;           // 0-based grid column (axis "y") or row (axis "x") index
  std::string axis = "x";       // the stage axis the tip slid along: "x" | "y"
  int segments = 0;             // sliding segments the line was cut into
  std::uint32_t flags = 0;      // sample_flags bits: kSafetyLimit when a segment tripped the force limit
  double started_s = kMissing;  // session clock (simulated or physical) at start/end of the line
  double finished_s = kMissing;
  std::string recorded_at;         // UTC wall time of the insert (set by insert_line)
  std::int64_t reading_count = 0;  // filled by list_lines
};

// One load-cell reading taken while the tip slid along a line. Every value is required.
struct ReadingRecord {
  std::int64_t id = 0;       // assigned by insert_line
  std::int64_t line_id = 0;  // set by insert_line
  int line_index = 0;        // the line's index, filled when read back
  double time_s = kMissing;  // session clock when the force acted
  // The tip's point in the scan's coordinates (the sample's, frame K, with a registration,
  // else the stage's), and the stage position (S) then.
  double x_mm = kMissing;
  double y_mm = kMissing;
  double stage_x_mm = kMissing;
  double stage_y_mm = kMissing;
  double stage_z_mm = kMissing;
  std::array<double, 3> tau_g{kMissing, kMissing, kMissing};    // actuation forces (calibrated) then
  std::array<double, 3> force_n{kMissing, kMissing, kMissing};  // sensed force F_T_B (N)
  double normal_force_n = kMissing;                             // F_T_B along the surface normal
  double friction_force_n = kMissing;                           // F_T_B along the sliding direction
  double residual = kMissing;                                   // consistency of the wrench estimate (N m)
  std::uint32_t flags = 0;                                      // sample_flags bits
};

enum class EventLevel { kDebug, kInfo, kWarning, kError };
const char* to_string(EventLevel level);
EventLevel event_level_from_string(const std::string& text);  // throws std::invalid_argument

struct EventRecord {
  std::int64_t id = 0;
  std::optional<std::int64_t> scan_id;  // empty for events not tied to a scan
  std::string time;                     // UTC ISO 8601 with milliseconds
  EventLevel level = EventLevel::kInfo;
  std::string kind;  // short machine-readable tag: "start", "tare", "resume", ...
  std::string message;
};

// A rendered stiffness map (image and grid files written by the map code).
struct MapRecord {
  std::int64_t id = 0;
  std::int64_t scan_id = 0;
  std::string kind = "stiffness";  // "stiffness", or "posterior_std" for an adaptive scan
  double resolution_mm = 0.1;
  std::string image_path;
  std::string grid_csv_path;
  std::string grid_raw_path;  // float32 raw or TIFF, may be empty
  std::string created_at;     // set by store_map
};

struct PeakRecord {
  std::int64_t id = 0;
  std::int64_t map_id = 0;
  int rank = 0;  // 1 = strongest
  double x_mm = 0.0;
  double y_mm = 0.0;
  double stiffness_n_per_mm = 0.0;
  double prominence_n_per_mm = 0.0;
  double area_mm2 = 0.0;
  double diameter_mm = 0.0;
};

}  // namespace palp::storage
