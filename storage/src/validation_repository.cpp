#include "palp/storage/validation_repository.hpp"

#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>

#include "palp/storage/repository.hpp"
#include "sqlite_errors.hpp"

namespace palp::storage {
namespace {

void bind_optional_id(SQLite::Statement& st, const char* name, const std::optional<std::int64_t>& id) {
  if (id) {
    st.bind(name, static_cast<int64_t>(*id));
  } else {
    st.bind(name);
  }
}

std::optional<std::int64_t> column_optional_id(const SQLite::Statement& st, const char* name) {
  const SQLite::Column c = st.getColumn(name);
  if (c.isNull()) return std::nullopt;
  return c.getInt64();
}

constexpr const char* kValidationColumns =
    "id, created_at, operator, software_version, config_text, plan_text, weights, "
    "kinematics_calibration_id, loadcells_calibration_id, model_kappa, model_theta_c_deg, repeats, "
    "error_mean_g, error_std_g, image_path";

ValidationRecord read_validation(const SQLite::Statement& st) {
  ValidationRecord r;
  r.id = st.getColumn("id").getInt64();
  r.created_at = st.getColumn("created_at").getString();
  r.operator_name = st.getColumn("operator").getString();
  r.software_version = st.getColumn("software_version").getString();
  r.config_text = st.getColumn("config_text").getString();
  r.plan_text = st.getColumn("plan_text").getString();
  r.weights = st.getColumn("weights").getString();
  r.kinematics_calibration_id = column_optional_id(st, "kinematics_calibration_id");
  r.loadcells_calibration_id = column_optional_id(st, "loadcells_calibration_id");
  r.model_kappa = st.getColumn("model_kappa").getDouble();
  r.model_theta_c_deg = st.getColumn("model_theta_c_deg").getDouble();
  r.repeats = st.getColumn("repeats").getInt();
  r.error_mean_g = st.getColumn("error_mean_g").getDouble();
  r.error_std_g = st.getColumn("error_std_g").getDouble();
  r.image_path = st.getColumn("image_path").getString();
  return r;
}

}  // namespace

ValidationRepository::ValidationRepository(Database& db) : db_(db) {}

std::int64_t ValidationRepository::store_validation(
    const ValidationRecord& v, const std::vector<ValidationRowRecord>& rows,
    const std::function<std::string(std::int64_t)>& image_path) {
  try {
    SQLite::Transaction txn(db_.sql(), SQLite::TransactionBehavior::IMMEDIATE);
    SQLite::Statement st(db_.sql(),
                         "INSERT INTO validations (created_at, operator, software_version, config_text, "
                         "plan_text, weights, kinematics_calibration_id, loadcells_calibration_id, "
                         "model_kappa, model_theta_c_deg, repeats, error_mean_g, error_std_g, image_path) "
                         "VALUES (:created_at, :operator, :software_version, :config_text, :plan_text, "
                         ":weights, :kinematics_calibration_id, :loadcells_calibration_id, :model_kappa, "
                         ":model_theta_c_deg, :repeats, :error_mean_g, :error_std_g, :image_path)");
    st.bind(":created_at", utc_now_iso8601());
    st.bind(":operator", v.operator_name);
    st.bind(":software_version", v.software_version);
    st.bind(":config_text", v.config_text);
    st.bind(":plan_text", v.plan_text);
    st.bind(":weights", v.weights);
    bind_optional_id(st, ":kinematics_calibration_id", v.kinematics_calibration_id);
    bind_optional_id(st, ":loadcells_calibration_id", v.loadcells_calibration_id);
    st.bind(":model_kappa", v.model_kappa);
    st.bind(":model_theta_c_deg", v.model_theta_c_deg);
    st.bind(":repeats", v.repeats);
    st.bind(":error_mean_g", v.error_mean_g);
    st.bind(":error_std_g", v.error_std_g);
    st.bind(":image_path", v.image_path);
    st.exec();
    const std::int64_t id = db_.sql().getLastInsertRowid();
    SQLite::Statement row(
        db_.sql(),
        "INSERT INTO validation_rows (validation_id, row_index, theta_deg, delta_deg, "
        "direction_deg, load_g, actual_x_g, actual_y_g, sensed_x_g, sensed_y_g, error_x_g, "
        "error_y_g, spread_x_g, spread_y_g) VALUES (:validation_id, :row_index, :theta_deg, "
        ":delta_deg, :direction_deg, :load_g, :actual_x_g, :actual_y_g, :sensed_x_g, "
        ":sensed_y_g, :error_x_g, :error_y_g, :spread_x_g, :spread_y_g)");
    for (const ValidationRowRecord& r : rows) {
      row.reset();
      row.bind(":validation_id", static_cast<int64_t>(id));
      row.bind(":row_index", r.row_index);
      row.bind(":theta_deg", r.theta_deg);
      row.bind(":delta_deg", r.delta_deg);
      row.bind(":direction_deg", r.direction_deg);
      row.bind(":load_g", r.load_g);
      row.bind(":actual_x_g", r.actual_x_g);
      row.bind(":actual_y_g", r.actual_y_g);
      row.bind(":sensed_x_g", r.sensed_x_g);
      row.bind(":sensed_y_g", r.sensed_y_g);
      row.bind(":error_x_g", r.error_x_g);
      row.bind(":error_y_g", r.error_y_g);
      row.bind(":spread_x_g", r.spread_x_g);
      row.bind(":spread_y_g", r.spread_y_g);
      row.exec();
    }
    if (image_path) {
      SQLite::Statement image(db_.sql(), "UPDATE validations SET image_path = :image_path WHERE id = :id");
      image.bind(":image_path", image_path(id));
      image.bind(":id", static_cast<int64_t>(id));
      image.exec();
    }
    txn.commit();
    return id;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "storing a validation");
  }
}

