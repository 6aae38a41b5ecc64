#pragma once
// Calibration results as database records (storage/calibration_repository.hpp) and back:
// the JSON fields each kind stores, and applying the records a scan config chooses
// ([calibration] kinematics / loadcells) to its robot and load-cell values.
//
// kinematics   values  {kappa, theta_c_deg}          quality {rms_deg, r_squared, points, warnings}
//              measurements {source, poses: [{desired_deg, delta_deg, measured_deg}]}
// loadcells    values  {offset_counts[3], gain_g_per_count[3]}   quality {noise_g[3]}
//              measurements {mass_g, readings, loaded_counts[3]}
// registration values  {origin_mm[2] (stage position over the sample's origin), rotation_deg}
//              quality {rms_mm, residuals_mm[], marks}
//              measurements {source, theta_deg, delta_deg (the robot's configuration),
//                            marks: [{sample_mm[2], stage_mm[2]}]}

#include <string>

#include "palp/mapping/scan/kinematic_calibration.hpp"
#include "palp/mapping/scan/load_cell_calibration.hpp"
#include "palp/mapping/scan/sample_registration.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/calibration_repository.hpp"

namespace palp::mapping {

struct RecordOrigin {
  std::string rig = "default";
  std::string operator_name;
  std::string software_version;
  std::string source;  // where the measurements came from: "tracker", "prompt", a file name
};

storage::NewCalibration kinematics_record(const KinematicCalibrationResult& result,
                                          const RecordOrigin& origin);
storage::NewCalibration load_cells_record(const LoadCellCalibrationResult& result,
                                          const RecordOrigin& origin);
storage::NewCalibration registration_record(const RegistrationResult& result, const RecordOrigin& origin);

// The registration a record holds (values and the robot's configuration), as
// calibration.sample_frame / registration_psi. Throws core::ConfigError naming
// calibration.registration for unusable values.
void read_registration(const storage::CalibrationRecord& record, CalibrationConfig& calibration);

// Looks up the records config.calibration chooses ("latest" of the config's rig, or an id)
// and writes their values into config.robot.parameters (kappa, theta_c), config.loadcells
// (offsets, gains) and config.calibration.sample_frame (the registration, after which the
// sample's region is checked against the stage's travel and the scan's probing configuration
// against the one the registration was made with); records their ids in config.calibration. `repository` may be null (no
// database yet): a choice then has nothing to find. Throws core::ConfigError naming
// calibration.kinematics / calibration.loadcells / calibration.registration for a record that is not there, of another
// kind or another rig, or whose values are unusable.
void apply_calibrations(ScanConfig& config, storage::CalibrationRepository* repository,
                        const std::string& database);

// The same, looking the records up in the database file `database` by reading only (no
// file yet: nothing to find), before any device is opened or anything written. Does
// nothing when the config chooses no record.
void apply_calibrations_from_file(ScanConfig& config, const std::string& database);

// The same with the ids a scan stored (a resumed scan keeps what it started with).
void apply_stored_calibrations(ScanConfig& config, storage::CalibrationRepository& repository,
                               std::optional<std::int64_t> kinematics_id,
                               std::optional<std::int64_t> loadcells_id,
                               std::optional<std::int64_t> registration_id, const std::string& database);

}  // namespace palp::mapping
