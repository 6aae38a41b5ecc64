#include "push_rows.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "palp/storage/sql/error.hpp"
#include "palp/storage/sql/statement.hpp"

namespace palp::storage::detail {

namespace {

constexpr ColumnType kI = ColumnType::kInt;
constexpr ColumnType kR = ColumnType::kReal;
constexpr ColumnType kT = ColumnType::kText;

std::string column_list(const TableSpec& spec, const char* first) {
  std::string out = first;
  for (const ColumnSpec& c : spec.columns) {
    if (!out.empty()) out += ", ";
    out += c.name;
  }
  return out;
}

std::string select_sql(const TableSpec& spec, const char* where) {
  return fmt::format("SELECT {} FROM {} WHERE {} = ? ORDER BY id", column_list(spec, "id"), spec.table,
                     where);
}

Row read_current(const sql::Statement& st, const TableSpec& spec) {
  Row r;
  r.id = st.column(0).int64();
  r.values.reserve(spec.columns.size());
  for (std::size_t i = 0; i < spec.columns.size(); ++i) {
    const sql::Column c = st.column(static_cast<int>(i + 1));
    if (c.is_null()) {
      r.values.emplace_back(std::monostate{});
      continue;
    }
    switch (spec.columns[i].type) {
      case ColumnType::kInt: r.values.emplace_back(c.int64()); break;
      case ColumnType::kReal: r.values.emplace_back(c.real()); break;
      case ColumnType::kText: r.values.emplace_back(c.text()); break;
    }
  }
  return r;
}

void bind_value(sql::Statement& st, int index, const Value& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) {
    st.bind(index, *i);
  } else if (const auto* d = std::get_if<double>(&v)) {
    st.bind(index, *d);
  } else if (const auto* s = std::get_if<std::string>(&v)) {
    st.bind(index, *s);
  } else {
    st.bind_null(index);
  }
}

// Binds the parent (when the table has one) and the row's values from `first` on; the next index.
int bind_row(sql::Statement& st, int first, const TableSpec& spec, std::int64_t parent_id, const Row& row) {
  int index = first;
  if (spec.parent != nullptr) st.bind(index++, parent_id);
  for (const Value& v : row.values) bind_value(st, index++, v);
  return index;
}

std::string insert_sql(const TableSpec& spec, std::size_t rows, bool returning) {
  const std::size_t per_row = spec.columns.size() + (spec.parent != nullptr ? 1 : 0);
  std::string one = "(";
  for (std::size_t i = 0; i < per_row; ++i) one += i == 0 ? "?" : ", ?";
  one += ")";
  std::string values;
  for (std::size_t r = 0; r < rows; ++r) values += (r == 0 ? "" : ", ") + one;
  return fmt::format("INSERT INTO {} ({}) VALUES {}{}", spec.table,
                     column_list(spec, spec.parent != nullptr ? spec.parent : ""), values,
                     returning ? " RETURNING id" : "");
}

}  // namespace

std::size_t column_of(const TableSpec& spec, std::string_view name) {
  for (std::size_t i = 0; i < spec.columns.size(); ++i)
    if (name == spec.columns[i].name) return i;
  throw std::logic_error(fmt::format("table {} has no copied column {}", spec.table, name));
}

const TableSpec& scans_table() {
  static const TableSpec spec{"scans",
                              nullptr,
                              {{"uuid", kT},
                               {"started_at", kT},
                               {"finished_at", kT},
                               {"status", kT},
                               {"rig", kT},
                               {"operator", kT},
                               {"sample", kT},
                               {"notes", kT},
                               {"strategy", kT},
                               {"config_text", kT},
                               {"config_hash", kT},
                               {"software_version", kT},
                               {"planned_points", kI},
                               {"kinematics_calibration_id", kI},
                               {"loadcells_calibration_id", kI},
                               {"registration_calibration_id", kI}},
                              {0}};
  return spec;
}

