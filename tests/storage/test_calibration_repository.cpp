// Calibration records: storing, reading, the latest of a kind for a rig, the migration that
// adds them to an older database, and the scans' calibration ids.

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <SQLiteCpp/Database.h>

#include "fixtures.hpp"
#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/sqlite/sqlite_database.hpp"
#include "palp/storage/storage_error.hpp"
#include "scratch_dir.hpp"
#include "storage_backends.hpp"

namespace palp::storage {
namespace {

using ::palp::testing::read_file;
using ::palp::testing::ScratchDir;
using ::testing::HasSubstr;

NewCalibration kinematics(const std::string& rig, double kappa) {
  NewCalibration c;
  c.kind = CalibrationKind::kKinematics;
  c.operator_name = "ana";
  c.software_version = "1.2.3";
  c.rig = rig;
  c.values_json = "{\"kappa\":" + std::to_string(kappa) + ",\"theta_c_deg\":15.2}";
  c.quality_json = "{\"rms_deg\":0.2,\"r_squared\":0.999}";
  c.measurements_json = "{\"poses\":[{\"desired_deg\":90,\"measured_deg\":90.1}]}";
  return c;
}

class CalibrationRepositoryTest : public ::palp::testing::OnBothBackends {};

TEST_P(CalibrationRepositoryTest, InsertedRecordReadsBackWhole) {
  Database db = Database::open(target("a.db"));
  CalibrationRepository repo(db);
  const std::int64_t id = repo.insert(kinematics("bench-1", 1.169));
  const auto got = repo.get(id);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->id, id);
  EXPECT_EQ(got->kind, CalibrationKind::kKinematics);
  EXPECT_EQ(got->operator_name, "ana");
  EXPECT_EQ(got->software_version, "1.2.3");
  EXPECT_EQ(got->rig, "bench-1");
  EXPECT_EQ(got->values_json, kinematics("bench-1", 1.169).values_json);
  EXPECT_EQ(got->quality_json, "{\"rms_deg\":0.2,\"r_squared\":0.999}");
  EXPECT_THAT(got->measurements_json, HasSubstr("measured_deg"));
  EXPECT_EQ(got->created_at.size(), 24u) << got->created_at;
  EXPECT_FALSE(repo.get(id + 1).has_value());
}

TEST_P(CalibrationRepositoryTest, LatestIsTheNewestOfThatKindForThatRig) {
  Database db = Database::open(target("a.db"));
  CalibrationRepository repo(db);
  const auto first = repo.insert(kinematics("bench-1", 1.1));
  const auto other_rig = repo.insert(kinematics("bench-2", 1.3));
  NewCalibration cells;
  cells.kind = CalibrationKind::kLoadCells;
  cells.software_version = "1";
  cells.rig = "bench-1";
  const auto cells_id = repo.insert(cells);
  EXPECT_EQ(repo.latest(CalibrationKind::kKinematics, "bench-1")->id, first);
  const auto second = repo.insert(kinematics("bench-1", 1.2));
  EXPECT_EQ(repo.latest(CalibrationKind::kKinematics, "bench-1")->id, second);
  EXPECT_EQ(repo.latest(CalibrationKind::kKinematics, "bench-2")->id, other_rig);
  EXPECT_EQ(repo.latest(CalibrationKind::kLoadCells, "bench-1")->id, cells_id);
  EXPECT_FALSE(repo.latest(CalibrationKind::kLoadCells, "bench-2").has_value());
  EXPECT_FALSE(repo.latest(CalibrationKind::kRegistration, "bench-1").has_value());
  const auto all = repo.list();
  ASSERT_EQ(all.size(), 4u);
  EXPECT_EQ(all.front().id, second);  // newest first
  EXPECT_EQ(all.back().id, first);
}

TEST_P(CalibrationRepositoryTest, InvalidJsonOrNoRigStoresNothing) {
  Database db = Database::open(target("a.db"));
  CalibrationRepository repo(db);
  NewCalibration bad = kinematics("bench-1", 1.0);
  bad.values_json = "{kappa: 1";
  try {
    repo.insert(bad);
    FAIL() << "invalid JSON stored";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kConstraint) << e.what();
  }
  NewCalibration no_rig = kinematics("", 1.0);
  EXPECT_THROW(repo.insert(no_rig), StorageError);
  EXPECT_TRUE(repo.list().empty());
}

TEST(CalibrationRepository, KindNamesRoundTripAndUnknownIsRefused) {
  for (const auto kind :
       {CalibrationKind::kKinematics, CalibrationKind::kLoadCells, CalibrationKind::kRegistration}) {
    EXPECT_EQ(calibration_kind_from_string(to_string(kind)), kind);
  }
  EXPECT_THROW(calibration_kind_from_string("gains"), std::invalid_argument);
}

TEST_P(CalibrationRepositoryTest, ScanKeepsTheCalibrationIdsItRanWith) {
  Database db = Database::open(target("a.db"));
  CalibrationRepository calibrations(db);
  Repository repo(db);
  const auto kin = calibrations.insert(kinematics("bench-1", 1.169));
  NewScan scan;
  scan.config_text = "x = 1";
  scan.kinematics_calibration_id = kin;
  const auto with = repo.create_scan(scan);
  const auto without = repo.create_scan(NewScan{});
  EXPECT_EQ(repo.get_scan(with)->kinematics_calibration_id, kin);
  EXPECT_FALSE(repo.get_scan(with)->loadcells_calibration_id.has_value());
  EXPECT_FALSE(repo.get_scan(without)->kinematics_calibration_id.has_value());
  // A calibration id that does not exist is refused (foreign key).
  NewScan dangling;
  dangling.loadcells_calibration_id = kin + 100;
  EXPECT_THROW(repo.create_scan(dangling), StorageError);
}

