// Opening, schema, migrations, and refusing files that are not ours.

#include <sqlite3.h>

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <SQLiteCpp/Database.h>

#include "fixtures.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/sqlite/sqlite_database.hpp"
#include "palp/storage/storage_error.hpp"
#include "scratch_dir.hpp"
#include "sql_query.hpp"

namespace palp::storage {
namespace {

using ::palp::testing::read_file;
using ::palp::testing::ScratchDir;
using ::palp::testing::write_file;
using ::testing::HasSubstr;

int pragma(SQLite::Database& db, const std::string& name) { return db.execAndGet("PRAGMA " + name).getInt(); }
int pragma(Database& db, const std::string& name) {
  return static_cast<int>(::palp::testing::query_int(db, "PRAGMA " + name));
}

std::string sqlite_string(Database& db, const std::string& sql) {
  return ::palp::testing::query_text(db, sql);
}

bool has_table(SQLite::Database& db, const std::string& name) {
  SQLite::Statement st(db, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?");
  st.bind(1, name);
  st.executeStep();
  return st.getColumn(0).getInt() == 1;
}

bool has_table(Database& db, const std::string& name) {
  sql::Statement st = db.prepare("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?");
  st.bind(1, name);
  st.step();
  return st.column(0).int64() == 1;
}

// Builds a database, closes it (so its WAL is checkpointed into the main file) and
// returns the main file's bytes.
std::string make_closed_database(const std::filesystem::path& path) {
  {
    Database db = Database::open(path);
    Repository repo(db);
    NewScan scan;
    scan.config_text = "x = 1";
    repo.create_scan(scan);
  }
  return read_file(path);
}

TEST(Database, NewFileHasCurrentSchemaWalForeignKeysAndApplicationId) {
  ScratchDir dir;
  Database db = Database::open(dir / "a.db");
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  EXPECT_EQ(latest_schema_version(), 11);
  EXPECT_EQ(sqlite_string(db, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(pragma(db, "foreign_keys"), 1);
  EXPECT_EQ(pragma(db, "application_id"), kApplicationId);
  EXPECT_GT(pragma(db, "busy_timeout"), 0);
  for (const char* table : {"scans", "samples", "events", "maps", "peaks", "calibrations", "validations",
                            "surface_contacts", "scan_lines", "readings"}) {
    EXPECT_TRUE(has_table(db, table)) << table;
  }
}

TEST(Database, BusyTimeoutComesFromOptions) {
  ScratchDir dir;
  OpenOptions options;
  options.busy_timeout = std::chrono::milliseconds(1234);
  Database db = Database::open(dir / "a.db", options);
  EXPECT_EQ(pragma(db, "busy_timeout"), 1234);
}

TEST(Database, ReopeningKeepsDataAndVersion) {
  ScratchDir dir;
  const auto path = dir / "a.db";
  make_closed_database(path);
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  Repository repo(db);
  EXPECT_EQ(repo.list_scans().size(), 1u);
  EXPECT_EQ(db.schema_version(), latest_schema_version());
}

TEST(Database, MigratesFromVersionOneKeepingData) {
  ScratchDir dir;
  const auto path = dir / "old.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, path.string(), 1);
    ASSERT_EQ(pragma(raw, "user_version"), 1);
    ASSERT_FALSE(has_table(raw, "maps"));
    raw.exec(
        "INSERT INTO scans (uuid, started_at, status, config_text, config_hash, software_version) "
        "VALUES ('u-1', '2026-01-01T00:00:00.000Z', 'interrupted', 'a = 1', 'h', '0.0.1')");
    raw.exec(
        "INSERT INTO samples (scan_id, ix, iy, stiffness_n_per_mm, probe_order, recorded_at) "
        "VALUES (1, 3, 4, 0.25, 0, '2026-01-01T00:00:01.000Z')");
  }
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  EXPECT_TRUE(has_table(db, "maps"));
  EXPECT_TRUE(has_table(db, "peaks"));
  EXPECT_TRUE(has_table(db, "validations"));
  EXPECT_TRUE(has_table(db, "validation_rows"));
  Repository repo(db);
  const auto scan = repo.get_scan(1);
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan->uuid, "u-1");
  EXPECT_EQ(scan->status, ScanStatus::kInterrupted);
  const auto samples = repo.list_samples(1);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].ix, 3);
  EXPECT_DOUBLE_EQ(samples[0].stiffness_n_per_mm, 0.25);
  EXPECT_TRUE(std::isnan(samples[0].depth_mm));  // NULL reads back as missing
}

TEST(Database, MigratesFromVersionFiveKeepingScansAndAddingContinuousTables) {
  ScratchDir dir;
  const auto path = dir / "v5.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, path.string(), 5);
    ASSERT_EQ(pragma(raw, "user_version"), 5);
    ASSERT_FALSE(has_table(raw, "scan_lines"));
    raw.exec(
        "INSERT INTO scans (uuid, started_at, status, config_text, config_hash, software_version) "
        "VALUES ('u-5', '2026-06-01T00:00:00.000Z', 'interrupted', 'a = 5', 'h', '0.0.5')");
    raw.exec(
        "INSERT INTO samples (scan_id, ix, iy, x_mm, stage_x_mm, probe_order, recorded_at) "
        "VALUES (1, 2, 1, 10.5, 70.5, 0, '2026-06-01T00:00:01.000Z')");
  }
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  for (const char* table : {"surface_contacts", "scan_lines", "readings"}) {
    EXPECT_TRUE(has_table(db, table)) << table;
  }
  EXPECT_EQ(
      sqlite_string(db, "SELECT name FROM sqlite_master WHERE type = 'index' AND tbl_name = 'readings'"),
      "readings_by_line");
  Repository repo(db);
  const auto scans = repo.list_scans();
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(scans[0].scan.uuid, "u-5");
  EXPECT_EQ(scans[0].scan.status, ScanStatus::kInterrupted);
  EXPECT_EQ(scans[0].sample_count, 1);
  EXPECT_EQ(scans[0].reading_count, 0);
  const auto samples = repo.list_samples(1);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_DOUBLE_EQ(samples[0].stage_x_mm, 70.5);
  // The migrated file takes lines for its old scan.
  LineRecord line;
  line.scan_id = 1;
  ReadingRecord reading;
  reading.time_s = reading.x_mm = reading.y_mm = 1.0;
  reading.stage_x_mm = reading.stage_y_mm = reading.stage_z_mm = 2.0;
  reading.tau_g = {3.0, 3.0, 3.0};
  reading.force_n = {4.0, 4.0, 4.0};
  reading.normal_force_n = reading.friction_force_n = reading.residual = 5.0;
  repo.insert_line(line, {reading});
  EXPECT_EQ(repo.count_readings(1), 1);
}

