#include "palp/storage/calibration_repository.hpp"

#include <sqlite3.h>

#include <stdexcept>

#include <SQLiteCpp/Statement.h>
#include <fmt/format.h>

#include "palp/storage/repository.hpp"
#include "palp/storage/storage_error.hpp"
#include "sqlite_errors.hpp"

namespace palp::storage {

namespace {

constexpr const char* kColumns =
    "id, kind, created_at, operator, software_version, rig, values_json, quality_json, measurements_json";

CalibrationRecord read_calibration(const SQLite::Statement& st) {
  CalibrationRecord r;
  r.id = st.getColumn("id").getInt64();
  r.kind = calibration_kind_from_string(st.getColumn("kind").getString());
  r.created_at = st.getColumn("created_at").getString();
  r.operator_name = st.getColumn("operator").getString();
  r.software_version = st.getColumn("software_version").getString();
  r.rig = st.getColumn("rig").getString();
  r.values_json = st.getColumn("values_json").getString();
  r.quality_json = st.getColumn("quality_json").getString();
  r.measurements_json = st.getColumn("measurements_json").getString();
  return r;
}

}  // namespace

const char* to_string(CalibrationKind kind) {
  switch (kind) {
    case CalibrationKind::kKinematics: return "kinematics";
    case CalibrationKind::kLoadCells: return "loadcells";
    case CalibrationKind::kRegistration: return "registration";
  }
  return "?";
}

CalibrationKind calibration_kind_from_string(const std::string& text) {
  for (const auto kind :
       {CalibrationKind::kKinematics, CalibrationKind::kLoadCells, CalibrationKind::kRegistration}) {
    if (text == to_string(kind)) return kind;
  }
  throw std::invalid_argument(
      "calibration kind must be \"kinematics\", \"loadcells\" or \"registration\", got \"" + text + "\"");
}

CalibrationRepository::CalibrationRepository(Database& db) : db_(db) {}

std::int64_t CalibrationRepository::insert(const NewCalibration& c) {
  if (c.rig.empty()) {
    throw StorageError(
        StorageError::Kind::kConstraint, db_.path().string(), SQLITE_CONSTRAINT, SQLITE_CONSTRAINT_CHECK,
        fmt::format("{}: a {} calibration needs the rig's name", db_.path().string(), to_string(c.kind)));
  }
  try {
    SQLite::Statement st(db_.sql(),
                         "INSERT INTO calibrations (kind, created_at, operator, software_version, rig, "
                         "values_json, quality_json, measurements_json) VALUES (:kind, :created_at, "
                         ":operator, :software_version, :rig, :values_json, :quality_json, "
                         ":measurements_json)");
    st.bind(":kind", to_string(c.kind));
    st.bind(":created_at", utc_now_iso8601());
    st.bind(":operator", c.operator_name);
    st.bind(":software_version", c.software_version);
    st.bind(":rig", c.rig);
    st.bind(":values_json", c.values_json);
    st.bind(":quality_json", c.quality_json);
    st.bind(":measurements_json", c.measurements_json);
    st.exec();
    return db_.sql().getLastInsertRowid();
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(),
                           fmt::format("storing a {} calibration", to_string(c.kind)));
  }
}

std::optional<CalibrationRecord> CalibrationRepository::get(std::int64_t id) {
  try {
    SQLite::Statement st(db_.sql(), fmt::format("SELECT {} FROM calibrations WHERE id = :id", kColumns));
    st.bind(":id", static_cast<int64_t>(id));
    if (!st.executeStep()) return std::nullopt;
    return read_calibration(st);
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "reading a calibration");
  }
}

std::vector<CalibrationRecord> CalibrationRepository::list() {
  try {
    SQLite::Statement st(db_.sql(), fmt::format("SELECT {} FROM calibrations ORDER BY id DESC", kColumns));
    std::vector<CalibrationRecord> out;
    while (st.executeStep()) out.push_back(read_calibration(st));
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "listing calibrations");
  }
}

std::optional<CalibrationRecord> CalibrationRepository::latest(CalibrationKind kind, const std::string& rig) {
  try {
    SQLite::Statement st(db_.sql(),
                         fmt::format("SELECT {} FROM calibrations WHERE kind = :kind AND rig = :rig "
                                     "ORDER BY id DESC LIMIT 1",
                                     kColumns));
    st.bind(":kind", to_string(kind));
    st.bind(":rig", rig);
    if (!st.executeStep()) return std::nullopt;
    return read_calibration(st);
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "looking up the latest calibration");
  }
}

}  // namespace palp::storage
