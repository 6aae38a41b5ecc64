// The reading mode, read-only media and empty files: reading works wherever the file can be
// read, writing says plainly that the medium is read-only, and an empty file is an empty
// palpate database.

#include <filesystem>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <SQLiteCpp/Database.h>

#include "fixtures.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/sqlite/sqlite_database.hpp"
#include "palp/storage/storage_error.hpp"
#include "scratch_dir.hpp"
#include "unprivileged.hpp"

namespace palp::storage {
namespace {

namespace fs = std::filesystem;
using ::palp::testing::kCannotDropPrivileges;
using ::palp::testing::make_read_only;
using ::palp::testing::read_file;
using ::palp::testing::run_unprivileged;
using ::palp::testing::ScratchDir;
using ::palp::testing::write_file;

constexpr OpenOptions kRead{.mode = OpenOptions::Mode::kRead};

// A closed WAL database (its -wal and -shm files are gone) holding one scan.
void make_closed_database(const fs::path& path) {
  Database db = Database::open(path);
  Repository repo(db);
  NewScan scan;
  scan.config_text = "x = 1";
  repo.create_scan(scan);
}

using ::palp::testing::names_in;

// 0: the scan was listed; 1: a wrong count; 2: StorageError.
int count_scans_is_one(const fs::path& path) {
  try {
    Database db = Database::open(path, kRead);
    Repository repo(db);
    return repo.list_scans().size() == 1 && repo.get_scan(1).has_value() ? 0 : 1;
  } catch (const StorageError&) {
    return 2;
  }
}

// 0: refused as read-only, naming it; 1: opened; 2: another error.
int refused_as_read_only(const fs::path& path, OpenOptions::Mode mode) {
  try {
    Database db = Database::open(path, {.mode = mode});
    return 1;
  } catch (const StorageError& e) {
    const std::string what = e.what();
    return e.kind() == StorageError::Kind::kReadOnly && what.find("read-only") != std::string::npos &&
                   what.find(path.string()) != std::string::npos
               ? 0
               : 2;
  }
}

TEST(DatabaseMedia, ReadModeOpensAnEmptyFileAsAnEmptyDatabaseWithoutWritingIt) {
  ScratchDir dir;
  const fs::path empty = dir / "empty.db";
  write_file(empty, "");
  {
    Database db = Database::open(empty, kRead);
    EXPECT_TRUE(db.read_only());
    EXPECT_EQ(db.schema_version(), latest_schema_version());
    Repository repo(db);
    EXPECT_TRUE(repo.list_scans().empty());
    EXPECT_FALSE(repo.get_scan(1).has_value());
  }
  EXPECT_EQ(fs::file_size(empty), 0u);
  EXPECT_EQ(names_in(dir.path()), std::set<std::string>{"empty.db"});

  // An SQLite file without a table is as empty.
  const fs::path tableless = dir / "tableless.db";
  {
    SQLite::Database raw(tableless.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    raw.exec("CREATE TABLE t (x); DROP TABLE t;");
  }
  const std::string before = read_file(tableless);
  {
    Database db = Database::open(tableless, kRead);
    EXPECT_TRUE(Repository(db).list_scans().empty());
  }
  EXPECT_EQ(read_file(tableless), before);
}

TEST(DatabaseMedia, ReadModeReadsAndMigratesLikeExistingWhenTheFileCanBeWritten) {
  ScratchDir dir;
  const fs::path path = dir / "a.db";
  make_closed_database(path);
  EXPECT_EQ(count_scans_is_one(path), 0);
  const fs::path old = dir / "old.db";
  {
    SQLite::Database raw(old.string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    migrate(raw, old.string(), 1);
  }
  Database db = Database::open(old, kRead);
  EXPECT_EQ(db.schema_version(), latest_schema_version());
  EXPECT_TRUE(Repository(db).list_scans().empty());
}

TEST(DatabaseMedia, ReadModeReadsAClosedWalDatabaseInAReadOnlyFolder) {
  ScratchDir dir;
  const fs::path folder = dir / "media";
  fs::create_directory(folder);
  const fs::path path = folder / "a.db";
  make_closed_database(path);
  ASSERT_EQ(names_in(folder), std::set<std::string>{"a.db"});
  const std::string before = read_file(path);
  make_read_only(folder);
  const int code = run_unprivileged([&] { return count_scans_is_one(path); });
  if (code == kCannotDropPrivileges) GTEST_SKIP() << "cannot run as an unprivileged user here";
  EXPECT_EQ(code, 0);
  EXPECT_EQ(read_file(path), before);
  EXPECT_EQ(names_in(folder), std::set<std::string>{"a.db"});
}

TEST(DatabaseMedia, ReadModeReadsAFileThatCannotBeWritten) {
  ScratchDir dir;
  fs::permissions(dir.path(), fs::perms::all);  // the folder is writable by anyone
  const fs::path path = dir / "a.db";
  make_closed_database(path);
  make_read_only(path);  // and root's file is not the unprivileged user's to write anyway
  const int code = run_unprivileged([&] { return count_scans_is_one(path); });
  if (code == kCannotDropPrivileges) GTEST_SKIP() << "cannot run as an unprivileged user here";
  EXPECT_EQ(code, 0);
}

TEST(DatabaseMedia, WritingToAReadOnlyFolderOrFileSaysReadOnly) {
  ScratchDir dir;
  fs::permissions(dir.path(), fs::perms::all);
  const fs::path folder = dir / "media";
  fs::create_directory(folder);
  make_closed_database(folder / "a.db");
  make_closed_database(dir / "locked.db");
  make_read_only(dir / "locked.db");
  make_read_only(folder);
  const int code = run_unprivileged([&] {
    if (refused_as_read_only(folder / "a.db", OpenOptions::Mode::kExisting) != 0) return 1;
    if (refused_as_read_only(folder / "a.db", OpenOptions::Mode::kCreateOrMigrate) != 0) return 2;
    if (refused_as_read_only(folder / "new.db", OpenOptions::Mode::kCreateOrMigrate) != 0) return 3;
    if (refused_as_read_only(dir / "locked.db", OpenOptions::Mode::kExisting) != 0) return 4;
    return 0;
  });
  if (code == kCannotDropPrivileges) GTEST_SKIP() << "cannot run as an unprivileged user here";
  EXPECT_EQ(code, 0) << "case " << code << " was not refused as read-only";
  EXPECT_EQ(names_in(folder), std::set<std::string>{"a.db"});
}

}  // namespace
}  // namespace palp::storage
