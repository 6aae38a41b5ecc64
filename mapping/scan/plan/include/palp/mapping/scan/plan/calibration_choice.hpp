#pragma once
// The calibration records a scan config chooses ([calibration] kinematics / loadcells /
// registration), looked up and applied to its robot, load-cell and sample-frame values before
// the scan plans its grid. The records themselves are made by the rig procedures
// (procedures/calibration_records.hpp); their JSON fields are listed there.

#include <cstdint>
#include <optional>
#include <string>

#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/calibration_repository.hpp"

namespace palp::scan {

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

}  // namespace palp::scan
