#include "calibration_command.hpp"

#include <utility>

#include "command_context.hpp"
#include "palp/storage/database.hpp"

namespace palp::cli {

procedures::RecordOrigin record_origin(const std::optional<std::string>& rig,
                                       const std::optional<std::string>& operator_name,
                                       const scan::ScanConfig& config, std::string source) {
  procedures::RecordOrigin r;
  r.rig = rig.value_or(config.calibration.rig);
  if (r.rig.empty()) throw UsageError("--rig: must not be empty");
  r.operator_name = operator_name.value_or(config.scan.operator_name);
  r.software_version = PALP_VERSION;
  r.source = std::move(source);
  return r;
}

std::int64_t store_calibration(const std::string& db_path, const storage::NewCalibration& record) {
  storage::Database db = storage::Database::open(db_path);
  storage::CalibrationRepository repo(db);
  return repo.insert(record);
}

}  // namespace palp::cli
