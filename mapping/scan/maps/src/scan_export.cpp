#include "palp/mapping/scan/maps/scan_export.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <ostream>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace palp::scan {

using nlohmann::json;
using storage::SampleRecord;

namespace {

// CSV cell: numbers in shortest round-trip form, missing values empty, text quoted if needed.
std::string csv_cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string quoted = "\"";
    for (char c : s) quoted += (c == '"') ? std::string("\"\"") : std::string(1, c);
    return quoted + "\"";
  }
  if (v.is_number_float()) return fmt::format("{}", v.get<double>());
  return v.dump();
}

template <typename Record, typename Col>
void write_csv(std::ostream& out, const std::vector<Col>& cols, const std::vector<Record>& records) {
  for (std::size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << cols[i].name;
  out << "\n";
  for (const auto& r : records) {
    for (std::size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << csv_cell(cols[i].value(r));
    out << "\n";
  }
}

template <typename Record, typename Col>
json json_rows(const std::vector<Col>& cols, const std::vector<Record>& records) {
  json rows = json::array();
  for (const auto& r : records) {
    json row = json::object();
    for (const auto& c : cols) row[c.name] = c.value(r);
    rows.push_back(std::move(row));
  }
  return rows;
}

template <typename Col>
json column_names(const std::vector<Col>& cols) {
  json names = json::array();
  for (const auto& c : cols) names.push_back(c.name);
  return names;
}

}  // namespace

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json scan_json(const storage::ScanRecord& s) {
  return {{"id", s.id},
          {"uuid", s.uuid},
          {"status", storage::to_string(s.status)},
          {"started_at", s.started_at},
          {"finished_at", s.finished_at.empty() ? json(nullptr) : json(s.finished_at)},
          {"rig", s.rig},
          {"operator", s.operator_name},
          {"sample", s.sample_name},
          {"notes", s.notes},
          {"strategy", s.strategy},
          {"planned_points", s.planned_points},
          {"config_hash", s.config_hash},
          {"software_version", s.software_version},
          {"calibrations",
           {{"kinematics", s.kinematics_calibration_id ? json(*s.kinematics_calibration_id) : json(nullptr)},
            {"loadcells", s.loadcells_calibration_id ? json(*s.loadcells_calibration_id) : json(nullptr)},
            {"registration",
             s.registration_calibration_id ? json(*s.registration_calibration_id) : json(nullptr)}}},
          {"coordinates", s.registration_calibration_id ? "sample" : "stage"}};
}

const std::vector<Column>& export_columns() {
  static const std::vector<Column> columns = [] {
    std::vector<Column> c;
    const auto real = [&c](const char* name, double SampleRecord::*field) {
      c.push_back({name, [field](const SampleRecord& s) { return number_or_null(s.*field); }});
    };
    const auto element = [&c](const char* name, std::array<double, 3> SampleRecord::*field, std::size_t i) {
      c.push_back({name, [field, i](const SampleRecord& s) { return number_or_null((s.*field)[i]); }});
    };
    c.push_back({"probe_order", [](const SampleRecord& s) { return json(s.probe_order); }});
    c.push_back({"ix", [](const SampleRecord& s) { return json(s.ix); }});
    c.push_back({"iy", [](const SampleRecord& s) { return json(s.iy); }});
    real("x_mm", &SampleRecord::x_mm);
    real("y_mm", &SampleRecord::y_mm);
    real("stage_x_mm", &SampleRecord::stage_x_mm);
    real("stage_y_mm", &SampleRecord::stage_y_mm);
    real("contact_z_mm", &SampleRecord::contact_z_mm);
    real("depth_mm", &SampleRecord::depth_mm);
    element("tau_before_1_g", &SampleRecord::tau_before_g, 0);
    element("tau_before_2_g", &SampleRecord::tau_before_g, 1);
    element("tau_before_3_g", &SampleRecord::tau_before_g, 2);
    element("tau_contact_1_g", &SampleRecord::tau_contact_g, 0);
    element("tau_contact_2_g", &SampleRecord::tau_contact_g, 1);
    element("tau_contact_3_g", &SampleRecord::tau_contact_g, 2);
    real("theta_l_rad", &SampleRecord::theta_l_rad);
    real("delta_rad", &SampleRecord::delta_rad);
    element("force_x_n", &SampleRecord::force_n, 0);
    element("force_y_n", &SampleRecord::force_n, 1);
    element("force_z_n", &SampleRecord::force_n, 2);
    real("normal_force_n", &SampleRecord::normal_force_n);
    real("stiffness_n_per_mm", &SampleRecord::stiffness_n_per_mm);
    real("modulus_kpa", &SampleRecord::modulus_kpa);
    c.push_back({"contact_method", [](const SampleRecord& s) { return json(s.contact_method); }});
    real("contact_sigma_mm", &SampleRecord::contact_sigma_mm);
    real("surface_z_mm", &SampleRecord::surface_z_mm);
    real("surface_sigma_mm", &SampleRecord::surface_sigma_mm);
    real("baseline_n", &SampleRecord::baseline_n);
    real("fit_rms_n", &SampleRecord::fit_rms_n);
    real("residual", &SampleRecord::residual);
    c.push_back({"flags", [](const SampleRecord& s) { return json(s.flags); }});
    c.push_back({"strategy", [](const SampleRecord& s) { return json(s.strategy); }});
    real("started_s", &SampleRecord::started_s);
    real("finished_s", &SampleRecord::finished_s);
    c.push_back({"recorded_at", [](const SampleRecord& s) { return json(s.recorded_at); }});
    return c;
  }();
  return columns;
}

void write_samples_csv(std::ostream& out, const std::vector<SampleRecord>& samples) {
  write_csv(out, export_columns(), samples);
}

void write_samples_json(std::ostream& out, const storage::ScanRecord& scan,
                        const std::vector<SampleRecord>& samples) {
  const auto& cols = export_columns();
  out << json{{"scan", scan_json(scan)},
              {"columns", column_names(cols)},
              {"samples", json_rows(cols, samples)}}
             .dump()
      << "\n";
}

const std::vector<ReadingColumn>& reading_export_columns() {
  using storage::ReadingRecord;
  static const std::vector<ReadingColumn> columns = [] {
    std::vector<ReadingColumn> c;
    const auto real = [&c](const char* name, double ReadingRecord::*field) {
      c.push_back({name, [field](const ReadingRecord& r) { return number_or_null(r.*field); }});
    };
    const auto element = [&c](const char* name, std::array<double, 3> ReadingRecord::*field, std::size_t i) {
      c.push_back({name, [field, i](const ReadingRecord& r) { return number_or_null((r.*field)[i]); }});
    };
    c.push_back({"line_index", [](const ReadingRecord& r) { return json(r.line_index); }});
    real("time_s", &ReadingRecord::time_s);
    real("x_mm", &ReadingRecord::x_mm);
    real("y_mm", &ReadingRecord::y_mm);
    real("stage_x_mm", &ReadingRecord::stage_x_mm);
    real("stage_y_mm", &ReadingRecord::stage_y_mm);
    real("stage_z_mm", &ReadingRecord::stage_z_mm);
    element("tau_1_g", &ReadingRecord::tau_g, 0);
    element("tau_2_g", &ReadingRecord::tau_g, 1);
    element("tau_3_g", &ReadingRecord::tau_g, 2);
    element("force_x_n", &ReadingRecord::force_n, 0);
    element("force_y_n", &ReadingRecord::force_n, 1);
    element("force_z_n", &ReadingRecord::force_n, 2);
    real("normal_force_n", &ReadingRecord::normal_force_n);
    real("friction_force_n", &ReadingRecord::friction_force_n);
    c.push_back({"friction_ratio", [](const ReadingRecord& r) {
                   return r.normal_force_n > 0.0 ? number_or_null(r.friction_force_n / r.normal_force_n)
                                                 : json(nullptr);
                 }});
    real("residual", &ReadingRecord::residual);
    c.push_back({"flags", [](const ReadingRecord& r) { return json(r.flags); }});
    return c;
  }();
  return columns;
}

void write_readings_csv(std::ostream& out, const std::vector<storage::ReadingRecord>& readings) {
  write_csv(out, reading_export_columns(), readings);
}

void write_readings_json(std::ostream& out, const storage::ScanRecord& scan,
                         const std::vector<storage::ReadingRecord>& readings) {
  const auto& cols = reading_export_columns();
  out << json{{"scan", scan_json(scan)},
              {"columns", column_names(cols)},
              {"readings", json_rows(cols, readings)}}
             .dump()
      << "\n";
}

const std::vector<CurveColumn>& curve_export_columns() {
  using storage::ScanCurveReading;
  static const std::vector<CurveColumn> cols = {
      {"sample_id", [](const ScanCurveReading& c) { return json(c.sample_id); }},
      {"ix", [](const ScanCurveReading& c) { return json(c.ix); }},
      {"iy", [](const ScanCurveReading& c) { return json(c.iy); }},
      {"x_mm", [](const ScanCurveReading& c) { return number_or_null(c.x_mm); }},
      {"y_mm", [](const ScanCurveReading& c) { return number_or_null(c.y_mm); }},
      {"z_mm", [](const ScanCurveReading& c) { return number_or_null(c.reading.stage_z_mm); }},
      {"indentation_mm", [](const ScanCurveReading& c) { return number_or_null(indentation_mm(c)); }},
      {"time_s", [](const ScanCurveReading& c) { return number_or_null(c.reading.time_s); }},
      {"tau_1_g", [](const ScanCurveReading& c) { return number_or_null(c.reading.tau_g[0]); }},
      {"tau_2_g", [](const ScanCurveReading& c) { return number_or_null(c.reading.tau_g[1]); }},
      {"tau_3_g", [](const ScanCurveReading& c) { return number_or_null(c.reading.tau_g[2]); }},
      {"normal_force_n", [](const ScanCurveReading& c) { return number_or_null(c.reading.normal_force_n); }},
  };
  return cols;
}

double indentation_mm(const storage::ScanCurveReading& c) { return c.reading.stage_z_mm - c.contact_z_mm; }

const std::vector<CurveColumn>& curve_reading_columns() {
  using storage::ScanCurveReading;
  // The export's reading columns, the stage Z named as the stage's (a single curve has no
  // sample columns beside it to tell which Z it is).
  static const std::vector<CurveColumn> cols = [] {
    std::vector<CurveColumn> c;
    for (const CurveColumn& column : curve_export_columns()) {
      const std::string_view name = column.name;
      if (name == "sample_id" || name == "ix" || name == "iy" || name == "x_mm" || name == "y_mm") continue;
      c.push_back(name == "z_mm" ? CurveColumn{"stage_z_mm", column.value} : column);
    }
    // time first, as the curve was read
    std::stable_partition(c.begin(), c.end(),
                          [](const CurveColumn& k) { return std::string_view(k.name) == "time_s"; });
    return c;
  }();
  return cols;
}

json curve_rows(const std::vector<CurveColumn>& columns,
                const std::vector<storage::ScanCurveReading>& curves) {
  return json_rows(columns, curves);
}

json column_names(const std::vector<CurveColumn>& columns) { return column_names<CurveColumn>(columns); }

json sample_row(const SampleRecord& sample) {
  json row = json::object();
  for (const Column& c : export_columns()) row[c.name] = c.value(sample);
  return row;
}

void write_curves_csv(std::ostream& out, const std::vector<storage::ScanCurveReading>& curves) {
  write_csv(out, curve_export_columns(), curves);
}

void write_curves_json(std::ostream& out, const storage::ScanRecord& scan,
                       const std::vector<storage::ScanCurveReading>& curves) {
  const auto& cols = curve_export_columns();
  out << json{{"scan", scan_json(scan)}, {"columns", column_names(cols)}, {"curves", json_rows(cols, curves)}}
             .dump()
      << "\n";
}

json plan_json(const ScanConfig& cfg, const ScanPlan& plan) {
  const auto& d = plan.duration;
  return {
      {"strategy", to_string(cfg.scan.strategy)},
      {"simulated", cfg.devices.simulated},
      {"points", static_cast<long long>(plan.points.size())},
      {"nx", plan.nx},
      {"ny", plan.ny},
      {"step_mm", plan.step_mm},
      {"bounding_box",
       {{"x_min_mm", plan.bounds.x_min_mm},
        {"x_max_mm", plan.bounds.x_max_mm},
        {"y_min_mm", plan.bounds.y_min_mm},
        {"y_max_mm", plan.bounds.y_max_mm}}},
      {"stage_travel_mm", {{"min", cfg.stage.min_mm}, {"max", cfg.stage.max_mm}}},
      {"lateral_travel_mm", plan.lateral_travel_mm},
      {"tares", plan.tares},
      {"estimated_seconds", d.total_s},
      {"per_point_seconds", d.per_point_s},
      {"breakdown_seconds",
       {{"lateral", d.lateral_s},
        {"search", d.search_s},
        {"indent", d.indent_s},
        {"retract", d.retract_s},
        {"tare", d.tare_s}}},
  };
}

}  // namespace palp::scan
