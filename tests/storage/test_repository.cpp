// Scans, samples (one per grid point, committed per call), events, maps and peaks.

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <regex>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/hash.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/sql/error.hpp"
#include "palp/storage/storage_error.hpp"
#include "scratch_dir.hpp"
#include "sql_query.hpp"
#include "storage_backends.hpp"

namespace palp::storage {
namespace {

using ::testing::HasSubstr;

NewScan example_scan() {
  NewScan s;
  s.operator_name = "ada";
  s.sample_name = "strip A";
  s.notes = "first try";
  s.strategy = "raster";
  s.config_text = "[region]\norigin_mm = [0, 0]\n";
  s.software_version = "0.1.0";
  s.planned_points = 12;
  return s;
}

SampleRecord example_sample(std::int64_t scan_id, int ix, int iy, std::int64_t order) {
  SampleRecord s;
  s.scan_id = scan_id;
  s.ix = ix;
  s.iy = iy;
  s.x_mm = 10.0 + ix;
  s.y_mm = 20.0 + iy;
  s.contact_z_mm = -3.25;
  s.depth_mm = 0.5;
  s.tau_before_g = {1.0, 2.0, 3.0};
  s.tau_contact_g = {11.0, -12.0, 13.0};
  s.theta_l_rad = 1.2;
  s.delta_rad = -0.3;
  s.force_n = {0.1, 0.2, 0.0};
  s.normal_force_n = 0.15 + 0.01 * ix;
  s.stiffness_n_per_mm = s.normal_force_n / 0.5;
  s.residual = 1e-4;
  s.flags = 0;
  s.probe_order = order;
  s.strategy = "raster";
  s.started_s = 1.5 * static_cast<double>(order);
  s.finished_s = 1.5 * static_cast<double>(order) + 1.0;
  return s;
}

class RepositoryTest : public ::palp::testing::OnBothBackends {};

TEST_P(RepositoryTest, CreateScanStoresEverythingAsRunning) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  const auto scan = repo.get_scan(id);
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan->status, ScanStatus::kRunning);
  EXPECT_EQ(scan->operator_name, "ada");
  EXPECT_EQ(scan->sample_name, "strip A");
  EXPECT_EQ(scan->notes, "first try");
  EXPECT_EQ(scan->config_text, example_scan().config_text);
  EXPECT_EQ(scan->config_hash, config_hash(example_scan().config_text));
  EXPECT_EQ(scan->software_version, "0.1.0");
  EXPECT_EQ(scan->planned_points, 12);
  EXPECT_TRUE(scan->finished_at.empty());
  EXPECT_TRUE(std::regex_match(
      scan->uuid, std::regex("[0-9a-f]{8}-[0-9a-f]{4}-4[0-9a-f]{3}-[89ab][0-9a-f]{3}-[0-9a-f]{12}")))
      << scan->uuid;
  EXPECT_TRUE(std::regex_match(scan->started_at, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)")))
      << scan->started_at;
  const auto by_uuid = repo.find_scan_by_uuid(scan->uuid);
  ASSERT_TRUE(by_uuid.has_value());
  EXPECT_EQ(by_uuid->id, id);
  EXPECT_FALSE(repo.get_scan(id + 100).has_value());
}

TEST_P(RepositoryTest, SetStatusSetsAndClearsFinishedTime) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  repo.set_status(id, ScanStatus::kInterrupted);
  EXPECT_EQ(repo.get_scan(id)->status, ScanStatus::kInterrupted);
  EXPECT_FALSE(repo.get_scan(id)->finished_at.empty());
  repo.set_status(id, ScanStatus::kRunning);  // resumed
  EXPECT_TRUE(repo.get_scan(id)->finished_at.empty());
  repo.set_status(id, ScanStatus::kComplete);
  EXPECT_EQ(repo.get_scan(id)->status, ScanStatus::kComplete);
  try {
    repo.set_status(id + 7, ScanStatus::kFailed);
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kNoSuchRecord);
  }
}

TEST_P(RepositoryTest, StatusCheckConstraintRejectsUnknownStatus) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  EXPECT_THROW(db.connection().exec("UPDATE scans SET status = 'paused' WHERE id = " + std::to_string(id)),
               sql::Error);
}