TEST(Database, MigrateRejectsTargetOutsideKnownVersions) {
  ScratchDir dir;
  SQLite::Database raw((dir / "a.db").string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
  EXPECT_THROW(migrate(raw, "a.db", latest_schema_version() + 1), std::invalid_argument);
  EXPECT_THROW(migrate(raw, "a.db", -1), std::invalid_argument);
}

TEST(Database, EmptyExistingFileBecomesADatabase) {
  ScratchDir dir;
  const auto path = dir / "empty.db";
  write_file(path, "");
  Database db = Database::open(path);
  EXPECT_EQ(db.schema_version(), latest_schema_version());
}

TEST(Database, MissingFileWithExistingModeIsNotFoundAndNotCreated) {
  ScratchDir dir;
  const auto path = dir / "nope.db";
  try {
    Database::open(path, {.mode = OpenOptions::Mode::kExisting});
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kNotFound);
    EXPECT_EQ(e.path(), path.string());
    EXPECT_EQ(e.sqlite_code(), SQLITE_CANTOPEN);
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Database, MigratesFromVersionSixKeepingAWholeStoredRegistration) {
  ScratchDir dir;
  const auto path = dir / "v6.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, path.string(), 6);
    ASSERT_EQ(pragma(raw, "user_version"), 6);
    raw.exec(
        "INSERT INTO scans (uuid, started_at, status, strategy, config_text, config_hash, software_version) "
        "VALUES ('u-6', '2026-11-01T00:00:00.000Z', 'interrupted', 'continuous', 'a = 6', 'h', '0.0.6')");
    raw.exec(
        "INSERT INTO surface_contacts (scan_id, point_order, ix, iy, x_mm, y_mm, stage_x_mm, stage_y_mm, "
        "contact_z_mm) VALUES (1, 0, 0, 0, 10, 10, 10, 10, 23.5), (1, 1, 1, 0, 20, 10, 20, 10, NULL)");
  }
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  Repository repo(db);
  const auto contacts = repo.list_surface_contacts(1);
  ASSERT_EQ(contacts.size(), 2u);
  EXPECT_DOUBLE_EQ(contacts[0].contact_z_mm, 23.5);
  EXPECT_TRUE(std::isnan(contacts[1].contact_z_mm));
  EXPECT_TRUE(contacts[0].recorded_at.empty()) << "version 6 kept no commit time";
  SurfaceContactRecord next;
  next.point_order = 2;
  next.ix = 2;
  next.x_mm = next.y_mm = next.stage_x_mm = next.stage_y_mm = 30.0;
  repo.insert_surface_contact(1, next);
  EXPECT_FALSE(repo.list_surface_contacts(1)[2].recorded_at.empty());
}

