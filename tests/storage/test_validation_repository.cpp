// Validations are stored whole, with their rows, in one transaction; the calibration ids are
// NULL when none was in force and must name stored calibrations otherwise; a database of the previous version gains the tables.

#include <gtest/gtest.h>

#include <SQLiteCpp/Database.h>

#include <stdexcept>

#include "fixtures.hpp"
#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/sqlite/sqlite_database.hpp"
#include "palp/storage/storage_error.hpp"
#include "palp/storage/validation_repository.hpp"
#include "scratch_dir.hpp"
#include "sql_query.hpp"
#include "storage_backends.hpp"

namespace palp::storage {
namespace {

using ::palp::testing::ScratchDir;

ValidationRecord example_validation() {
  ValidationRecord v;
  v.operator_name = "ada";
  v.software_version = "0.1.0";
  v.config_text = "[robot]\nkappa = 1.169\n";
  v.plan_text = "Table IV";
  v.weights = "sim";
  v.model_kappa = 1.169;
  v.model_theta_c_deg = 15.21;
  v.repeats = 3;
  v.error_mean_g = 0.05;
  v.error_std_g = 0.2;
  return v;
}

std::vector<ValidationRowRecord> example_rows() {
  std::vector<ValidationRowRecord> rows(2);
  rows[0] = {0, 60, 0, -3.8, 5.4, 5.39, -0.36, 5.5, -0.3, -0.11, -0.06, 0.1, 0.2};
  rows[1] = {1, 60, 0, -3.8, 15.4, 15.37, -1.02, 15.2, -1.1, 0.17, 0.08, 0.3, 0.1};
  return rows;
}

int64_t count(Database& db, const char* table) {
  return ::palp::testing::query_int(db, std::string("SELECT count(*) FROM ") + table);
}

class ValidationRepositoryTest : public ::palp::testing::OnBothBackends {};

TEST_P(ValidationRepositoryTest, StoresAndReadsAValidationWithItsRows) {
  Database db = Database::open(target("v.db"));
  ValidationRepository repo(db);
  const std::int64_t id = repo.store_validation(
      example_validation(), example_rows(),
      [](std::int64_t new_id) { return "validation_" + std::to_string(new_id) + ".png"; });
  const auto v = repo.get_validation(id);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->image_path, "validation_" + std::to_string(id) + ".png");
  EXPECT_EQ(v->rows, 2);
  EXPECT_EQ(v->repeats, 3);
  EXPECT_DOUBLE_EQ(v->model_theta_c_deg, 15.21);
  EXPECT_FALSE(v->kinematics_calibration_id.has_value());
  EXPECT_FALSE(v->loadcells_calibration_id.has_value());
  EXPECT_FALSE(v->created_at.empty());
  const auto rows = repo.list_rows(id);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[1].load_g, 15.4);
  EXPECT_DOUBLE_EQ(rows[1].sensed_y_g, -1.1);
  EXPECT_DOUBLE_EQ(rows[0].spread_y_g, 0.2);
  EXPECT_TRUE(::palp::testing::query_int(db, "SELECT kinematics_calibration_id IS NULL FROM validations"));

  CalibrationRepository calibrations(db);
  NewCalibration kinematics;
  kinematics.kind = CalibrationKind::kKinematics;
  kinematics.software_version = "0.1.0";
  kinematics.rig = "bench";
  NewCalibration cells = kinematics;
  cells.kind = CalibrationKind::kLoadCells;
  const std::int64_t kinematics_id = calibrations.insert(kinematics);
  const std::int64_t cells_id = calibrations.insert(cells);
  ValidationRecord with_ids = example_validation();
  with_ids.kinematics_calibration_id = kinematics_id;
  with_ids.loadcells_calibration_id = cells_id;
  const std::int64_t second = repo.store_validation(with_ids, example_rows());
  EXPECT_EQ(repo.get_validation(second)->kinematics_calibration_id, kinematics_id);
  EXPECT_EQ(repo.get_validation(second)->loadcells_calibration_id, cells_id);
  const auto list = repo.list_validations();
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].id, second);  // newest first

  // A calibration that is not in the database is refused, and nothing of it is stored.
  ValidationRecord unknown = example_validation();
  unknown.kinematics_calibration_id = cells_id + 100;
  EXPECT_THROW(repo.store_validation(unknown, example_rows()), StorageError);
  EXPECT_EQ(repo.list_validations().size(), 2u);
}

TEST_P(ValidationRepositoryTest, AFailureWhilePlacingTheImageStoresNothing) {
  Database db = Database::open(target("v.db"));
  ValidationRepository repo(db);
  EXPECT_THROW(
      repo.store_validation(example_validation(), example_rows(),
                            [](std::int64_t) -> std::string { throw std::runtime_error("disk full"); }),
      std::runtime_error);
  EXPECT_EQ(count(db, "validations"), 0);
  EXPECT_EQ(count(db, "validation_rows"), 0);
  // A duplicate row index breaks the unique key: nothing of the validation stays either.
  auto rows = example_rows();
  rows[1].row_index = 0;
  EXPECT_THROW(repo.store_validation(example_validation(), rows), StorageError);
  EXPECT_EQ(count(db, "validations"), 0);
}

TEST(ValidationRepository, AVersionTwoDatabaseGainsTheTables) {
  ScratchDir dir;
  const auto path = dir / "old.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, path.string(), 2);
    raw.exec(
        "INSERT INTO scans (uuid, started_at, status, config_text, config_hash, software_version) "
        "VALUES ('u-1', '2026-01-01T00:00:00.000Z', 'complete', 'a = 1', 'h', '0.0.1')");
  }
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  EXPECT_EQ(count(db, "scans"), 1);
  ValidationRepository repo(db);
  EXPECT_TRUE(repo.list_validations().empty());
  EXPECT_GT(repo.store_validation(example_validation(), example_rows()), 0);
}

PALP_ON_BOTH_BACKENDS(ValidationRepositoryTest);

}  // namespace
}  // namespace palp::storage
