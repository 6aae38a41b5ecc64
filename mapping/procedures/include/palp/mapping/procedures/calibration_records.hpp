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

#include "palp/mapping/procedures/kinematic_calibration.hpp"
#include "palp/mapping/procedures/load_cell_calibration.hpp"
#include "palp/mapping/procedures/sample_registration.hpp"
#include "palp/mapping/scan/plan/calibration_choice.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/calibration_repository.hpp"

namespace palp::procedures {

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

}  // namespace palp::procedures