TEST(Database, MigratesFromVersionNineKeepingScansWithoutARig) {
  ScratchDir dir;
  const auto path = dir / "v9.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, path.string(), 9);
    ASSERT_EQ(pragma(raw, "user_version"), 9);
    raw.exec(
        "INSERT INTO scans (uuid, started_at, status, config_text, config_hash, software_version) "
        "VALUES ('u-9', '2026-12-01T00:00:00.000Z', 'complete', 'a = 9', 'h', '0.0.9')");
  }
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  Repository repo(db);
  const auto old = repo.find_scan_by_uuid("u-9");
  ASSERT_TRUE(old.has_value());
  EXPECT_EQ(old->rig, "") << "which rig ran a scan stored before version 10 is not known";
  NewScan scan;
  scan.rig = "bench-2";
  scan.config_text = "a = 10";
  const auto id = repo.create_scan(scan);
  EXPECT_EQ(repo.get_scan(id)->rig, "bench-2");
  ASSERT_EQ(repo.list_scans("bench-2").size(), 1u);
  EXPECT_EQ(repo.list_scans("").size(), 1u);
}

TEST(Database, NewerVersionIsRefusedAndFileLeftByteIdentical) {
  ScratchDir dir;
  const auto path = dir / "new.db";
  make_closed_database(path);
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE);
    raw.exec("PRAGMA user_version = 99");
  }
  const std::string before = read_file(path);
  try {
    Database::open(path);
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kNewerVersion);
    EXPECT_EQ(e.path(), path.string());
    EXPECT_THAT(std::string(e.what()), HasSubstr("99")) << e.what();
  }
  EXPECT_EQ(read_file(path), before);
}

TEST(Database, TextFileIsNotADatabaseAndLeftByteIdentical) {
  ScratchDir dir;
  const auto path = dir / "notes.txt";
  const std::string text = "these are my notes, not a database\n";
  write_file(path, text);
  try {
    Database::open(path);
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kNotADatabase);
    EXPECT_EQ(e.sqlite_code(), SQLITE_NOTADB);
    EXPECT_EQ(e.path(), path.string());
  }
  EXPECT_EQ(read_file(path), text);
}

