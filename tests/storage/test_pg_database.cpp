// The PostgreSQL backend's own promises: what it refuses before writing anything (a malformed
// URI, a password in it, a wrong password, an unreachable or silent server, a database of
// another application, a newer schema), one creation of a new schema however many open it at
// once, and the run lock as an advisory lock of the server.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "expect_throws_message.hpp"
#include "listening_socket.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/postgres/pg_database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"
#include "palp/storage/sqlite/sqlite_database.hpp"
#include "palp/storage/storage_error.hpp"
#include "pg_test_server.hpp"
#include "run_lock_contract.hpp"
#include "sql_query.hpp"
#include "wait_until.hpp"

namespace palp::storage {
namespace {

using ::palp::testing::PgScratchSchema;
using ::palp::testing::query_int;
using ::testing::HasSubstr;
using ::testing::Not;

NewScan small_scan() {
  NewScan s;
  s.config_text = "x = 1";
  s.software_version = "test";
  s.planned_points = 2;
  return s;
}

// Sets an environment variable for one test and restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(PgDatabase, BothBackendsStopAtTheSameSchemaVersion) {
  EXPECT_EQ(postgres::latest_schema_version(), latest_schema_version());
  EXPECT_EQ(sqlite::latest_schema_version(), latest_schema_version());
}

TEST(PgDatabase, ANewSchemaGetsTheMarkerAndTheCurrentVersion) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  Database db = Database::open(schema.uri());
  EXPECT_EQ(db.backend(), sql::Backend::kPostgres);
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  EXPECT_EQ(::palp::testing::query_text(db, "SELECT application FROM palpate_schema"), "palpate");
  EXPECT_EQ(query_int(db, "SELECT count(*) FROM palpate_schema"), 1);
  EXPECT_GT(schema.tables(), 10);
}

TEST(PgDatabase, ManyOpeningOneEmptySchemaAtOnceCreateItOnce) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  std::vector<std::thread> openers;
  openers.reserve(4);
  std::atomic<int> failures{0};
  for (int i = 0; i < 4; ++i) {
    openers.emplace_back([&] {
      try {
        Database db = Database::open(schema.uri());
      } catch (const StorageError&) {
        ++failures;
      }
    });
  }
  for (auto& t : openers) t.join();
  EXPECT_EQ(failures.load(), 0);
  Database db = Database::open(schema.uri());
  EXPECT_EQ(query_int(db, "SELECT count(*) FROM palpate_schema"), 1);
}

TEST(PgDatabase, AMalformedUriIsRefusedClearly) {
  PALP_EXPECT_THROWS_MESSAGE(Database::open("postgresql://127.0.0.1:notaport/db"), StorageError,
                             "not a valid PostgreSQL URI");
  PALP_EXPECT_THROWS_MESSAGE(Database::open("postgresql://127.0.0.1/db?no_such_option=1"), StorageError,
                             "not a valid PostgreSQL URI");
}

TEST(PgDatabase, APasswordInTheUriIsRefusedAndNeverShown) {
  for (const std::string uri : {"postgresql://ada:s3cr3t-marker@127.0.0.1:1/db",
                                "postgresql://ada@127.0.0.1:1/db?password=s3cr3t-marker"}) {
    try {
      Database::open(uri);
      ADD_FAILURE() << "opened";
    } catch (const StorageError& e) {
      EXPECT_THAT(std::string(e.what()), HasSubstr("a password in the URI is refused")) << e.what();
      EXPECT_THAT(std::string(e.what()), Not(HasSubstr("s3cr3t-marker"))) << e.what();
      EXPECT_THAT(e.path(), Not(HasSubstr("s3cr3t-marker")));
    }
  }
}

TEST(PgDatabase, AWrongPasswordIsRefusedWithoutShowingIt) {
  PALP_REQUIRE_PG_SERVER();
  const ScopedEnv password("PGPASSWORD", "wrong-password-marker");
  const std::string uri = "postgresql://palpate_pw@127.0.0.1:" + ::palp::testing::pg_port() + "/palpate_test";
  try {
    Database::open(uri);
    FAIL() << "opened with a wrong password";
  } catch (const StorageError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("password authentication failed")) << e.what();
    EXPECT_THAT(std::string(e.what()), Not(HasSubstr("wrong-password-marker"))) << e.what();
  }
}

