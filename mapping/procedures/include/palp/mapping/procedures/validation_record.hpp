#pragma once
// A validation as the database keeps it (storage/validation_repository.hpp).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "palp/mapping/procedures/validation.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/validation_repository.hpp"

namespace palp::procedures {

// The calibration records the model and load-cell values of `config` came from, once
// apply_calibrations has looked them up; empty (NULL in the table) for values written in the
// config itself.
struct CalibrationsInForce {
  std::optional<std::int64_t> kinematics;
  std::optional<std::int64_t> loadcells;
};
CalibrationsInForce calibration_ids_in_force(const scan::ScanConfig& config);

std::vector<storage::ValidationRowRecord> validation_row_records(const std::vector<ValidationRow>& rows);

// Everything but the id, the time and the image path.
storage::ValidationRecord validation_record(const scan::ScanConfig& config, const ValidationPlan& plan,
                                            const ValidationSummary& summary, const std::string& weights,
                                            const CalibrationsInForce& calibrations,
                                            const std::string& software_version);

// Rows read back from the database, for printing a stored validation.
std::vector<ValidationRow> validation_rows(const std::vector<storage::ValidationRowRecord>& records);

}  // namespace palp::procedures