TEST(Database, ForeignSqliteFileIsRefusedAndLeftByteIdentical) {
  ScratchDir dir;
  const auto path = dir / "other.db";
  {
    SQLite::Database raw(path.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    raw.exec("CREATE TABLE accounts (id INTEGER PRIMARY KEY, name TEXT)");
    raw.exec("INSERT INTO accounts (name) VALUES ('alice')");
  }
  const std::string before = read_file(path);
  try {
    Database::open(path);
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kNotADatabase);
  }
  EXPECT_EQ(read_file(path), before);
}

TEST(Database, MalformedFileIsCorruptAndLeftByteIdentical) {
  ScratchDir dir;
  const auto path = dir / "bad.db";
  std::string bytes = make_closed_database(path);
  const std::size_t page = 4096;
  ASSERT_GT(bytes.size(), 3 * page);
  // Keep the 100-byte header (so it still looks like ours) and smash the table pages.
  for (std::size_t i = page; i < bytes.size(); ++i) bytes[i] = static_cast<char>(0xA5);
  write_file(path, bytes);
  try {
    Database::open(path);
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kCorrupt) << e.what();
    EXPECT_EQ(e.path(), path.string());
  }
  EXPECT_EQ(read_file(path), bytes);
}

TEST(Database, LockedFileGivesLockedErrorWithBusyCodeAndIsLeftByteIdentical) {
  ScratchDir dir;
  const auto path = dir / "locked.db";
  const std::string before = make_closed_database(path);
  SQLite::Database holder(path.string(), SQLite::OPEN_READWRITE);
  holder.exec("BEGIN EXCLUSIVE");
  OpenOptions options;
  options.busy_timeout = std::chrono::milliseconds(50);
  try {
    Database::open(path, options);
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kLocked) << e.what();
    EXPECT_EQ(e.sqlite_code(), SQLITE_BUSY);
    EXPECT_EQ(e.path(), path.string());
  }
  holder.exec("ROLLBACK");
  EXPECT_EQ(read_file(path), before);
}

TEST(Database, ReadOnlyModeRefusesWrites) {
  ScratchDir dir;
  const auto path = dir / "a.db";
  make_closed_database(path);
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kReadOnly});
  EXPECT_TRUE(db.read_only());
  Repository repo(db);
  EXPECT_EQ(repo.list_scans().size(), 1u);
  EXPECT_THROW(repo.create_scan(NewScan{}), StorageError);
}

}  // namespace
}  // namespace palp::storage

namespace palp::storage {
namespace {

// Copies a database in the middle of a write transaction that has spilled pages to the main
// file: the copy has a hot journal, as a process killed there would leave. `application_id` 0
// is a file killed while being created.
void make_hot_journal_copy(const std::filesystem::path& source, const std::filesystem::path& copy,
                           int application_id) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(source.string().c_str(), &db), SQLITE_OK);
  const std::string setup = "PRAGMA journal_mode = DELETE; PRAGMA cache_size = 2; PRAGMA application_id = " +
                            std::to_string(application_id) + "; CREATE TABLE before_crash (x);";
  ASSERT_EQ(
      sqlite3_exec(
          db, application_id == 0 ? "PRAGMA journal_mode = DELETE; PRAGMA cache_size = 2;" : setup.c_str(),
          nullptr, nullptr, nullptr),
      SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "BEGIN; CREATE TABLE t (b); "
                         "WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < 400) "
                         "INSERT INTO t SELECT randomblob(600) FROM n;",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  std::filesystem::path journal = source;
  journal += "-journal";
  ASSERT_TRUE(std::filesystem::exists(journal));
  std::filesystem::path copy_journal = copy;
  copy_journal += "-journal";
  std::filesystem::copy_file(source, copy);
  std::filesystem::copy_file(journal, copy_journal);
  sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(db);
}

TEST(Database, FileKilledWhileBeingCreatedIsRolledBackAndCreated) {
  ScratchDir dir;
  make_hot_journal_copy(dir / "live.db", dir / "crashed.db", 0);
  ASSERT_GT(std::filesystem::file_size(dir / "crashed.db"), 0u);
  // Read-only commands see an empty file rather than failing on the journal...
  OpenOptions read_only;
  read_only.mode = OpenOptions::Mode::kReadOnly;
  try {
    (void)Database::open(dir / "crashed.db", read_only);
    FAIL() << "an empty file opened as a palpate database";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kNotADatabase) << e.what();
    EXPECT_THAT(std::string(e.what()), HasSubstr("an empty file")) << e.what();
  }
  // ...and a writing command creates the database.
  Database db = Database::open(dir / "crashed.db");
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  EXPECT_FALSE(std::filesystem::exists(dir / "crashed.db-journal"));
}

