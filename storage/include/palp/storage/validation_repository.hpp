#pragma once
// Validations of the intrinsic force sensing against known tip loads (the paper's
// Experiment I): one record per run of `palpate validate`, with one row per configuration
// and load (the sensed force averaged over the repeats). A validation is stored whole, in one
// transaction, or not at all.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "palp/storage/database.hpp"

namespace palp::storage {

struct ValidationRowRecord {
  int row_index = 0;  // order in the plan: configuration by configuration, loads in order
  double theta_deg = 0.0;
  double delta_deg = 0.0;
  double direction_deg = 0.0;  // of the applied force, from the base frame's x axis
  double load_g = 0.0;         // the mass hung on the tip
  double actual_x_g = 0.0;     // the applied force in the base XY-plane
  double actual_y_g = 0.0;
  double sensed_x_g = 0.0;  // averaged over the repeats
  double sensed_y_g = 0.0;
  double error_x_g = 0.0;  // actual - sensed, as the paper's Table IV
  double error_y_g = 0.0;
  double spread_x_g = 0.0;  // sample standard deviation of the repeats (0 with one repeat)
  double spread_y_g = 0.0;
};

struct ValidationRecord {
  std::int64_t id = 0;
  std::string created_at;  // set by store_validation
  std::string operator_name;
  std::string software_version;
  std::string config_text;  // the scan configuration that named the rig and its model
  std::string plan_text;    // the plan's TOML, or the name of the built-in plan
  std::string weights;      // who hung the loads: a device URI, or "operator"
  std::optional<std::int64_t> kinematics_calibration_id;
  std::optional<std::int64_t> loadcells_calibration_id;
  double model_kappa = 1.0;
  double model_theta_c_deg = 0.0;
  int repeats = 1;
  double error_mean_g = 0.0;  // over every component of every row's error
  double error_std_g = 0.0;
  std::string image_path;
  int rows = 0;  // filled by the listing
};

class ValidationRepository {
 public:
  explicit ValidationRepository(Database& db);  // the Database must outlive the repository

  // Inserts the validation and its rows in one transaction and returns its id. `image_path`,
  // when given, is called inside the transaction with the new id and returns the image path
  // to record (the caller puts the image in place there); if it throws, nothing is stored.
  std::int64_t store_validation(const ValidationRecord& validation,
                                const std::vector<ValidationRowRecord>& rows,
                                const std::function<std::string(std::int64_t)>& image_path = {});
  std::optional<ValidationRecord> get_validation(std::int64_t id);
  std::vector<ValidationRowRecord> list_rows(std::int64_t validation_id);  // by row_index
  std::vector<ValidationRecord> list_validations();                        // newest first

 private:
  Database& db_;
};

}  // namespace palp::storage
