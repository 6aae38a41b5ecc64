#pragma once
// The scan database: an SQLite file (the default, one rig) or a PostgreSQL database (a lab's),
// opened by its target, "a/path.db" or "postgresql://user@host:port/dbname?sslmode=...". Both
// keep the same records with the same guarantees; the repositories reach either through the
// neutral seam of storage/sql.
//
// An SQLite file is opened as storage/sqlite/sqlite_database.hpp says: never damaging a file
// that is not ours, WAL journaling, migrations in one transaction, commits refused once the file
// was replaced. A PostgreSQL database is opened as storage/postgres/pg_database.hpp says: the
// password only from PGPASSWORD or ~/.pgpass (a URI that carries one is refused), a connect
// timeout, its application marker and schema version checked before anything is written.

#include <filesystem>
#include <memory>
#include <string>

#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/open_options.hpp"

namespace palp::storage {

// True for a PostgreSQL connection URI ("postgresql://" or "postgres://").
bool is_postgres_uri(const std::string& target);

// A Database, like its connection's lent statements, is used by one thread at a time.
class Database {
 public:
  // Throws StorageError (see storage_error.hpp). For a file: writing modes first check that the
  // file and its folder can be written (a read-only medium or folder:
  // StorageError::Kind::kReadOnly, the message says "read-only"). Mode::kRead, for commands that
  // only read, works wherever the file can be read: an empty file (or one without a table) reads
  // as an empty palpate database and is not touched; a file that can be written is opened as
  // kExisting would; on a read-only medium the file is opened read-only (a closed WAL database
  // there as immutable, since its -shm file cannot be created), and an older schema, which would
  // need migrating, is refused as read-only. For a PostgreSQL URI: an unreachable server, a
  // refused login, a malformed URI, a database of another application or a newer schema throws
  // before anything is written; kCreateOrMigrate creates the schema in an empty database, the
  // other modes want one there (kRead reads an empty database as empty).
  static Database open(const std::filesystem::path& target, const OpenOptions& options = {});
  // The check the writing modes make, for a caller that wants to refuse early (before it starts
  // work that ends in a write): for a file, throws StorageError::Kind::kReadOnly when the file
  // (if it exists) or its folder cannot be written; for a PostgreSQL URI, connects and checks the
  // database as opening it would (an unreachable server throws here, before any device moves).
  static void check_writable(const std::filesystem::path& target);

  Database(Database&&) noexcept;
  Database& operator=(Database&&) noexcept;
  ~Database();

  sql::Connection& connection() { return *connection_; }
  sql::Backend backend() const { return connection_->backend(); }
  // A statement of the shared SQL (sql/statement.hpp). Throws sql::Error.
  sql::Statement prepare(const std::string& sql) { return connection_->prepare(sql); }
  // The statement for `sql`, prepared on first use (throws sql::Error as preparing does).
  sql::StatementLoan cached(const std::string& sql) { return connection_->cached(sql); }
  // The target as given: the file's path or the URI (which never holds a password).
  const std::filesystem::path& path() const { return path_; }
  const std::string& name() const { return name_; }
  bool read_only() const { return read_only_; }
  int schema_version();  // SQLite: PRAGMA user_version
  // False once the path no longer leads to the file this connection writes (it was moved over
  // or removed); always true for a read-only connection and for PostgreSQL. One stat.
  bool is_same_file() const;

 private:
  Database(std::unique_ptr<sql::Connection> connection, std::filesystem::path path, std::string name,
           bool read_only);
  std::unique_ptr<sql::Connection> connection_;
  std::filesystem::path path_;
  std::string name_;
  bool read_only_ = false;
};

// The schema version this build writes and understands.
int latest_schema_version();

}  // namespace palp::storage