TEST_P(RepositoryTest, SampleRoundTripsEveryField) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  SampleRecord in = example_sample(id, 2, 1, 5);
  in.flags = sample_flags::kSafetyLimit | sample_flags::kHighResidual;
  in.strategy = "adaptive";
  repo.insert_sample(in);
  const auto out = repo.list_samples(id);
  ASSERT_EQ(out.size(), 1u);
  const SampleRecord& s = out[0];
  EXPECT_GT(s.id, 0);
  EXPECT_EQ(s.scan_id, id);
  EXPECT_EQ(s.ix, 2);
  EXPECT_EQ(s.iy, 1);
  EXPECT_DOUBLE_EQ(s.x_mm, in.x_mm);
  EXPECT_DOUBLE_EQ(s.y_mm, in.y_mm);
  EXPECT_DOUBLE_EQ(s.contact_z_mm, in.contact_z_mm);
  EXPECT_DOUBLE_EQ(s.depth_mm, in.depth_mm);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(s.tau_before_g[i], in.tau_before_g[i]);
    EXPECT_DOUBLE_EQ(s.tau_contact_g[i], in.tau_contact_g[i]);
    EXPECT_DOUBLE_EQ(s.force_n[i], in.force_n[i]);
  }
  EXPECT_DOUBLE_EQ(s.theta_l_rad, in.theta_l_rad);
  EXPECT_DOUBLE_EQ(s.delta_rad, in.delta_rad);
  EXPECT_DOUBLE_EQ(s.normal_force_n, in.normal_force_n);
  EXPECT_DOUBLE_EQ(s.stiffness_n_per_mm, in.stiffness_n_per_mm);
  EXPECT_DOUBLE_EQ(s.residual, in.residual);
  EXPECT_EQ(s.flags, in.flags);
  EXPECT_EQ(s.probe_order, 5);
  EXPECT_EQ(s.strategy, "adaptive");
  EXPECT_DOUBLE_EQ(s.started_s, in.started_s);
  EXPECT_DOUBLE_EQ(s.finished_s, in.finished_s);
  EXPECT_FALSE(s.recorded_at.empty());
}

TEST_P(RepositoryTest, MissingMeasurementsAreNullAndReadBackAsNaN) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  SampleRecord s;
  s.scan_id = id;
  s.ix = 0;
  s.iy = 0;
  s.flags = sample_flags::kNoContact;
  repo.insert_sample(s);
  EXPECT_EQ(::palp::testing::query_int(db, "SELECT count(*) FROM samples WHERE stiffness_n_per_mm IS NULL"),
            1);
  const auto back = repo.list_samples(id);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_TRUE(std::isnan(back[0].stiffness_n_per_mm));
  EXPECT_TRUE(std::isnan(back[0].tau_contact_g[2]));
  EXPECT_EQ(back[0].flags, sample_flags::kNoContact);
}

TEST_P(RepositoryTest, DuplicateGridPointFailsLoudlyAndStoresNothing) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  repo.insert_sample(example_sample(id, 4, 2, 0));
  try {
    repo.insert_sample(example_sample(id, 4, 2, 1));
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kDuplicate);
    if (on_sqlite()) {
      EXPECT_EQ(e.sqlite_code(), SQLITE_CONSTRAINT);
      EXPECT_EQ(e.sqlite_extended_code(), SQLITE_CONSTRAINT_UNIQUE);
    } else {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("SQLSTATE 23505"));
    }
    EXPECT_THAT(std::string(e.what()), HasSubstr("(4, 2)")) << e.what();
  }
  EXPECT_EQ(repo.count_samples(id), 1);
  // The same grid point in another scan is fine.
  const auto other = repo.create_scan(example_scan());
  EXPECT_NO_THROW(repo.insert_sample(example_sample(other, 4, 2, 0)));
}

TEST_P(RepositoryTest, SampleForUnknownScanViolatesForeignKey) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  try {
    repo.insert_sample(example_sample(42, 0, 0, 0));
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kConstraint);
    if (on_sqlite()) {
      EXPECT_EQ(e.sqlite_extended_code(), SQLITE_CONSTRAINT_FOREIGNKEY);
    } else {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("SQLSTATE 23503"));
    }
  }
  EXPECT_EQ(::palp::testing::query_int(db, "SELECT count(*) FROM samples"), 0);
}

