#include "palp/storage/calibration_repository.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "palp/storage/repository.hpp"
#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/error.hpp"
#include "palp/storage/storage_error.hpp"
#include "refusal_codes.hpp"

namespace palp::storage {

namespace {

constexpr const char* kColumns =
    "id, kind, created_at, operator, software_version, rig, values_json, quality_json, measurements_json";

CalibrationRecord read_calibration(const sql::Statement& st) {
  CalibrationRecord r;
  r.id = st.column("id").int64();
  r.kind = calibration_kind_from_string(st.column("kind").text());
  r.created_at = st.column("created_at").text();
  r.operator_name = st.column("operator").text();
  r.software_version = st.column("software_version").text();
  r.rig = st.column("rig").text();
  r.values_json = st.column("values_json").text();
  r.quality_json = st.column("quality_json").text();
  r.measurements_json = st.column("measurements_json").text();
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
        StorageError::Kind::kConstraint, db_.name(), detail::kSqliteConstraint,
        detail::kSqliteConstraintCheck,
        fmt::format("{}: a {} calibration needs the rig's name", db_.name(), to_string(c.kind)));
  }
  try {
    sql::Statement st = db_.prepare(
        "INSERT INTO calibrations (kind, created_at, operator, software_version, rig, "
        "values_json, quality_json, measurements_json) VALUES (:kind, :created_at, "
        ":operator, :software_version, :rig, :values_json, :quality_json, "
        ":measurements_json) RETURNING id");
    st.bind(":kind", to_string(c.kind));
    st.bind(":created_at", utc_now_iso8601());
    st.bind(":operator", c.operator_name);
    st.bind(":software_version", c.software_version);
    st.bind(":rig", c.rig);
    st.bind(":values_json", c.values_json);
    st.bind(":quality_json", c.quality_json);
    st.bind(":measurements_json", c.measurements_json);
    return st.insert_id();
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), fmt::format("storing a {} calibration", to_string(c.kind)));
  }
}

std::optional<CalibrationRecord> CalibrationRepository::get(std::int64_t id) {
  try {
    sql::Statement st = db_.prepare(fmt::format("SELECT {} FROM calibrations WHERE id = :id", kColumns));
    st.bind(":id", static_cast<int64_t>(id));
    if (!st.step()) return std::nullopt;
    return read_calibration(st);
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "reading a calibration");
  }
}

std::vector<CalibrationRecord> CalibrationRepository::list() {
  try {
    sql::Statement st = db_.prepare(fmt::format("SELECT {} FROM calibrations ORDER BY id DESC", kColumns));
    std::vector<CalibrationRecord> out;
    while (st.step()) out.push_back(read_calibration(st));
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing calibrations");
  }
}

std::optional<CalibrationRecord> CalibrationRepository::latest(CalibrationKind kind, const std::string& rig) {
  try {
    sql::Statement st =
        db_.prepare(fmt::format("SELECT {} FROM calibrations WHERE kind = :kind AND rig = :rig "
                                "ORDER BY id DESC LIMIT 1",
                                kColumns));
    st.bind(":kind", to_string(kind));
    st.bind(":rig", rig);
    if (!st.step()) return std::nullopt;
    return read_calibration(st);
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "looking up the latest calibration");
  }
}

}  // namespace palp::storage
