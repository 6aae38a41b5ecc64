#pragma once
// A stored scan as data: its record as JSON, its samples (a continuous scan's readings) as CSV or JSON (units in the column
// names), its plan as JSON. Shared by `palpate scans/show/export/plan` and the console's API,
// so both give the same columns.

#include <functional>
#include <iosfwd>
#include <vector>

#include <nlohmann/json.hpp>

#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/records.hpp"

namespace palp::scan {

// A finite number, or null for a missing one (NaN).
nlohmann::json number_or_null(double v);

// id, uuid, status, started_at, finished_at, operator, sample, notes, strategy, planned_points,
// config_hash, software_version.
nlohmann::json scan_json(const storage::ScanRecord& scan);

// One exported sample column: its name (with units) and how to read it from a sample.
struct Column {
  const char* name;
  std::function<nlohmann::json(const storage::SampleRecord&)> value;
};
const std::vector<Column>& export_columns();

// A header line of the column names, then one line per sample: numbers in shortest round-trip
// form, missing values empty, text quoted where needed.
void write_samples_csv(std::ostream& out, const std::vector<storage::SampleRecord>& samples);
// {"scan": scan_json, "columns": [...], "samples": [{column: value}, ...]}
void write_samples_json(std::ostream& out, const storage::ScanRecord& scan,
                        const std::vector<storage::SampleRecord>& samples);

// A continuous scan's readings the same way: one column set (line_index, time_s, x_mm, y_mm,
// stage_*_mm, tau_*_g, force_*_n, normal_force_n, friction_force_n, friction_ratio, residual,
// flags), one row per reading; JSON {"scan", "columns", "readings"}.
struct ReadingColumn {
  const char* name;
  std::function<nlohmann::json(const storage::ReadingRecord&)> value;
};
const std::vector<ReadingColumn>& reading_export_columns();
void write_readings_csv(std::ostream& out, const std::vector<storage::ReadingRecord>& readings);
void write_readings_json(std::ostream& out, const storage::ScanRecord& scan,
                         const std::vector<storage::ReadingRecord>& readings);

// A scan's force-indentation curves (`palpate export ID --curves`): one row per load-cell
// reading of each probe's curve: sample_id, ix, iy, x_mm, y_mm, z_mm (the stage Z when the
// force acted), indentation_mm (z_mm minus the sample's contact; empty without one), time_s
// (session clock), tau_1_g, tau_2_g, tau_3_g, normal_force_n. JSON {"scan", "columns", "curves"}.
struct CurveColumn {
  const char* name;
  std::function<nlohmann::json(const storage::ScanCurveReading&)> value;
};
const std::vector<CurveColumn>& curve_export_columns();
// A curve reading's indentation: its stage Z past its sample's contact, mm (NaN without a
// contact). The one conversion of the curve export and the console's curve of one sample.
double indentation_mm(const storage::ScanCurveReading& c);
// The columns of a reading within one sample's curve (the console's curve view): time_s,
// stage_z_mm, indentation_mm, tau_1_g, tau_2_g, tau_3_g, normal_force_n.
const std::vector<CurveColumn>& curve_reading_columns();
// Rows of `columns` (curve_export_columns or curve_reading_columns), one per reading.
nlohmann::json curve_rows(const std::vector<CurveColumn>& columns,
                          const std::vector<storage::ScanCurveReading>& curves);
nlohmann::json column_names(const std::vector<CurveColumn>& columns);
// One sample as a row of export_columns (the console's curve view names it so).
nlohmann::json sample_row(const storage::SampleRecord& sample);
void write_curves_csv(std::ostream& out, const std::vector<storage::ScanCurveReading>& curves);
void write_curves_json(std::ostream& out, const storage::ScanRecord& scan,
                       const std::vector<storage::ScanCurveReading>& curves);

// strategy, simulated, points, nx, ny, step_mm, bounding_box, stage_travel_mm, lateral_travel_mm,
// tares, estimated_seconds, per_point_seconds, breakdown_seconds.
nlohmann::json plan_json(const ScanConfig& config, const ScanPlan& plan);

}  // namespace palp::scan
