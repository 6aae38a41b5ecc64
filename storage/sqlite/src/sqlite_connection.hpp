#pragma once
// Private: the seam's connection and statements over SQLiteCpp. Every SQLite::Exception becomes
// an sql::Error that keeps SQLite's result codes for the message and the caller.

#include <memory>
#include <string>

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Exception.h>

#include "database_identity.hpp"
#include "palp/storage/sql/connection.hpp"

namespace palp::storage::detail {

[[noreturn]] void throw_sql_error(const SQLite::Exception& e);

class SqliteConnection final : public sql::Connection {
 public:
  // Guards the commits of a connection that may write with the file's identity (database_identity.hpp).
  SqliteConnection(std::unique_ptr<SQLite::Database> db, const std::string& path, bool read_only);
  ~SqliteConnection() override;
  SqliteConnection(const SqliteConnection&) = delete;
  SqliteConnection& operator=(const SqliteConnection&) = delete;

  sql::Backend backend() const override { return sql::Backend::kSqlite; }
  sql::Statement prepare(const std::string& sql) override;
  void exec(const std::string& sql) override;
  void begin() override;
  void commit() override;
  void rollback() noexcept override;
  int schema_version() override;
  bool is_same_target() const override;

 private:
  // Declared before db_: the connection's commit hook points at it, so it goes last.
  std::unique_ptr<DatabaseIdentity> identity_;
  std::unique_ptr<SQLite::Database> db_;
};

}  // namespace palp::storage::detail