const TableSpec& samples_table() {
  static const TableSpec spec{"samples",
                              "scan_id",
                              {{"ix", kI},
                               {"iy", kI},
                               {"x_mm", kR},
                               {"y_mm", kR},
                               {"stage_x_mm", kR},
                               {"stage_y_mm", kR},
                               {"contact_z_mm", kR},
                               {"depth_mm", kR},
                               {"tau_before_1_g", kR},
                               {"tau_before_2_g", kR},
                               {"tau_before_3_g", kR},
                               {"tau_contact_1_g", kR},
                               {"tau_contact_2_g", kR},
                               {"tau_contact_3_g", kR},
                               {"theta_l_rad", kR},
                               {"delta_rad", kR},
                               {"force_x_n", kR},
                               {"force_y_n", kR},
                               {"force_z_n", kR},
                               {"normal_force_n", kR},
                               {"stiffness_n_per_mm", kR},
                               {"residual", kR},
                               {"flags", kI},
                               {"probe_order", kI},
                               {"strategy", kT},
                               {"started_s", kR},
                               {"finished_s", kR},
                               {"recorded_at", kT},
                               {"contact_method", kT},
                               {"contact_sigma_mm", kR},
                               {"modulus_kpa", kR},
                               {"baseline_n", kR},
                               {"fit_rms_n", kR},
                               {"surface_z_mm", kR},
                               {"surface_sigma_mm", kR}},
                              {0, 1}};
  return spec;
}

const TableSpec& curve_readings_table() {
  static const TableSpec spec{"curve_readings",
                              "sample_id",
                              {{"time_s", kR},
                               {"stage_z_mm", kR},
                               {"tau_1_g", kR},
                               {"tau_2_g", kR},
                               {"tau_3_g", kR},
                               {"normal_force_n", kR}},
                              {}};
  return spec;
}

const TableSpec& surface_contacts_table() {
  static const TableSpec spec{"surface_contacts",
                              "scan_id",
                              {{"point_order", kI},
                               {"ix", kI},
                               {"iy", kI},
                               {"x_mm", kR},
                               {"y_mm", kR},
                               {"stage_x_mm", kR},
                               {"stage_y_mm", kR},
                               {"contact_z_mm", kR},
                               {"recorded_at", kT},
                               {"contact_sigma_mm", kR}},
                              {0}};
  return spec;
}

const TableSpec& lines_table() {
  static const TableSpec spec{"scan_lines",
                              "scan_id",
                              {{"line_index", kI},
                               {"axis", kT},
                               {"segments", kI},
                               {"flags", kI},
                               {"started_s", kR},
                               {"finished_s", kR},
                               {"recorded_at", kT}},
                              {0}};
  return spec;
}

const TableSpec& readings_table() {
  static const TableSpec spec{"readings",
                              "line_id",
                              {{"time_s", kR},
                               {"x_mm", kR},
                               {"y_mm", kR},
                               {"stage_x_mm", kR},
                               {"stage_y_mm", kR},
                               {"stage_z_mm", kR},
                               {"tau_1_g", kR},
                               {"tau_2_g", kR},
                               {"tau_3_g", kR},
                               {"force_x_n", kR},
                               {"force_y_n", kR},
                               {"force_z_n", kR},
                               {"normal_force_n", kR},
                               {"friction_force_n", kR},
                               {"residual", kR},
                               {"flags", kI}},
                              {}};
  return spec;
}

const TableSpec& events_table() {
  static const TableSpec spec{
      "events", "scan_id", {{"time", kT}, {"level", kT}, {"kind", kT}, {"message", kT}}, {}};
  return spec;
}

const TableSpec& maps_table() {
  static const TableSpec spec{"maps",
                              "scan_id",
                              {{"kind", kT},
                               {"resolution_mm", kR},
                               {"image_path", kT},
                               {"grid_csv_path", kT},
                               {"grid_raw_path", kT},
                               {"created_at", kT}},
                              {}};
  return spec;
}

const TableSpec& peaks_table() {
  static const TableSpec spec{"peaks",
                              "map_id",
                              {{"rank", kI},
                               {"x_mm", kR},
                               {"y_mm", kR},
                               {"stiffness_n_per_mm", kR},
                               {"prominence_n_per_mm", kR},
                               {"area_mm2", kR},
                               {"diameter_mm", kR}},
                              {0}};
  return spec;
}

const TableSpec& calibrations_table() {
  static const TableSpec spec{"calibrations",
                              nullptr,
                              {{"kind", kT},
                               {"created_at", kT},
                               {"operator", kT},
                               {"software_version", kT},
                               {"rig", kT},
                               {"values_json", kT},
                               {"quality_json", kT},
                               {"measurements_json", kT}},
                              {}};
  return spec;
}

