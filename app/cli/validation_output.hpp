#pragma once
// How a validation is shown: the table like the paper's Table IV, its JSON, and the listing.

#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "palp/mapping/procedures/validation.hpp"
#include "palp/storage/validation_repository.hpp"

namespace palp::cli {

// JSON: validation_id, rows (theta_deg, delta_deg, direction_deg, load_g, actual_g [x, y],
// sensed_g, error_g, spread_g), error_mean_g, error_std_g, image, repeats, model, calibration ids.
nlohmann::json validation_json(const storage::ValidationRecord& v,
                               const std::vector<procedures::ValidationRow>& rows);
void print_validation(std::ostream& out, const storage::ValidationRecord& v,
                      const std::vector<procedures::ValidationRow>& rows);
void print_validation_list(std::ostream& out, const std::string& db_path,
                           const std::vector<storage::ValidationRecord>& list, bool as_json);

}  // namespace palp::cli
