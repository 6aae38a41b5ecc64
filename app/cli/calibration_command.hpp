#pragma once
// What the commands that store a calibration record share (calibrate kinematics|loadcells,
// register): who made it, with which software, and storing it.

#include <cstdint>
#include <optional>
#include <string>

#include "palp/mapping/procedures/calibration_records.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/calibration_repository.hpp"

namespace palp::cli {

// The record's origin: --rig / --operator, else the config's calibration.rig and
// scan.operator. Throws UsageError for an empty rig name.
procedures::RecordOrigin record_origin(const std::optional<std::string>& rig,
                                       const std::optional<std::string>& operator_name,
                                       const scan::ScanConfig& config, std::string source);

// Stores `record` in the database at `db_path` (created if absent); returns its id.
std::int64_t store_calibration(const std::string& db_path, const storage::NewCalibration& record);

}  // namespace palp::cli