std::vector<Row> read_rows(Database& db, const TableSpec& spec, std::int64_t parent_id) {
  try {
    sql::StatementLoan st =
        db.cached(spec.parent != nullptr
                      ? select_sql(spec, spec.parent)
                      : fmt::format("SELECT {} FROM {} ORDER BY id", column_list(spec, "id"), spec.table));
    if (spec.parent != nullptr) st->bind(1, parent_id);
    std::vector<Row> out;
    while (st->step()) out.push_back(read_current(*st, spec));
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db.name(),
                 spec.parent != nullptr
                     ? fmt::format("reading the {} of {} {}", spec.table, spec.parent, parent_id)
                     : fmt::format("reading the {}", spec.table));
  }
}

std::optional<Row> find_row(Database& db, const TableSpec& spec, const char* column, const Value& value) {
  try {
    sql::StatementLoan st = db.cached(select_sql(spec, column));
    bind_value(*st, 1, value);
    if (!st->step()) return std::nullopt;
    return read_current(*st, spec);
  } catch (const sql::Error& e) {
    sql::rethrow(e, db.name(), fmt::format("reading the {} by {}", spec.table, column));
  }
}

std::optional<std::int64_t> find_equal_row(Database& db, const TableSpec& spec, const Row& row) {
  std::string where;
  for (const ColumnSpec& c : spec.columns)
    where += fmt::format("{}{} = ?", where.empty() ? "" : " AND ", c.name);
  try {
    sql::StatementLoan st =
        db.cached(fmt::format("SELECT id FROM {} WHERE {} ORDER BY id LIMIT 1", spec.table, where));
    int index = 1;
    for (const Value& v : row.values) bind_value(*st, index++, v);
    if (!st->step()) return std::nullopt;
    return st->column(0).int64();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db.name(), fmt::format("looking for a row of {}", spec.table));
  }
}

void update_row(Database& db, const TableSpec& spec, std::int64_t id, const Row& row) {
  std::string set;
  for (const ColumnSpec& c : spec.columns) set += fmt::format("{}{} = ?", set.empty() ? "" : ", ", c.name);
  sql::StatementLoan st = db.cached(fmt::format("UPDATE {} SET {} WHERE id = ?", spec.table, set));
  int index = 1;
  for (const Value& v : row.values) bind_value(*st, index++, v);
  st->bind(index, id);
  st->exec();
}

namespace {

void append_value(std::string& out, const Value& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) {
    out += fmt::format("i{};", *i);
  } else if (const auto* d = std::get_if<double>(&v)) {
    out += fmt::format("r{};", *d);  // the shortest text that reads back as the same double
  } else if (const auto* s = std::get_if<std::string>(&v)) {
    out += fmt::format("t{}:{};", s->size(), *s);
  } else {
    out += "n;";
  }
}

}  // namespace

std::string values_of(const Row& row) {
  std::string out;
  for (const Value& v : row.values) append_value(out, v);
  return out;
}

std::string key_of(const TableSpec& spec, const Row& row) {
  if (spec.key.empty()) return values_of(row);
  std::string out;
  for (const std::size_t i : spec.key) append_value(out, row.values.at(i));
  return out;
}

std::int64_t insert_row(Database& db, const TableSpec& spec, std::int64_t parent_id, const Row& row) {
  sql::StatementLoan st = db.cached(insert_sql(spec, 1, true));
  bind_row(*st, 1, spec, parent_id, row);
  return st->insert_id();
}

void RowBatch::add(std::int64_t parent_id, const Row& row) {
  pending_.emplace_back(parent_id, row);
  if (pending_.size() >= kRowsPerStatement) flush();
}

void RowBatch::flush() {
  if (pending_.empty()) return;
  const std::string sql = insert_sql(spec_, pending_.size(), false);
  // Kept, whatever its size: at most kRowsPerStatement statements a table, and a probe's curve
  // (some 80 readings) is a shorter one at every sample.
  sql::StatementLoan st = db_.cached(sql);
  int index = 1;
  for (const auto& [parent, row] : pending_) index = bind_row(*st, index, spec_, parent, row);
  st->exec();
  inserted_ += static_cast<std::int64_t>(pending_.size());
  pending_.clear();
}

}  // namespace palp::storage::detail
