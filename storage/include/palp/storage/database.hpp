#pragma once
// The scan database file: opening it safely and bringing its schema up to date.
//
// Opening never damages a file that is not ours: an existing file is first opened
// read-only and checked (SQLite header, application_id, user_version, quick_check);
// only then is it reopened read-write and migrated. A file from a newer palpate, a
// corrupt file, a foreign SQLite file or a locked one raises StorageError and is left
// byte-identical. A database opened for writing stays the file it was: once its name leads to
// another file or none (moved over, removed), every commit is refused with
// StorageError::Kind::kReplaced and nothing more is written. New files get WAL journaling, foreign keys ON and a busy timeout, and
// their whole schema in one transaction. A hot journal left by a process killed while
// writing a palpate file is rolled back before the file is looked at.

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <unordered_map>

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>

namespace palp::storage {

namespace detail {
class DatabaseIdentity;
}

// Written to PRAGMA application_id so that a palpate database can be told from any
// other SQLite file: the ASCII bytes "PALP".
inline constexpr int kApplicationId = 0x50414C50;

struct OpenOptions {
  enum class Mode {
    kCreateOrMigrate,  // create the file if absent; migrate an older schema (scan, map)
    kExisting,         // the file must exist; migrate an older schema
    kReadOnly,         // the file must exist at the current or an older version; no writes
    kRead,             // reading commands (scans, show, export): see Database::open
  };
  Mode mode = Mode::kCreateOrMigrate;
  std::chrono::milliseconds busy_timeout{5000};
  // false: synchronous=NORMAL (WAL): every committed transaction survives a process crash
  // (kill -9); a power cut may lose the last few. true: synchronous=FULL, one fsync per
  // commit, also safe against power loss.
  bool sync_full = false;
};

// A statement prepared once on its connection and lent out again and again. Preparing the
// 34-column sample insert took about 220,000 instructions, two thirds of what storing a sample
// costs, so the statements of the commit path (a sample, its curve, a line and its readings, an
// event) are kept. The loan resets the statement and clears its bindings when it ends, however
// it ends, so a statement never holds a lock or an old value past its use.
class StatementLoan {
 public:
  explicit StatementLoan(SQLite::Statement& st) : st_(&st) {}
  StatementLoan(const StatementLoan&) = delete;
  StatementLoan& operator=(const StatementLoan&) = delete;
  ~StatementLoan();
  SQLite::Statement& operator*() { return *st_; }
  SQLite::Statement* operator->() { return st_; }

 private:
  SQLite::Statement* st_;
};

// A Database, like its connection's lent statements, is used by one thread at a time.
class Database {
 public:
  // Throws StorageError (see storage_error.hpp). Writing modes first check that the file and
  // its folder can be written (a read-only medium or folder: StorageError::Kind::kReadOnly,
  // the message says "read-only"). Mode::kRead, for commands that only read, works wherever
  // the file can be read: an empty file (or one without a table) reads as an empty palpate
  // database and is not touched; a file that can be written is opened as kExisting would; on a
  // read-only medium the file is opened read-only (a closed WAL database there as immutable,
  // since its -shm file cannot be created), and an older schema, which would need migrating,
  // is refused as read-only.
  static Database open(const std::filesystem::path& path, const OpenOptions& options = {});
  // The check the writing modes make, for a caller that wants to refuse early (before it
  // starts work that ends in a write): throws StorageError::Kind::kReadOnly when the file (if
  // it exists) or its folder cannot be written.
  static void check_writable(const std::filesystem::path& path);

  Database(Database&&) noexcept;
  Database& operator=(Database&&) noexcept;
  ~Database();

  SQLite::Database& sql() { return *db_; }
  // The statement for `sql`, prepared on first use (throws SQLite::Exception as preparing does).
  StatementLoan cached(const std::string& sql);
  const std::filesystem::path& path() const { return path_; }
  bool read_only() const { return read_only_; }
  int schema_version();  // PRAGMA user_version
  // False once the path no longer leads to the file this connection writes (it was moved over
  // or removed); always true for a read-only connection. One stat.
  bool is_same_file() const;

 private:
  Database(std::unique_ptr<SQLite::Database> db, std::filesystem::path path, bool read_only);
  static Database open_for_reading(const std::filesystem::path& path, const OpenOptions& options);
  // Declared before db_: the connection's commit hook points at it, so it goes last.
  std::unique_ptr<detail::DatabaseIdentity> identity_;
  std::unique_ptr<SQLite::Database> db_;
  // After db_: the statements are finalised before their connection closes.
  std::unordered_map<std::string, std::unique_ptr<SQLite::Statement>> statements_;
  std::filesystem::path path_;
  bool read_only_ = false;
};

// The schema version this build writes and understands.
int latest_schema_version();

// Applies the ordered migrations from the database's user_version up to `target`, all in
// one transaction together with the user_version bump. Exposed so tests
// can build a database at an older version. Throws StorageError.
void migrate(SQLite::Database& db, const std::string& path, int target);

}  // namespace palp::storage
