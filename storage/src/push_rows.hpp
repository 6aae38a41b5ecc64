#pragma once
// The rows a push copies, as the tables hold them: each table's copied columns with their types,
// read from one database and written to another value for value (times, texts and doubles
// exactly as stored), so that a pushed row is the source's row but for its ids. A row's parent id
// (its scan, sample, line or map) is kept apart, since it differs between the two databases.
// The repositories store a line's readings and a probe's curve through RowBatch too.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "palp/storage/database.hpp"

namespace palp::storage::detail {

enum class ColumnType { kInt, kReal, kText };

struct ColumnSpec {
  const char* name;
  ColumnType type;
};

struct TableSpec {
  const char* table;
  const char* parent;               // the column naming the row's parent; nullptr: none
  std::vector<ColumnSpec> columns;  // copied as they are (neither id nor parent)
  // What tells a row from its siblings under one parent (a unique key), as indices into
  // `columns`; empty: the whole row (rows without a key of their own, e.g. events).
  std::vector<std::size_t> key;
};

// The tables of a scan, and the calibrations they name.
const TableSpec& scans_table();  // its calibration ids are ids of the database it is read from
const TableSpec& samples_table();
const TableSpec& curve_readings_table();
const TableSpec& surface_contacts_table();
const TableSpec& lines_table();
const TableSpec& readings_table();
const TableSpec& events_table();
const TableSpec& maps_table();
const TableSpec& peaks_table();
const TableSpec& calibrations_table();

// The index in spec.columns of the column `name`; throws std::logic_error when it has none.
std::size_t column_of(const TableSpec& spec, std::string_view name);

using Value = std::variant<std::monostate, std::int64_t, double, std::string>;  // monostate: NULL

struct Row {
  std::int64_t id = 0;
  std::vector<Value> values;  // one per TableSpec::columns
};

// The rows of `spec` under `parent_id` (every row when the table has no parent), by id.
std::vector<Row> read_rows(Database& db, const TableSpec& spec, std::int64_t parent_id);
// The row of `spec` whose `column` holds `value` (the first by id), or none.
std::optional<Row> find_row(Database& db, const TableSpec& spec, const char* column, const Value& value);
// The first row of `spec` (by id) equal to `row` in every copied column, or none.
std::optional<std::int64_t> find_equal_row(Database& db, const TableSpec& spec, const Row& row);

// The row's key (TableSpec::key) as one comparable text.
std::string key_of(const TableSpec& spec, const Row& row);
// All of the row's values (not its id) as one comparable text.
std::string values_of(const Row& row);

// Inserts one row under `parent_id` (ignored for a table without parent); its new id.
std::int64_t insert_row(Database& db, const TableSpec& spec, std::int64_t parent_id, const Row& row);
// Sets every copied column of row `id` to `row`'s values.
void update_row(Database& db, const TableSpec& spec, std::int64_t id, const Row& row);

// Inserts rows of one table many to a statement (`kRowsPerStatement`), so that a line's
// readings or a probe's curve take a round trip or two to the server, not one each.
class RowBatch {
 public:
  static constexpr std::size_t kRowsPerStatement = 100;
  RowBatch(Database& db, const TableSpec& spec) : db_(db), spec_(spec) {}
  void add(std::int64_t parent_id, const Row& row);
  // Sends what is buffered; within the caller's transaction.
  void flush();
  std::int64_t inserted() const { return inserted_; }

 private:
  Database& db_;
  const TableSpec& spec_;
  std::vector<std::pair<std::int64_t, Row>> pending_;
  std::int64_t inserted_ = 0;
};

}  // namespace palp::storage::detail
