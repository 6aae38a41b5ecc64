#include "validation_output.hpp"

#include <fmt/format.h>

#include "command_context.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;

json optional_id(const std::optional<std::int64_t>& id) { return id ? json(*id) : json(nullptr); }

json pair(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }

json record_json(const storage::ValidationRecord& v) {
  return json{{"validation_id", v.id},
              {"created_at", v.created_at},
              {"operator", v.operator_name},
              {"weights", v.weights},
              {"repeats", v.repeats},
              {"model", {{"kappa", v.model_kappa}, {"theta_c_deg", v.model_theta_c_deg}}},
              {"kinematics_calibration_id", optional_id(v.kinematics_calibration_id)},
              {"loadcells_calibration_id", optional_id(v.loadcells_calibration_id)},
              {"error_mean_g", v.error_mean_g},
              {"error_std_g", v.error_std_g},
              {"image", v.image_path}};
}

std::string calibration_text(const std::optional<std::int64_t>& id) {
  return id ? fmt::format("calibration {}", *id) : std::string("config values");
}

}  // namespace

json validation_json(const storage::ValidationRecord& v, const std::vector<procedures::ValidationRow>& rows) {
  json j = record_json(v);
  json list = json::array();
  for (const auto& r : rows) {
    list.push_back({{"theta_deg", r.theta_deg},
                    {"delta_deg", r.delta_deg},
                    {"direction_deg", r.direction_deg},
                    {"load_g", r.load_g},
                    {"actual_g", pair(r.actual_g)},
                    {"sensed_g", pair(r.sensed_g)},
                    {"error_g", pair(r.error_g)},
                    {"spread_g", pair(r.spread_g)}});
  }
  j["rows"] = std::move(list);
  return j;
}

void print_validation(std::ostream& out, const storage::ValidationRecord& v,
                      const std::vector<procedures::ValidationRow>& rows) {
  out << fmt::format(
      "validation {}: {}, {} each (model kappa {:g}, theta_c {:g} deg; kinematics: {}, load cells: {})\n",
      v.id, counted(static_cast<long long>(rows.size()), "load"), counted(v.repeats, "repeat"), v.model_kappa,
      v.model_theta_c_deg, calibration_text(v.kinematics_calibration_id),
      calibration_text(v.loadcells_calibration_id));
  bool first = true;
  double theta = 0.0;
  double delta = 0.0;
  for (const auto& r : rows) {
    if (first || r.theta_deg != theta || r.delta_deg != delta) {
      out << fmt::format("\ntheta_L = {:g} deg, delta = {:g} deg (force at {:g} deg from base X), grams\n",
                         r.theta_deg, r.delta_deg, r.direction_deg);
      out << fmt::format("{:>17}  {:>17}  {:>17}\n", "actual force", "sensed average", "error");
      out << fmt::format("{:>8} {:>8}  {:>8} {:>8}  {:>8} {:>8}\n", "x", "y", "x", "y", "x", "y");
      first = false;
      theta = r.theta_deg;
      delta = r.delta_deg;
    }
    out << fmt::format("{:8.2f} {:8.2f}  {:8.2f} {:8.2f}  {:8.2f} {:8.2f}\n", r.actual_g.x(), r.actual_g.y(),
                       r.sensed_g.x(), r.sensed_g.y(), r.error_g.x(), r.error_g.y());
  }
  out << fmt::format(
      "\nerror (actual - sensed) over {} components: {:.2f} +- {:.2f} g (mean +- std; the paper: "
      "0.34 +- 0.83 g)\n",
      2 * rows.size(), v.error_mean_g, v.error_std_g);
  out << "image " << v.image_path << "\n";
}

void print_validation_list(std::ostream& out, const std::string& db_path,
                           const std::vector<storage::ValidationRecord>& list, bool as_json) {
  if (as_json) {
    json items = json::array();
    for (const auto& v : list) {
      json j = record_json(v);
      j["rows"] = v.rows;
      items.push_back(std::move(j));
    }
    out << json{{"database", db_path}, {"validations", items}}.dump() << "\n";
    return;
  }
  if (list.empty()) {
    out << fmt::format("no validations in {}\n", db_path);
    return;
  }
  out << fmt::format("{:>4}  {:<24}  {:>5}  {:>7}  {:>16}  {:>17}  {}\n", "ID", "CREATED", "LOADS", "REPEATS",
                     "ERROR_G", "MODEL", "IMAGE");
  for (const auto& v : list) {
    out << fmt::format("{:>4}  {:<24}  {:>5}  {:>7}  {:>16}  {:>17}  {}\n", v.id, v.created_at, v.rows,
                       v.repeats, fmt::format("{:.2f} +- {:.2f}", v.error_mean_g, v.error_std_g),
                       fmt::format("{:g} / {:g} deg", v.model_kappa, v.model_theta_c_deg), v.image_path);
  }
}

}  // namespace palp::cli
