#include "palp/storage/validation_repository.hpp"

#include "palp/storage/repository.hpp"
#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/error.hpp"
#include "refusal_codes.hpp"

namespace palp::storage {
namespace {

void bind_optional_id(sql::Statement& st, const char* name, const std::optional<std::int64_t>& id) {
  if (id) {
    st.bind(name, static_cast<int64_t>(*id));
  } else {
    st.bind_null(name);
  }
}

std::optional<std::int64_t> column_optional_id(const sql::Statement& st, const char* name) {
  const sql::Column c = st.column(name);
  if (c.is_null()) return std::nullopt;
  return c.int64();
}

constexpr const char* kValidationColumns =
    "id, created_at, operator, software_version, config_text, plan_text, weights, "
    "kinematics_calibration_id, loadcells_calibration_id, model_kappa, model_theta_c_deg, repeats, "
    "error_mean_g, error_std_g, image_path";

ValidationRecord read_validation(const sql::Statement& st) {
  ValidationRecord r;
  r.id = st.column("id").int64();
  r.created_at = st.column("created_at").text();
  r.operator_name = st.column("operator").text();
  r.software_version = st.column("software_version").text();
  r.config_text = st.column("config_text").text();
  r.plan_text = st.column("plan_text").text();
  r.weights = st.column("weights").text();
  r.kinematics_calibration_id = column_optional_id(st, "kinematics_calibration_id");
  r.loadcells_calibration_id = column_optional_id(st, "loadcells_calibration_id");
  r.model_kappa = st.column("model_kappa").real();
  r.model_theta_c_deg = st.column("model_theta_c_deg").real();
  r.repeats = st.column("repeats").int32();
  r.error_mean_g = st.column("error_mean_g").real();
  r.error_std_g = st.column("error_std_g").real();
  r.image_path = st.column("image_path").text();
  return r;
}

}  // namespace

ValidationRepository::ValidationRepository(Database& db) : db_(db) {}

std::int64_t ValidationRepository::store_validation(
    const ValidationRecord& v, const std::vector<ValidationRowRecord>& rows,
    const std::function<std::string(std::int64_t)>& image_path) {
  try {
    sql::Transaction txn(db_.connection());
    sql::Statement st = db_.prepare(
        "INSERT INTO validations (created_at, operator, software_version, config_text, "
        "plan_text, weights, kinematics_calibration_id, loadcells_calibration_id, "
        "model_kappa, model_theta_c_deg, repeats, error_mean_g, error_std_g, image_path) "
        "VALUES (:created_at, :operator, :software_version, :config_text, :plan_text, "
        ":weights, :kinematics_calibration_id, :loadcells_calibration_id, :model_kappa, "
        ":model_theta_c_deg, :repeats, :error_mean_g, :error_std_g, :image_path) RETURNING id");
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
    const std::int64_t id = st.insert_id();
    sql::Statement row = db_.prepare(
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
      sql::Statement image = db_.prepare("UPDATE validations SET image_path = :image_path WHERE id = :id");
      image.bind(":image_path", image_path(id));
      image.bind(":id", static_cast<int64_t>(id));
      image.exec();
    }
    txn.commit();
    return id;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "storing a validation");
  }
}

std::optional<ValidationRecord> ValidationRepository::get_validation(std::int64_t id) {
  try {
    sql::Statement st =
        db_.prepare(std::string("SELECT ") + kValidationColumns +
                    ", (SELECT count(*) FROM validation_rows WHERE validation_id = validations.id) "
                    "AS row_count FROM validations WHERE id = :id");
    st.bind(":id", static_cast<int64_t>(id));
    if (!st.step()) return std::nullopt;
    ValidationRecord r = read_validation(st);
    r.rows = st.column("row_count").int32();
    return r;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "reading a validation");
  }
}

std::vector<ValidationRowRecord> ValidationRepository::list_rows(std::int64_t validation_id) {
  try {
    sql::Statement st = db_.prepare(
        "SELECT row_index, theta_deg, delta_deg, direction_deg, load_g, actual_x_g, "
        "actual_y_g, sensed_x_g, sensed_y_g, error_x_g, error_y_g, spread_x_g, spread_y_g "
        "FROM validation_rows WHERE validation_id = :id ORDER BY row_index");
    st.bind(":id", static_cast<int64_t>(validation_id));
    std::vector<ValidationRowRecord> out;
    while (st.step()) {
      ValidationRowRecord r;
      r.row_index = st.column("row_index").int32();
      r.theta_deg = st.column("theta_deg").real();
      r.delta_deg = st.column("delta_deg").real();
      r.direction_deg = st.column("direction_deg").real();
      r.load_g = st.column("load_g").real();
      r.actual_x_g = st.column("actual_x_g").real();
      r.actual_y_g = st.column("actual_y_g").real();
      r.sensed_x_g = st.column("sensed_x_g").real();
      r.sensed_y_g = st.column("sensed_y_g").real();
      r.error_x_g = st.column("error_x_g").real();
      r.error_y_g = st.column("error_y_g").real();
      r.spread_x_g = st.column("spread_x_g").real();
      r.spread_y_g = st.column("spread_y_g").real();
      out.push_back(r);
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "reading validation rows");
  }
}

std::vector<ValidationRecord> ValidationRepository::list_validations() {
  try {
    sql::Statement st =
        db_.prepare(std::string("SELECT ") + kValidationColumns +
                    ", (SELECT count(*) FROM validation_rows WHERE validation_id = validations.id) "
                    "AS row_count FROM validations ORDER BY id DESC");
    std::vector<ValidationRecord> out;
    while (st.step()) {
      ValidationRecord r = read_validation(st);
      r.rows = st.column("row_count").int32();
      out.push_back(std::move(r));
    }
    return out;
  } catch (const sql::Error& e) {
    sql::rethrow(e, db_.name(), "listing validations");
  }
}

}  // namespace palp::storage
