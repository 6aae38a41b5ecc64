#include "palp/mapping/procedures/validation_record.hpp"

#include "palp/core/notation.hpp"

namespace palp::procedures {

CalibrationsInForce calibration_ids_in_force(const scan::ScanConfig& config) {
  return {config.calibration.kinematics_id, config.calibration.loadcells_id};
}

std::vector<storage::ValidationRowRecord> validation_row_records(const std::vector<ValidationRow>& rows) {
  std::vector<storage::ValidationRowRecord> out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ValidationRow& r = rows[i];
    storage::ValidationRowRecord s;
    s.row_index = static_cast<int>(i);
    s.theta_deg = r.theta_deg;
    s.delta_deg = r.delta_deg;
    s.direction_deg = r.direction_deg;
    s.load_g = r.load_g;
    s.actual_x_g = r.actual_g.x();
    s.actual_y_g = r.actual_g.y();
    s.sensed_x_g = r.sensed_g.x();
    s.sensed_y_g = r.sensed_g.y();
    s.error_x_g = r.error_g.x();
    s.error_y_g = r.error_g.y();
    s.spread_x_g = r.spread_g.x();
    s.spread_y_g = r.spread_g.y();
    out.push_back(s);
  }
  return out;
}

storage::ValidationRecord validation_record(const scan::ScanConfig& config, const ValidationPlan& plan,
                                            const ValidationSummary& summary, const std::string& weights,
                                            const CalibrationsInForce& calibrations,
                                            const std::string& software_version) {
  storage::ValidationRecord v;
  v.operator_name = config.scan.operator_name;
  v.software_version = software_version;
  v.config_text = config.text;
  v.plan_text = plan.text;
  v.weights = weights;
  v.kinematics_calibration_id = calibrations.kinematics;
  v.loadcells_calibration_id = calibrations.loadcells;
  v.model_kappa = config.robot.parameters.kappa;
  v.model_theta_c_deg = core::rad_to_deg(config.robot.parameters.theta_c_rad);
  v.repeats = plan.repeats;
  v.error_mean_g = summary.error_mean_g;
  v.error_std_g = summary.error_std_g;
  return v;
}

std::vector<ValidationRow> validation_rows(const std::vector<storage::ValidationRowRecord>& records) {
  std::vector<ValidationRow> out;
  for (const auto& s : records) {
    ValidationRow r;
    r.theta_deg = s.theta_deg;
    r.delta_deg = s.delta_deg;
    r.direction_deg = s.direction_deg;
    r.load_g = s.load_g;
    r.actual_g = {s.actual_x_g, s.actual_y_g};
    r.sensed_g = {s.sensed_x_g, s.sensed_y_g};
    r.error_g = {s.error_x_g, s.error_y_g};
    r.spread_g = {s.spread_x_g, s.spread_y_g};
    out.push_back(r);
  }
  return out;
}

}  // namespace palp::procedures