TEST_P(RepositoryTest, DeletingAScanCascadesToItsRows) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  repo.insert_sample(example_sample(id, 0, 0, 0));
  repo.log_event(id, EventLevel::kInfo, "start", "hello");
  MapRecord map;
  map.scan_id = id;
  map.image_path = "m.png";
  repo.store_map(map, {PeakRecord{.rank = 1}});
  db.connection().exec("DELETE FROM scans WHERE id = " + std::to_string(id));
  for (const char* table : {"samples", "events", "maps", "peaks"}) {
    EXPECT_EQ(::palp::testing::query_int(db, std::string("SELECT count(*) FROM ") + table), 0) << table;
  }
}

TEST_P(RepositoryTest, SamplesListInProbeOrderAndCompletedPointsSorted) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  // Serpentine-like order: (0,0) (1,0) (1,1) (0,1)
  repo.insert_sample(example_sample(id, 1, 1, 2));
  repo.insert_sample(example_sample(id, 0, 0, 0));
  repo.insert_sample(example_sample(id, 0, 1, 3));
  repo.insert_sample(example_sample(id, 1, 0, 1));
  const auto samples = repo.list_samples(id);
  ASSERT_EQ(samples.size(), 4u);
  for (std::size_t i = 0; i < samples.size(); ++i) EXPECT_EQ(samples[i].probe_order, static_cast<int>(i));
  const auto done = repo.completed_points(id);
  const std::vector<GridIndex> expected = {{0, 0}, {0, 1}, {1, 0}, {1, 1}};
  EXPECT_EQ(done, expected);
}

TEST_P(RepositoryTest, EachInsertIsCommittedWhenItReturns) {
  const std::string path = target("a.db");
  Database db = Database::open(path);
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  Database reader = Database::open(path, {.mode = OpenOptions::Mode::kRead});
  for (int i = 0; i < 3; ++i) {
    repo.insert_sample(example_sample(id, i, 0, i));
    // A second connection only sees committed data.
    EXPECT_EQ(::palp::testing::query_int(reader, "SELECT count(*) FROM samples"), i + 1);
  }
}

TEST_P(RepositoryTest, SamplesSurviveKillNine) {
  const std::string path = target("a.db");
  std::int64_t id = 0;
  {
    Database db = Database::open(path);
    Repository repo(db);
    id = repo.create_scan(example_scan());
  }
  constexpr int kInserted = 25;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child stores samples and dies without closing anything.
    Database db = Database::open(path);
    Repository repo(db);
    for (int i = 0; i < kInserted; ++i) repo.insert_sample(example_sample(id, i % 5, i / 5, i));
    ::kill(::getpid(), SIGKILL);
    ::_exit(0);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  Repository repo(db);
  EXPECT_EQ(repo.count_samples(id), kInserted);
  std::set<GridIndex> unique;
  for (const auto& p : repo.completed_points(id)) unique.insert(p);
  EXPECT_EQ(unique.size(), static_cast<std::size_t>(kInserted));
}

TEST_P(RepositoryTest, ListScansNewestFirstWithSampleCounts) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto a = repo.create_scan(example_scan());
  const auto b = repo.create_scan(example_scan());
  repo.insert_sample(example_sample(a, 0, 0, 0));
  repo.insert_sample(example_sample(a, 1, 0, 1));
  repo.insert_sample(example_sample(b, 0, 0, 0));
  const auto list = repo.list_scans();
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].scan.id, b);
  EXPECT_EQ(list[0].sample_count, 1);
  EXPECT_EQ(list[1].scan.id, a);
  EXPECT_EQ(list[1].sample_count, 2);
  EXPECT_NE(list[0].scan.uuid, list[1].scan.uuid);
}