std::optional<ValidationRecord> ValidationRepository::get_validation(std::int64_t id) {
  try {
    SQLite::Statement st(db_.sql(),
                         std::string("SELECT ") + kValidationColumns +
                             ", (SELECT count(*) FROM validation_rows WHERE validation_id = validations.id) "
                             "AS row_count FROM validations WHERE id = :id");
    st.bind(":id", static_cast<int64_t>(id));
    if (!st.executeStep()) return std::nullopt;
    ValidationRecord r = read_validation(st);
    r.rows = st.getColumn("row_count").getInt();
    return r;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "reading a validation");
  }
}

std::vector<ValidationRowRecord> ValidationRepository::list_rows(std::int64_t validation_id) {
  try {
    SQLite::Statement st(db_.sql(),
                         "SELECT row_index, theta_deg, delta_deg, direction_deg, load_g, actual_x_g, "
                         "actual_y_g, sensed_x_g, sensed_y_g, error_x_g, error_y_g, spread_x_g, spread_y_g "
                         "FROM validation_rows WHERE validation_id = :id ORDER BY row_index");
    st.bind(":id", static_cast<int64_t>(validation_id));
    std::vector<ValidationRowRecord> out;
    while (st.executeStep()) {
      ValidationRowRecord r;
      r.row_index = st.getColumn("row_index").getInt();
      r.theta_deg = st.getColumn("theta_deg").getDouble();
      r.delta_deg = st.getColumn("delta_deg").getDouble();
      r.direction_deg = st.getColumn("direction_deg").getDouble();
      r.load_g = st.getColumn("load_g").getDouble();
      r.actual_x_g = st.getColumn("actual_x_g").getDouble();
      r.actual_y_g = st.getColumn("actual_y_g").getDouble();
      r.sensed_x_g = st.getColumn("sensed_x_g").getDouble();
      r.sensed_y_g = st.getColumn("sensed_y_g").getDouble();
      r.error_x_g = st.getColumn("error_x_g").getDouble();
      r.error_y_g = st.getColumn("error_y_g").getDouble();
      r.spread_x_g = st.getColumn("spread_x_g").getDouble();
      r.spread_y_g = st.getColumn("spread_y_g").getDouble();
      out.push_back(r);
    }
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "reading validation rows");
  }
}

std::vector<ValidationRecord> ValidationRepository::list_validations() {
  try {
    SQLite::Statement st(db_.sql(),
                         std::string("SELECT ") + kValidationColumns +
                             ", (SELECT count(*) FROM validation_rows WHERE validation_id = validations.id) "
                             "AS row_count FROM validations ORDER BY id DESC");
    std::vector<ValidationRecord> out;
    while (st.executeStep()) {
      ValidationRecord r = read_validation(st);
      r.rows = st.getColumn("row_count").getInt();
      out.push_back(std::move(r));
    }
    return out;
  } catch (const SQLite::Exception& e) {
    detail::rethrow_sqlite(e, db_.path().string(), "listing validations");
  }
}

}  // namespace palp::storage
