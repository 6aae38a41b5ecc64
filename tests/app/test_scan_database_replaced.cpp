// The database is the file it was: a file moved over the scan's database, or the database
// removed, while `palpate scan` runs makes it stop as on a database failure (the tip
// retracted, exit 4, "the database file was replaced or removed"), and nothing is written
// into the file now at the path. The real palpate binary on the in-process simulator.

#include <chrono>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <SQLiteCpp/Database.h>

#include "scoped_lock_dir.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"

namespace palp::cli {
namespace {

namespace fs = std::filesystem;
using testing::Child;
using ::testing::HasSubstr;
using testing::ScratchDir;
using testing::stored_samples;

// fixtures/test_kill_resume.toml: 60 points on a scaled clock, a few seconds of wall time.
const std::string kConfig = std::string(PALP_FIXTURES_DIR) + "/test_kill_resume.toml";

// Another SQLite file, closed, as another session would leave it.
void make_other_database(const std::string& path) {
  SQLite::Database other(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
  other.exec("CREATE TABLE notes (text TEXT)");
  other.exec("INSERT INTO notes VALUES ('the other file')");
}

// Starts the scan and returns once it has committed `samples` samples (or has ended).
void wait_for_samples(Child& scan, const std::string& db, std::size_t samples) {
  while (scan.wait_for(std::chrono::milliseconds(10)) == -1) {
    if (!testing::scan_status(db, 1).empty() && stored_samples(db, 1).size() >= samples) return;
  }
}

TEST(ScanDatabaseReplaced, AFileMovedOverTheDatabaseMidScanIsLeftAsItIsAndTheScanExits4) {
  ScratchDir dir;
  const palp::testing::ScopedLockDir locks(dir.file("locks"));
  const std::string db = dir.file("scan.db");
  const std::string other = dir.file("other.db");
  make_other_database(other);
  const std::string other_bytes = testing::read_file(other);
  Child scan({PALP_PALPATE_EXE, "scan", "--config", kConfig, "--db", db, "--no-map", "--quiet"},
             dir.file("scan.out"), dir.file("scan.err"));
  wait_for_samples(scan, db, 2);
  ASSERT_TRUE(scan.running()) << "the scan ended before the file was replaced";
  fs::rename(other, db);
  const int code = scan.wait_for(std::chrono::seconds(60));
  const std::string err = testing::read_file(dir.file("scan.err"));
  EXPECT_EQ(code, 4) << err;
  EXPECT_THAT(err, HasSubstr("the database file was replaced or removed"));
  EXPECT_THAT(testing::read_file(dir.file("scan.out")), ::testing::Not(HasSubstr("complete")));
  EXPECT_EQ(testing::read_file(db), other_bytes);
  // No -wal or -shm of the scan is left beside it to be replayed into it by the next reader.
  EXPECT_FALSE(fs::exists(db + "-wal"));
  EXPECT_FALSE(fs::exists(db + "-shm"));
  // And it still opens as the file it is.
  SQLite::Database check(db, SQLite::OPEN_READONLY);
  EXPECT_EQ(check.execAndGet("SELECT text FROM notes").getString(), "the other file");
  EXPECT_EQ(check.execAndGet("PRAGMA quick_check").getString(), "ok");
}

TEST(ScanDatabaseReplaced, TheDatabaseRemovedMidScanExits4AndIsNotMadeAgain) {
  ScratchDir dir;
  const palp::testing::ScopedLockDir locks(dir.file("locks"));
  const std::string db = dir.file("scan.db");
  Child scan({PALP_PALPATE_EXE, "scan", "--config", kConfig, "--db", db, "--no-map", "--quiet"},
             dir.file("scan.out"), dir.file("scan.err"));
  wait_for_samples(scan, db, 2);
  ASSERT_TRUE(scan.running()) << "the scan ended before the file was removed";
  fs::remove(db);
  const int code = scan.wait_for(std::chrono::seconds(60));
  const std::string err = testing::read_file(dir.file("scan.err"));
  EXPECT_EQ(code, 4) << err;
  EXPECT_THAT(err, HasSubstr("the database file was replaced or removed"));
  EXPECT_FALSE(fs::exists(db));
}

}  // namespace
}  // namespace palp::cli
