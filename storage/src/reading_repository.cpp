// The continuous-scan part of Repository: the surface registration's lattice contacts, and
// the slid lines with their readings.

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "palp/storage/repository.hpp"
#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/error.hpp"
#include "palp/storage/storage_error.hpp"
#include "push_rows.hpp"
#include "refusal_codes.hpp"
#include "sql_values.hpp"

namespace palp::storage {

namespace {

using detail::bind_real;
using detail::column_real;
using detail::column_text;

constexpr const char* kContactColumns =
    "id, scan_id, point_order, ix, iy, x_mm, y_mm, stage_x_mm, stage_y_mm, contact_z_mm, contact_sigma_mm, "
    "recorded_at";

constexpr const char* kInsertContact =
    "INSERT INTO surface_contacts (scan_id, point_order, ix, iy, x_mm, y_mm, stage_x_mm, stage_y_mm, "
    "contact_z_mm, contact_sigma_mm, recorded_at) VALUES (:scan_id, :point_order, :ix, :iy, :x_mm, :y_mm, "
    ":stage_x_mm, :stage_y_mm, :contact_z_mm, :contact_sigma_mm, :recorded_at) RETURNING id";

constexpr const char* kLineColumns =
    "id, scan_id, line_index, axis, segments, flags, started_s, finished_s, recorded_at";

// Qualified: the readings are read joined with their lines.
constexpr const char* kReadingColumns =
    "readings.id AS id, readings.line_id AS line_id, scan_lines.line_index AS line_index, time_s, "
    "x_mm, y_mm, stage_x_mm, stage_y_mm, stage_z_mm, tau_1_g, tau_2_g, tau_3_g, force_x_n, "
    "force_y_n, force_z_n, normal_force_n, friction_force_n, residual, readings.flags AS flags";

constexpr std::array<const char*, 3> kTauColumns = {"tau_1_g", "tau_2_g", "tau_3_g"};
constexpr std::array<const char*, 3> kForceColumns = {"force_x_n", "force_y_n", "force_z_n"};

// A record's value for a NOT NULL column: NaN would be bound as NULL and infinity stored as
// if measured, so either is refused before anything is written.
void require_finite(double value, const char* field, const std::string& what) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(fmt::format("{}: {} must be finite, got {}", what, field, value));
  }
}

void check_contact(const SurfaceContactRecord& c, std::int64_t scan_id) {
  const std::string what = fmt::format("surface contact {} of scan {} (lattice point ({}, {}))",
                                       c.point_order, scan_id, c.ix, c.iy);
  require_finite(c.x_mm, "x_mm", what);
  require_finite(c.y_mm, "y_mm", what);
  require_finite(c.stage_x_mm, "stage_x_mm", what);
  require_finite(c.stage_y_mm, "stage_y_mm", what);
  if (std::isinf(c.contact_z_mm)) {
    throw std::invalid_argument(
        fmt::format("{}: contact_z_mm must be finite or missing (no contact), got {}", what, c.contact_z_mm));
  }
  if (std::isinf(c.contact_sigma_mm) || c.contact_sigma_mm < 0.0) {
    throw std::invalid_argument(fmt::format("{}: contact_sigma_mm must be finite and >= 0 or missing, got {}",
                                            what, c.contact_sigma_mm));
  }
}

void check_reading(const ReadingRecord& r, std::size_t index, const LineRecord& line) {
  const std::string what =
      fmt::format("reading {} of line {} of scan {}", index, line.line_index, line.scan_id);
  require_finite(r.time_s, "time_s", what);
  require_finite(r.x_mm, "x_mm", what);
  require_finite(r.y_mm, "y_mm", what);
  require_finite(r.stage_x_mm, "stage_x_mm", what);
  require_finite(r.stage_y_mm, "stage_y_mm", what);
  require_finite(r.stage_z_mm, "stage_z_mm", what);
  constexpr std::array<const char*, 3> kTauFields = {"tau_g[0]", "tau_g[1]", "tau_g[2]"};
  constexpr std::array<const char*, 3> kForceFields = {"force_n[0]", "force_n[1]", "force_n[2]"};
  for (std::size_t i = 0; i < 3; ++i) {
    require_finite(r.tau_g[i], kTauFields[i], what);
    require_finite(r.force_n[i], kForceFields[i], what);
  }
  require_finite(r.normal_force_n, "normal_force_n", what);
  require_finite(r.friction_force_n, "friction_force_n", what);
  require_finite(r.residual, "residual", what);
}