TEST_P(RepositoryTest, EachScanKeepsItsRigAndTheListingFiltersByRig) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  NewScan on_a = example_scan();
  on_a.rig = "rig-a";
  NewScan on_b = example_scan();
  on_b.rig = "rig-b";
  const auto a1 = repo.create_scan(on_a);
  const auto b1 = repo.create_scan(on_b);
  const auto a2 = repo.create_scan(on_a);
  EXPECT_EQ(repo.get_scan(b1)->rig, "rig-b");
  EXPECT_EQ(repo.find_scan_by_uuid(repo.get_scan(a1)->uuid)->rig, "rig-a");
  const auto only_a = repo.list_scans("rig-a");
  ASSERT_EQ(only_a.size(), 2u);
  EXPECT_EQ(only_a[0].scan.id, a2);
  EXPECT_EQ(only_a[1].scan.id, a1);
  EXPECT_EQ(only_a[0].scan.rig, "rig-a");
  EXPECT_EQ(repo.list_scans("rig-b").size(), 1u);
  EXPECT_TRUE(repo.list_scans("rig-c").empty());
  EXPECT_EQ(repo.list_scans().size(), 3u);
}

TEST_P(RepositoryTest, EventsAreLoggedInOrder) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  repo.log_event(id, EventLevel::kInfo, "start", "scan started");
  repo.log_event(id, EventLevel::kWarning, "safety_limit", "force 310 g at (3, 4)");
  repo.log_event(std::nullopt, EventLevel::kDebug, "note", "not tied to a scan");
  const auto events = repo.list_events(id);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, "start");
  EXPECT_EQ(events[1].level, EventLevel::kWarning);
  EXPECT_EQ(events[1].message, "force 310 g at (3, 4)");
  EXPECT_EQ(events[1].scan_id, id);
  EXPECT_FALSE(events[0].time.empty());
  EXPECT_THROW(repo.log_event(id + 9, EventLevel::kInfo, "x", "y"), StorageError);
}

TEST_P(RepositoryTest, MapsAndPeaksRoundTrip) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  MapRecord map;
  map.scan_id = id;
  map.resolution_mm = 0.1;
  map.image_path = "/tmp/map.png";
  map.grid_csv_path = "/tmp/map.csv";
  map.grid_raw_path = "/tmp/map.f32";
  std::vector<PeakRecord> peaks = {
      {.rank = 1,
       .x_mm = 10.5,
       .y_mm = 12.0,
       .stiffness_n_per_mm = 0.9,
       .prominence_n_per_mm = 0.5,
       .area_mm2 = 30.0,
       .diameter_mm = 6.2},
      {.rank = 2,
       .x_mm = 40.0,
       .y_mm = 12.5,
       .stiffness_n_per_mm = 0.8,
       .prominence_n_per_mm = 0.4,
       .area_mm2 = 20.0,
       .diameter_mm = 5.0},
  };
  const auto map_id = repo.store_map(map, peaks);
  const auto maps = repo.list_maps(id);
  ASSERT_EQ(maps.size(), 1u);
  EXPECT_EQ(maps[0].id, map_id);
  EXPECT_EQ(maps[0].kind, "stiffness");
  EXPECT_DOUBLE_EQ(maps[0].resolution_mm, 0.1);
  EXPECT_EQ(maps[0].image_path, "/tmp/map.png");
  EXPECT_EQ(maps[0].grid_csv_path, "/tmp/map.csv");
  EXPECT_EQ(maps[0].grid_raw_path, "/tmp/map.f32");
  EXPECT_FALSE(maps[0].created_at.empty());
  const auto back = repo.list_peaks(map_id);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].rank, 1);
  EXPECT_DOUBLE_EQ(back[0].x_mm, 10.5);
  EXPECT_DOUBLE_EQ(back[1].diameter_mm, 5.0);
  EXPECT_DOUBLE_EQ(back[1].area_mm2, 20.0);
}

TEST_P(RepositoryTest, MapWithDuplicatePeakRankStoresNothing) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(example_scan());
  MapRecord map;
  map.scan_id = id;
  map.image_path = "m.png";
  EXPECT_THROW(repo.store_map(map, {PeakRecord{.rank = 1}, PeakRecord{.rank = 1}}), StorageError);
  EXPECT_TRUE(repo.list_maps(id).empty());  // the transaction rolled back
}

TEST(Hash, Fnv1aMatchesPublishedVectors) {
  // Test vectors from the FNV reference (Landon Curt Noll).
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(config_hash("a"), "fnv1a64:af63dc4c8601ec8c");
  EXPECT_NE(config_hash("a = 1\n"), config_hash("a = 2\n"));
}

PALP_ON_BOTH_BACKENDS(RepositoryTest);

}  // namespace
}  // namespace palp::storage
