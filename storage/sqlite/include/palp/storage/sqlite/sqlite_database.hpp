#pragma once
// The SQLite backend: opening a scan database file safely and bringing its schema up to date.
//
// Opening never damages a file that is not ours: an existing file is first opened read-only and
// checked (SQLite header, application_id, user_version, quick_check); only then is it reopened
// read-write and migrated. A file from a newer palpate, a corrupt file, a foreign SQLite file or a
// locked one raises StorageError and is left byte-identical. A database opened for writing stays
// the file it was: once its name leads to another file or none (moved over, removed), every commit
// is refused with StorageError::Kind::kReplaced and nothing more is written. New files get WAL
// journaling, foreign keys ON and a busy timeout, and their whole schema in one transaction. A hot
// journal left by a process killed while writing a palpate file is rolled back before the file is
// looked at.

#include <filesystem>
#include <memory>
#include <string>

#include <SQLiteCpp/Database.h>

#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/open_options.hpp"

namespace palp::storage {

// Written to PRAGMA application_id so that a palpate database can be told from any
// other SQLite file: the ASCII bytes "PALP".
inline constexpr int kApplicationId = 0x50414C50;

// Applies the ordered migrations from the database's user_version up to `target`, all in
// one transaction together with the user_version bump. Exposed so tests
// can build a database at an older version. Throws StorageError.
void migrate(SQLite::Database& db, const std::string& path, int target);

namespace sqlite {

struct Opened {
  std::unique_ptr<sql::Connection> connection;
  bool read_only = false;
};

// Database::open for a file (database.hpp says what each mode does). Throws StorageError.
Opened open(const std::filesystem::path& path, const OpenOptions& options);
// Throws StorageError::Kind::kReadOnly when the file (if it exists) or its folder cannot be written.
void check_writable(const std::filesystem::path& path);
// The number of SQLite migrations: the schema version a new file gets.
int latest_schema_version();

}  // namespace sqlite
}  // namespace palp::storage