SurfaceContactRecord read_contact(const sql::Statement& st) {
  SurfaceContactRecord c;
  c.id = st.column("id").int64();
  c.scan_id = st.column("scan_id").int64();
  c.point_order = st.column("point_order").int32();
  c.ix = st.column("ix").int32();
  c.iy = st.column("iy").int32();
  c.x_mm = column_real(st, "x_mm");
  c.y_mm = column_real(st, "y_mm");
  c.stage_x_mm = column_real(st, "stage_x_mm");
  c.stage_y_mm = column_real(st, "stage_y_mm");
  c.contact_z_mm = column_real(st, "contact_z_mm");
  c.contact_sigma_mm = column_real(st, "contact_sigma_mm");
  c.recorded_at = column_text(st, "recorded_at");
  return c;
}

LineRecord read_line(const sql::Statement& st) {
  LineRecord l;
  l.id = st.column("id").int64();
  l.scan_id = st.column("scan_id").int64();
  l.line_index = st.column("line_index").int32();
  l.axis = column_text(st, "axis");
  l.segments = st.column("segments").int32();
  l.flags = static_cast<std::uint32_t>(st.column("flags").int64());
  l.started_s = column_real(st, "started_s");
  l.finished_s = column_real(st, "finished_s");
  l.recorded_at = column_text(st, "recorded_at");
  return l;
}

void bind_contact(sql::Statement& st, std::int64_t scan_id, const SurfaceContactRecord& c) {
  st.bind(":scan_id", static_cast<int64_t>(scan_id));
  st.bind(":point_order", c.point_order);
  st.bind(":ix", c.ix);
  st.bind(":iy", c.iy);
  st.bind(":x_mm", c.x_mm);
  st.bind(":y_mm", c.y_mm);
  st.bind(":stage_x_mm", c.stage_x_mm);
  st.bind(":stage_y_mm", c.stage_y_mm);
  bind_real(st, ":contact_z_mm", c.contact_z_mm);
  bind_real(st, ":contact_sigma_mm", c.contact_sigma_mm);
  st.bind(":recorded_at", utc_now_iso8601());
}

// A reading as the columns of detail::readings_table() take it.
detail::Row reading_row(const ReadingRecord& r) {
  detail::Row row;
  row.values = {r.time_s,         r.x_mm,
                r.y_mm,           r.stage_x_mm,
                r.stage_y_mm,     r.stage_z_mm,
                r.tau_g[0],       r.tau_g[1],
                r.tau_g[2],       r.force_n[0],
                r.force_n[1],     r.force_n[2],
                r.normal_force_n, r.friction_force_n,
                r.residual,       static_cast<std::int64_t>(r.flags)};
  return row;
}

ReadingRecord read_reading(const sql::Statement& st) {
  ReadingRecord r;
  r.id = st.column("id").int64();
  r.line_id = st.column("line_id").int64();
  r.line_index = st.column("line_index").int32();
  r.time_s = column_real(st, "time_s");
  r.x_mm = column_real(st, "x_mm");
  r.y_mm = column_real(st, "y_mm");
  r.stage_x_mm = column_real(st, "stage_x_mm");
  r.stage_y_mm = column_real(st, "stage_y_mm");
  r.stage_z_mm = column_real(st, "stage_z_mm");
  for (std::size_t i = 0; i < 3; ++i) {
    r.tau_g[i] = column_real(st, kTauColumns[i]);
    r.force_n[i] = column_real(st, kForceColumns[i]);
  }
  r.normal_force_n = column_real(st, "normal_force_n");
  r.friction_force_n = column_real(st, "friction_force_n");
  r.residual = column_real(st, "residual");
  r.flags = static_cast<std::uint32_t>(st.column("flags").int64());
  return r;
}

}  // namespace

void Repository::store_surface_contacts(std::int64_t scan_id,
                                        const std::vector<SurfaceContactRecord>& contacts) {
  for (const SurfaceContactRecord& c : contacts) check_contact(c, scan_id);
  try {
    sql::Transaction txn(db_.connection());
    // Checked, not left to the unique key: contacts stored again with other point orders
    // would otherwise mix two registrations.
    sql::Statement existing =
        db_.prepare("SELECT count(*) AS contact_count FROM surface_contacts WHERE scan_id = :scan_id");
    existing.bind(":scan_id", static_cast<int64_t>(scan_id));
    existing.step();
    if (const std::int64_t n = existing.column("contact_count").int64(); n > 0) {
      throw StorageError(
          StorageError::Kind::kDuplicate, db_.name(), detail::kSqliteConstraint,
          detail::kSqliteConstraintUnique,
          fmt::format("{}: storing the surface contacts of scan {} failed: it already has {} contacts",
                      db_.name(), scan_id, n));
    }
    sql::Statement st = db_.prepare(kInsertContact);
    for (const SurfaceContactRecord& c : contacts) {
      st.reset();
      bind_contact(st, scan_id, c);
      st.insert_id();
    }
    txn.commit();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), fmt::format("storing the surface contacts of scan {}", scan_id));
  }
}

