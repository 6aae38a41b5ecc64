// The database is the file it was: once its name leads to another file (moved over it) or to
// none (removed), every commit is refused, and the file now at the name is never written.

#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/storage_error.hpp"
#include "scratch_dir.hpp"

namespace palp::storage {
namespace {

namespace fs = std::filesystem;
using ::palp::testing::ScratchDir;
using ::testing::HasSubstr;

NewScan a_scan() {
  NewScan s;
  s.operator_name = "ada";
  s.sample_name = "strip A";
  s.strategy = "raster";
  s.config_text = "[region]\n";
  s.software_version = "0.1.0";
  s.planned_points = 4;
  return s;
}

// A closed palpate database with one scan of its own, as another session would leave it.
void make_other_database(const std::string& path) {
  Database other = Database::open(path);
  Repository repo(other);
  repo.create_scan(a_scan());
}

void expect_replaced(Repository& repo, std::int64_t scan_id) {
  try {
    repo.log_event(scan_id, EventLevel::kInfo, "test", "after the file changed");
    ADD_FAILURE() << "a commit went through after the file changed";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kReplaced);
    EXPECT_THAT(e.what(), HasSubstr("the database file was replaced or removed"));
  }
}

TEST(DatabaseIdentity, AFileMovedOverTheDatabaseIsNeverWritten) {
  ScratchDir dir;
  const std::string path = dir.file("scan.db");
  const std::string other = dir.file("other.db");
  make_other_database(other);
  const std::string other_bytes = ::palp::testing::read_file(other);
  {
    Database db = Database::open(path);
    Repository repo(db);
    const std::int64_t id = repo.create_scan(a_scan());
    EXPECT_TRUE(db.is_same_file());
    fs::rename(other, path);
    EXPECT_FALSE(db.is_same_file());
    expect_replaced(repo, id);
    expect_replaced(repo, id);  // and every commit after
  }
  // Closed now: the replacement is as it was, with no -wal of the scan's beside it to be
  // replayed into it, and it opens as the database it is.
  EXPECT_EQ(::palp::testing::read_file(path), other_bytes);
  EXPECT_FALSE(fs::exists(path + "-wal"));
  EXPECT_FALSE(fs::exists(path + "-shm"));
  Database reopened = Database::open(path, {OpenOptions::Mode::kExisting});
  Repository repo(reopened);
  EXPECT_EQ(repo.list_scans().size(), 1u);
}

TEST(DatabaseIdentity, ARemovedDatabaseTakesNoMoreCommits) {
  ScratchDir dir;
  const std::string path = dir.file("scan.db");
  Database db = Database::open(path);
  Repository repo(db);
  const std::int64_t id = repo.create_scan(a_scan());
  fs::remove(path);
  EXPECT_FALSE(db.is_same_file());
  expect_replaced(repo, id);
  EXPECT_FALSE(fs::exists(path));
}

TEST(DatabaseIdentity, ASecondNameOfTheSameFileChangesNothing) {
  ScratchDir dir;
  const std::string path = dir.file("scan.db");
  Database db = Database::open(path);
  Repository repo(db);
  const std::int64_t id = repo.create_scan(a_scan());
  fs::create_hard_link(path, dir.file("also.db"));
  EXPECT_TRUE(db.is_same_file());
  EXPECT_GT(repo.log_event(id, EventLevel::kInfo, "test", "still the same file"), 0);
}

}  // namespace
}  // namespace palp::storage