TEST(CalibrationRepository, VersionTwoDatabaseUpgradesKeepingItsScans) {
  ScratchDir dir;
  const auto path = dir / "v2.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, path.string(), 2);
    raw.exec(
        "INSERT INTO scans (uuid, started_at, status, config_text, config_hash, software_version) "
        "VALUES ('u-1', '2026-01-01T00:00:00.000Z', 'complete', 'a = 1', 'h', '0.0.1')");
  }
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  Repository repo(db);
  const auto scan = repo.get_scan(1);
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan->uuid, "u-1");
  EXPECT_FALSE(scan->kinematics_calibration_id.has_value());
  CalibrationRepository calibrations(db);
  EXPECT_TRUE(calibrations.list().empty());
  EXPECT_GT(calibrations.insert(kinematics("bench-1", 1.0)), 0);
}

TEST(CalibrationRepository, VersionTwoDatabaseOpenedReadOnlyIsRefusedAndLeftUntouched) {
  ScratchDir dir;
  const auto path = dir / "v2.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    raw.exec("PRAGMA journal_mode = DELETE");
    migrate(raw, path.string(), 2);
    raw.exec("PRAGMA application_id = 1346456656");
  }
  const std::string before = read_file(path);
  EXPECT_THROW((void)Database::open(path, {.mode = OpenOptions::Mode::kReadOnly}), StorageError);
  EXPECT_EQ(read_file(path), before);
}

TEST_P(CalibrationRepositoryTest, RegisteredScanKeepsItsRegistrationAndEachSamplesStagePosition) {
  Database db = Database::open(target("a.db"));
  CalibrationRepository calibrations(db);
  Repository repo(db);
  NewCalibration reg;
  reg.kind = CalibrationKind::kRegistration;
  reg.software_version = "1.2.3";
  reg.rig = "bench-1";
  reg.values_json = R"({"origin_mm":[95.0,40.0],"rotation_deg":180.0})";
  reg.quality_json = R"({"rms_mm":0.1,"residuals_mm":[0.1,0.1],"marks":2})";
  reg.measurements_json = R"({"theta_deg":60,"delta_deg":0,"marks":[]})";
  const auto id = calibrations.insert(reg);
  const auto back = calibrations.latest(CalibrationKind::kRegistration, "bench-1");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->id, id);
  EXPECT_EQ(back->values_json, reg.values_json);
  EXPECT_EQ(back->measurements_json, reg.measurements_json);

  NewScan scan;
  scan.config_text = "x = 1";
  scan.registration_calibration_id = id;
  const auto with = repo.create_scan(scan);
  EXPECT_EQ(repo.get_scan(with)->registration_calibration_id, id);
  EXPECT_FALSE(repo.get_scan(repo.create_scan(NewScan{}))->registration_calibration_id.has_value());
  SampleRecord s;
  s.scan_id = with;
  s.x_mm = 20.0;
  s.y_mm = 17.5;
  s.stage_x_mm = 75.0;
  s.stage_y_mm = 22.5;
  repo.insert_sample(s);
  const auto samples = repo.list_samples(with);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_DOUBLE_EQ(samples[0].x_mm, 20.0);
  EXPECT_DOUBLE_EQ(samples[0].stage_x_mm, 75.0);
  EXPECT_DOUBLE_EQ(samples[0].stage_y_mm, 22.5);
  NewScan dangling;
  dangling.registration_calibration_id = id + 100;
  EXPECT_THROW(repo.create_scan(dangling), StorageError);
}

TEST(CalibrationRepository, VersionFourDatabaseUpgradesWithItsSamplesInStageCoordinates) {
  ScratchDir dir;
  const auto path = dir / "v4.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, path.string(), 4);
    raw.exec(
        "INSERT INTO scans (uuid, started_at, status, config_text, config_hash, software_version) "
        "VALUES ('u-1', '2026-01-01T00:00:00.000Z', 'complete', 'a = 1', 'h', '0.0.1')");
    raw.exec(
        "INSERT INTO samples (scan_id, ix, iy, x_mm, y_mm, probe_order, recorded_at) "
        "VALUES (1, 0, 0, 10.0, 12.0, 0, '2026-01-01T00:00:01.000Z')");
  }
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  Repository repo(db);
  const auto scan = repo.get_scan(1);
  ASSERT_TRUE(scan.has_value());
  EXPECT_FALSE(scan->registration_calibration_id.has_value());
  const auto samples = repo.list_samples(1);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_DOUBLE_EQ(samples[0].x_mm, 10.0);
  EXPECT_TRUE(std::isnan(samples[0].stage_x_mm));  // unregistered: x_mm is the stage's
  EXPECT_TRUE(std::isnan(samples[0].stage_y_mm));
}

PALP_ON_BOTH_BACKENDS(CalibrationRepositoryTest);

}  // namespace
}  // namespace palp::storage