std::int64_t Repository::insert_surface_contact(std::int64_t scan_id, const SurfaceContactRecord& contact) {
  check_contact(contact, scan_id);
  try {
    // One statement, one implicit transaction: committed when exec returns, so a process
    // killed during the next contact search keeps this one.
    sql::Statement st = db_.prepare(kInsertContact);
    bind_contact(st, scan_id, contact);
    return st.insert_id();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(),
                 fmt::format("storing surface contact {} (lattice point ({}, {})) of scan {}",
                             contact.point_order, contact.ix, contact.iy, scan_id));
  }
}

std::vector<SurfaceContactRecord> Repository::list_surface_contacts(std::int64_t scan_id) {
  try {
    sql::Statement st =
        db_.prepare(fmt::format("SELECT {} FROM surface_contacts WHERE scan_id = :scan_id "
                                "ORDER BY point_order",
                                kContactColumns));
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    std::vector<SurfaceContactRecord> out;
    while (st.step()) out.push_back(read_contact(st));
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing surface contacts");
  }
}

std::int64_t Repository::insert_line(const LineRecord& line, const std::vector<ReadingRecord>& readings) {
  for (std::size_t i = 0; i < readings.size(); ++i) check_reading(readings[i], i, line);
  try {
    // The line row and its readings commit together: a process killed before the commit
    // leaves neither, so a resume redoes the line whole.
    sql::Transaction txn(db_.connection());
    sql::StatementLoan line_insert = db_.cached(
        "INSERT INTO scan_lines (scan_id, line_index, axis, segments, flags, started_s, "
        "finished_s, recorded_at) VALUES (:scan_id, :line_index, :axis, :segments, :flags, "
        ":started_s, :finished_s, :recorded_at) RETURNING id");
    sql::Statement& st = *line_insert;
    st.bind(":scan_id", static_cast<int64_t>(line.scan_id));
    st.bind(":line_index", line.line_index);
    st.bind(":axis", line.axis);
    st.bind(":segments", line.segments);
    st.bind(":flags", static_cast<int64_t>(line.flags));
    bind_real(st, ":started_s", line.started_s);
    bind_real(st, ":finished_s", line.finished_s);
    st.bind(":recorded_at", line.recorded_at.empty() ? utc_now_iso8601() : line.recorded_at);
    const std::int64_t line_id = st.insert_id();
    // Many readings to a statement: a line's 150 readings take two round trips to a server, not 150.
    detail::RowBatch batch(db_, detail::readings_table());
    for (const ReadingRecord& r : readings) batch.add(line_id, reading_row(r));
    batch.flush();
    txn.commit();
    return line_id;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(),
                 fmt::format("storing line {} of scan {} ({} readings)", line.line_index, line.scan_id,
                             readings.size()));
  }
}

std::vector<LineRecord> Repository::list_lines(std::int64_t scan_id) {
  try {
    sql::Statement st =
        db_.prepare(fmt::format("SELECT {}, (SELECT count(*) FROM readings WHERE readings.line_id = "
                                "scan_lines.id) AS reading_count FROM scan_lines WHERE scan_id = :scan_id "
                                "ORDER BY id",
                                kLineColumns));
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    std::vector<LineRecord> out;
    while (st.step()) {
      LineRecord l = read_line(st);
      l.reading_count = st.column("reading_count").int64();
      out.push_back(std::move(l));
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing lines");
  }
}

std::vector<ReadingRecord> Repository::list_readings(std::int64_t scan_id) {
  try {
    sql::Statement st =
        db_.prepare(fmt::format("SELECT {} FROM readings JOIN scan_lines ON readings.line_id = scan_lines.id "
                                "WHERE scan_lines.scan_id = :scan_id ORDER BY scan_lines.id, readings.id",
                                kReadingColumns));
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    std::vector<ReadingRecord> out;
    while (st.step()) out.push_back(read_reading(st));
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing readings");
  }
}

std::int64_t Repository::count_readings(std::int64_t scan_id) {
  try {
    sql::Statement st = db_.prepare(
        "SELECT count(*) AS reading_count FROM readings JOIN scan_lines ON readings.line_id = "
        "scan_lines.id WHERE scan_lines.scan_id = :scan_id");
    st.bind(":scan_id", static_cast<int64_t>(scan_id));
    st.step();
    return st.column("reading_count").int64();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "counting readings");
  }
}

}  // namespace palp::storage