TEST(Database, HotJournalOfAForeignFileIsLeftAlone) {
  ScratchDir dir;
  make_hot_journal_copy(dir / "live.db", dir / "foreign.db", 0x12345678);
  const std::string before = read_file(dir / "foreign.db");
  EXPECT_THROW((void)Database::open(dir / "foreign.db"), StorageError);
  EXPECT_EQ(read_file(dir / "foreign.db"), before);
  EXPECT_TRUE(std::filesystem::exists(dir / "foreign.db-journal"));
}

TEST(Database, MigrationFromVersionZeroIsOneTransaction) {
  ScratchDir dir;
  SQLite::Database raw((dir / "a.db").string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
  raw.exec("CREATE TABLE scans (oops)");  // the first step's CREATE TABLE scans fails
  raw.exec("PRAGMA user_version = 0");
  EXPECT_THROW(migrate(raw, (dir / "a.db").string(), latest_schema_version()), StorageError);
  EXPECT_EQ(pragma(raw, "user_version"), 0);
  EXPECT_FALSE(has_table(raw, "samples"));  // nothing of the failed migration stayed
}

NewScan two_point_scan() {
  NewScan scan;
  scan.config_text = "[region]\n";
  scan.planned_points = 2;
  return scan;
}

TEST(Database, ALentStatementIsResetAndUnboundWhenItsLoanEnds) {
  ScratchDir dir;
  Database db = Database::open(dir / "a.db");
  Repository repo(db);
  repo.create_scan(two_point_scan());
  {
    sql::StatementLoan count = db.cached("SELECT count(*) FROM scans");
    ASSERT_TRUE(count->step());  // left on its row: the loan's end must reset it
    EXPECT_EQ(count->column(0).int64(), 1);
  }
  repo.create_scan(two_point_scan());
  {
    sql::StatementLoan count = db.cached("SELECT count(*) FROM scans");
    ASSERT_TRUE(count->step()) << "the statement was not reset";
    EXPECT_EQ(count->column(0).int64(), 2);
  }
  {
    sql::StatementLoan is_null = db.cached("SELECT ?1 IS NULL");
    is_null->bind(1, 7);
    ASSERT_TRUE(is_null->step());
    EXPECT_EQ(is_null->column(0).int64(), 0);
  }
  sql::StatementLoan is_null = db.cached("SELECT ?1 IS NULL");
  ASSERT_TRUE(is_null->step());
  EXPECT_EQ(is_null->column(0).int64(), 1) << "the last loan's binding was left behind";
}

TEST(Database, AFailedInsertOnALentStatementHoldsNoLockAndTheNextInsertWorks) {
  ScratchDir dir;
  Database db = Database::open(dir / "a.db");
  Repository repo(db);
  const auto id = repo.create_scan(two_point_scan());
  SampleRecord s;
  s.scan_id = id;
  s.stiffness_n_per_mm = 0.3;
  repo.insert_sample(s);
  EXPECT_THROW(repo.insert_sample(s), StorageError);  // the same grid point again
  // Another process's connection, which would give up at once on a lock still held.
  SQLite::Database other((dir / "a.db").string(), SQLite::OPEN_READWRITE, 0);
  EXPECT_NO_THROW(other.exec("BEGIN IMMEDIATE; COMMIT;"));
  s.ix = 1;
  EXPECT_NO_THROW(repo.insert_sample(s));
  EXPECT_EQ(repo.count_samples(id), 2);
}

}  // namespace
}  // namespace palp::storage