TEST(PgDatabase, TheRightPasswordFromPgpasswordConnects) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  schema.exec("GRANT ALL ON SCHEMA " + schema.name() + " TO palpate_pw");
  const ScopedEnv password("PGPASSWORD", "right-password");
  const std::string uri = "postgresql://palpate_pw@127.0.0.1:" + ::palp::testing::pg_port() +
                          "/palpate_test?options=-csearch_path%3D" + schema.name();
  Database db = Database::open(uri);
  EXPECT_EQ(db.schema_version(), latest_schema_version());
}

TEST(PgDatabase, ARoleThatMayNotWriteIsRefusedBeforeAScanStarts) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;  // palpate_pw may look at it but not create in it
  schema.exec("GRANT USAGE ON SCHEMA " + schema.name() + " TO palpate_pw");
  const ScopedEnv password("PGPASSWORD", "right-password");
  const std::string uri = "postgresql://palpate_pw@127.0.0.1:" + ::palp::testing::pg_port() +
                          "/palpate_test?options=-csearch_path%3D" + schema.name();
  try {
    Database::check_writable(uri);
    FAIL() << "a role without CREATE passed the check";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kReadOnly);
    EXPECT_THAT(std::string(e.what()), HasSubstr("may not create tables")) << e.what();
  }
  // Created by its owner, the database is still not the reader's to write.
  { Database db = Database::open(schema.uri()); }
  schema.exec("GRANT SELECT ON ALL TABLES IN SCHEMA " + schema.name() + " TO palpate_pw");
  PALP_EXPECT_THROWS_MESSAGE(Database::check_writable(uri), StorageError, "may not store scans");
  Database reader = Database::open(uri, {.mode = OpenOptions::Mode::kRead});
  EXPECT_EQ(Repository(reader).list_scans().size(), 0u);
  // Given the right, it passes.
  schema.exec("GRANT INSERT, UPDATE ON ALL TABLES IN SCHEMA " + schema.name() + " TO palpate_pw");
  EXPECT_NO_THROW(Database::check_writable(uri));
}

TEST(PgDatabase, AnUnreachableServerNamesHostAndPort) {
  std::uint16_t port = 0;
  {
    const ::palp::testing::ListeningSocket closed_after;  // a port that was free a moment ago
    port = closed_after.port();
  }
  const std::string uri = "postgresql://ada@127.0.0.1:" + std::to_string(port) + "/db";
  PALP_EXPECT_THROWS_MESSAGE(Database::open(uri), StorageError,
                             "cannot connect to the PostgreSQL server 127.0.0.1:" + std::to_string(port));
  PALP_EXPECT_THROWS_MESSAGE(Database::check_writable(uri), StorageError, "cannot connect");
}

TEST(PgDatabase, ASilentServerTimesOut) {
  const ::palp::testing::ListeningSocket silent;  // accepts into its backlog, never answers
  const std::string uri =
      "postgresql://ada@127.0.0.1:" + std::to_string(silent.port()) + "/db?connect_timeout=2";
  PALP_EXPECT_THROWS_MESSAGE(Database::open(uri), StorageError, "timeout");
}

TEST(PgDatabase, ADatabaseOfAnotherApplicationIsLeftUntouched) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  schema.exec("CREATE TABLE " + schema.name() + ".orders (id INTEGER PRIMARY KEY, item TEXT)");
  for (const auto mode :
       {OpenOptions::Mode::kCreateOrMigrate, OpenOptions::Mode::kExisting, OpenOptions::Mode::kRead}) {
    PALP_EXPECT_THROWS_MESSAGE(Database::open(schema.uri(), {.mode = mode}), StorageError,
                               "a database of another application");
  }
  PALP_EXPECT_THROWS_MESSAGE(Database::check_writable(schema.uri()), StorageError,
                             "a database of another application");
  EXPECT_EQ(schema.tables(), 1);  // nothing written
}

TEST(PgDatabase, ANewerSchemaIsRefusedAndLeftUntouched) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  { Database db = Database::open(schema.uri()); }
  schema.exec("UPDATE " + schema.name() + ".palpate_schema SET version = 99");
  try {
    Database::open(schema.uri());
    FAIL() << "opened a newer schema";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kNewerVersion);
    EXPECT_THAT(std::string(e.what()), HasSubstr("schema version 99 is newer")) << e.what();
  }
  EXPECT_EQ(schema.query_int("SELECT version FROM " + schema.name() + ".palpate_schema"), 99);
}

