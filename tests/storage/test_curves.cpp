// Force-indentation curves: stored with their sample in one transaction, read back, exported
// joined with their samples; a database from before curves keeps working.

#include <cmath>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <SQLiteCpp/Database.h>

#include "expect_throws_message.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/sqlite/sqlite_database.hpp"
#include "scratch_dir.hpp"
#include "sql_query.hpp"
#include "storage_backends.hpp"

namespace palp::storage {
namespace {

using ::palp::testing::ScratchDir;

std::int64_t new_scan(Repository& repo) {
  NewScan scan;
  scan.config_text = "a = 1";
  scan.software_version = "test";
  return repo.create_scan(scan);
}

std::vector<CurveReadingRecord> curve(int n, double z0_mm) {
  std::vector<CurveReadingRecord> out;
  for (int i = 0; i < n; ++i) {
    CurveReadingRecord r;
    r.time_s = 10.0 + 0.0125 * i;
    r.stage_z_mm = z0_mm + 0.025 * i;
    r.tau_g = {100.0 + i, 101.0 + i, 99.0 - i};
    r.normal_force_n = 0.002 * i;
    out.push_back(r);
  }
  return out;
}

SampleRecord fitted_sample(std::int64_t scan_id, int ix, int order) {
  SampleRecord s;
  s.scan_id = scan_id;
  s.ix = ix;
  s.iy = 0;
  s.x_mm = ix;
  s.y_mm = 0.0;
  s.contact_z_mm = 23.5;
  s.contact_sigma_mm = 0.02;
  s.modulus_kpa = 91.5;
  s.baseline_n = -0.003;
  s.fit_rms_n = 0.009;
  s.probe_order = order;
  return s;
}

class CurvesTest : public ::palp::testing::OnBothBackends {};

TEST_P(CurvesTest, AreStoredWithTheirSampleAndReadBackInOrder) {
  Database db = Database::open(target("c.db"));
  Repository repo(db);
  const std::int64_t scan = new_scan(repo);
  const auto c0 = curve(40, 23.25);
  const std::int64_t id0 = repo.insert_sample(fitted_sample(scan, 0, 0), c0);
  const std::int64_t id1 = repo.insert_sample(fitted_sample(scan, 1, 1), curve(3, 24.0));
  const std::int64_t id2 = repo.insert_sample(fitted_sample(scan, 2, 2));  // no curve

  const auto back = repo.list_curve(id0);
  ASSERT_EQ(back.size(), c0.size());
  for (std::size_t i = 0; i < c0.size(); ++i) {
    EXPECT_DOUBLE_EQ(back[i].time_s, c0[i].time_s);
    EXPECT_DOUBLE_EQ(back[i].stage_z_mm, c0[i].stage_z_mm);
    EXPECT_EQ(back[i].tau_g, c0[i].tau_g);
    EXPECT_DOUBLE_EQ(back[i].normal_force_n, c0[i].normal_force_n);
  }
  EXPECT_EQ(repo.list_curve(id1).size(), 3u);
  EXPECT_TRUE(repo.list_curve(id2).empty());

  const auto samples = repo.list_samples(scan);
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[0].contact_method, "fit");
  EXPECT_DOUBLE_EQ(samples[0].modulus_kpa, 91.5);
  EXPECT_DOUBLE_EQ(samples[0].contact_sigma_mm, 0.02);
  EXPECT_DOUBLE_EQ(samples[0].baseline_n, -0.003);
  EXPECT_DOUBLE_EQ(samples[0].fit_rms_n, 0.009);

  const auto joined = repo.list_scan_curves(scan);
  ASSERT_EQ(joined.size(), 43u);
  EXPECT_EQ(joined.front().sample_id, id0);
  EXPECT_EQ(joined.front().ix, 0);
  EXPECT_DOUBLE_EQ(joined.front().contact_z_mm, 23.5);
  EXPECT_EQ(joined.back().sample_id, id1);
  EXPECT_DOUBLE_EQ(joined.back().reading.stage_z_mm, 24.05);
}

TEST_P(CurvesTest, ANonFiniteReadingStoresNeitherTheSampleNorItsCurve) {
  Database db = Database::open(target("c.db"));
  Repository repo(db);
  const std::int64_t scan = new_scan(repo);
  auto bad = curve(10, 23.0);
  bad[7].normal_force_n = NAN;
  PALP_EXPECT_THROWS_MESSAGE(repo.insert_sample(fitted_sample(scan, 0, 0), bad), std::invalid_argument,
                             "a curve reading is not finite");
  EXPECT_EQ(repo.count_samples(scan), 0);
  EXPECT_EQ(::palp::testing::query_int(db, "SELECT count(*) FROM curve_readings"), 0);
  // The point can be stored afterwards: nothing of the failed insert is left.
  repo.insert_sample(fitted_sample(scan, 0, 0), curve(10, 23.0));
  EXPECT_EQ(repo.count_samples(scan), 1);
}

TEST_P(CurvesTest, AContactMethodOtherThanFitOrThresholdIsRefused) {
  Database db = Database::open(target("c.db"));
  Repository repo(db);
  const std::int64_t scan = new_scan(repo);
  SampleRecord s = fitted_sample(scan, 0, 0);
  s.contact_method = "guess";
  PALP_EXPECT_THROWS_MESSAGE(repo.insert_sample(s), std::invalid_argument,
                             "contact_method must be 'fit' or 'threshold', got 'guess'");
  EXPECT_EQ(repo.count_samples(scan), 0);
}

TEST_P(CurvesTest, DeletingAScanDeletesItsCurves) {
  Database db = Database::open(target("c.db"));
  Repository repo(db);
  const std::int64_t scan = new_scan(repo);
  repo.insert_sample(fitted_sample(scan, 0, 0), curve(5, 23.0));
  db.connection().exec("DELETE FROM scans WHERE id = " + std::to_string(scan));
  EXPECT_EQ(::palp::testing::query_int(db, "SELECT count(*) FROM curve_readings"), 0);
}

// A database from before curves (version 7): its samples read as threshold contacts without a
// modulus or a curve, and new samples with curves go in beside them.
TEST(Curves, ADatabaseFromBeforeCurvesKeepsItsSamplesAndTakesCurves) {
  ScratchDir dir;
  const auto path = dir / "v7.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, path.string(), 7);
    raw.exec(
        "INSERT INTO scans (uuid, started_at, status, config_text, config_hash, software_version) "
        "VALUES ('u-7', '2026-11-01T00:00:00.000Z', 'complete', 'a = 7', 'h', '0.0.7')");
    raw.exec(
        "INSERT INTO samples (scan_id, ix, iy, x_mm, contact_z_mm, stiffness_n_per_mm, probe_order, "
        "recorded_at) "
        "VALUES (1, 0, 0, 10.0, 23.2, 0.29, 0, '2026-11-01T00:00:01.000Z')");
  }
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  Repository repo(db);
  const auto old = repo.list_samples(1);
  ASSERT_EQ(old.size(), 1u);
  EXPECT_EQ(old[0].contact_method, "threshold");
  EXPECT_DOUBLE_EQ(old[0].stiffness_n_per_mm, 0.29);
  EXPECT_TRUE(std::isnan(old[0].modulus_kpa));
  EXPECT_TRUE(repo.list_curve(old[0].id).empty());
  const std::int64_t id = repo.insert_sample(fitted_sample(1, 1, 1), curve(4, 23.0));
  EXPECT_EQ(repo.list_curve(id).size(), 4u);
}

PALP_ON_BOTH_BACKENDS(CurvesTest);

}  // namespace
}  // namespace palp::storage
