#pragma once
// Calibration records of a rig: the robot's kinematic calibration (kappa, theta_c of
// Eq. (32)), the load cells' offsets and gains, the sample's registration. A record is
// written once, whole, when its procedure has finished; it is never updated (a new
// calibration is a new record, so a scan's calibration ids keep meaning what they meant).
//
// The fitted values, their fit quality and the raw measurements are JSON object texts
// (the table checks they are valid JSON); their fields belong to the procedure that wrote
// them. `rig` names the rig the calibration belongs to: `latest` never returns another
// rig's record.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "palp/storage/database.hpp"

namespace palp::storage {

enum class CalibrationKind { kKinematics, kLoadCells, kRegistration };
const char* to_string(CalibrationKind kind);  // "kinematics", "loadcells", "registration"
// Throws std::invalid_argument naming the text and the kinds.
CalibrationKind calibration_kind_from_string(const std::string& text);

struct NewCalibration {
  CalibrationKind kind = CalibrationKind::kKinematics;
  std::string operator_name;
  std::string software_version;
  std::string rig;                       // the rig's name (never empty)
  std::string values_json = "{}";        // the fitted values
  std::string quality_json = "{}";       // their fit quality (residuals, R^2, noise, warnings)
  std::string measurements_json = "{}";  // the raw measurements the fit was made from
};

struct CalibrationRecord {
  std::int64_t id = 0;
  CalibrationKind kind = CalibrationKind::kKinematics;
  std::string created_at;  // UTC ISO 8601 with milliseconds
  std::string operator_name;
  std::string software_version;
  std::string rig;
  std::string values_json;
  std::string quality_json;
  std::string measurements_json;
};

class CalibrationRepository {
 public:
  explicit CalibrationRepository(Database& db);  // the Database must outlive the repository

  // Stores and commits one record; returns its id. Text that is not JSON, or an empty rig,
  // throws StorageError(kConstraint) and stores nothing.
  std::int64_t insert(const NewCalibration& calibration);
  std::optional<CalibrationRecord> get(std::int64_t id);
  // Newest first.
  std::vector<CalibrationRecord> list();
  // The newest record of `kind` for `rig`, if any.
  std::optional<CalibrationRecord> latest(CalibrationKind kind, const std::string& rig);

 private:
  Database& db_;
};

}  // namespace palp::storage