TEST(PgDatabase, MigratesFromVersionNineKeepingScansWithoutARig) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  { Database db = Database::open(schema.uri()); }
  // Version 9 as its migration left it: no rig column, no index on it, no surface columns.
  const std::string s = schema.name();
  schema.exec("DROP INDEX " + s + ".scans_by_rig; ALTER TABLE " + s + ".scans DROP COLUMN rig; ALTER TABLE " +
              s + ".samples DROP COLUMN surface_z_mm, DROP COLUMN surface_sigma_mm; UPDATE " + s +
              ".palpate_schema SET version = 9");
  schema.exec("INSERT INTO " + s +
              ".scans (uuid, started_at, status, config_text, config_hash, software_version) VALUES ('u-9', "
              "'2026-12-01T00:00:00.000Z', 'complete', 'a = 9', 'h', '0.0.9')");
  Database db = Database::open(schema.uri(), {.mode = OpenOptions::Mode::kExisting});
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  EXPECT_EQ(schema.query_int("SELECT version FROM " + s + ".palpate_schema"), latest_schema_version());
  Repository repo(db);
  const auto old = repo.find_scan_by_uuid("u-9");
  ASSERT_TRUE(old.has_value());
  EXPECT_EQ(old->rig, "");
  NewScan scan = small_scan();
  scan.rig = "bench-2";
  const auto id = repo.create_scan(scan);
  EXPECT_EQ(repo.get_scan(id)->rig, "bench-2");
  EXPECT_EQ(repo.list_scans("bench-2").size(), 1u);
  EXPECT_EQ(schema.query_int("SELECT count(surface_z_mm) + count(surface_sigma_mm) FROM " + s + ".samples"),
            0)
      << "version 11's columns are there";
}

TEST(PgDatabase, AnEmptySchemaIsCreatedOnlyByAWriter) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  for (const auto mode : {OpenOptions::Mode::kExisting, OpenOptions::Mode::kRead}) {
    PALP_EXPECT_THROWS_MESSAGE(Database::open(schema.uri(), {.mode = mode}), StorageError,
                               "holds no palpate database yet");
  }
  EXPECT_NO_THROW(Database::check_writable(schema.uri()));
  EXPECT_EQ(schema.tables(), 0);
}

TEST(PgDatabase, AReadingConnectionWritesNothing) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  { Database db = Database::open(schema.uri()); }
  Database reader = Database::open(schema.uri(), {.mode = OpenOptions::Mode::kRead});
  EXPECT_TRUE(reader.read_only());
  Repository repo(reader);
  try {
    repo.create_scan(small_scan());
    FAIL() << "a reader stored a scan";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kReadOnly) << e.what();
  }
}

TEST(PgRunLock, OneHolderAtATimeNamedByPid) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  testing::expect_one_holder_at_a_time(schema.uri(), [] {
    // The same scan id in another schema is independent too.
    PgScratchSchema other;
    RunLockHolder who;
    EXPECT_TRUE(ScanRunLock::try_acquire(other.uri(), 1, &who));
  });
}

TEST(PgRunLock, ADeadHolderHoldsNothingOnceItsConnectionIsGone) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  const std::string& db = schema.uri();
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    RunLockHolder who;
    auto lock = ScanRunLock::try_acquire(db, 7, &who);
    const char byte = lock ? 'y' : 'n';
    [[maybe_unused]] const ssize_t n = ::write(ready[1], &byte, 1);
    ::pause();
    ::_exit(0);
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  ASSERT_EQ(byte, 'y');
  const auto held = ScanRunLock::holder(db, 7);
  ASSERT_TRUE(held);
  EXPECT_EQ(held->pid, static_cast<long>(child));
  RunLockHolder who;
  EXPECT_FALSE(ScanRunLock::try_acquire(db, 7, &who));
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  // The server drops the lock once it notices the connection closed.
  EXPECT_TRUE(::palp::testing::wait_until([&] { return !ScanRunLock::holder(db, 7); }));
  EXPECT_TRUE(ScanRunLock::try_acquire(db, 7, &who));
}

TEST(PgRunLock, LiveStatusShowsARunningScanWithoutItsHolderAsInterrupted) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  Database db = Database::open(schema.uri());
  Repository repo(db);
  const auto id = repo.create_scan(small_scan());
  const ScanRecord scan = *repo.get_scan(id);
  EXPECT_EQ(live_status(schema.uri(), scan), ScanStatus::kInterrupted);
  RunLockHolder who;
  auto lock = ScanRunLock::try_acquire(schema.uri(), id, &who);
  ASSERT_TRUE(lock);
  EXPECT_EQ(live_status(schema.uri(), scan), ScanStatus::kRunning);
}

}  // namespace
}  // namespace palp::storage
