#pragma once
// Private: the seam's connection and statements over libpq. Placeholders of the shared SQL (`?`,
// `?NNN`, `:name`) become $n; values travel as text (doubles in their shortest exact form) and
// results come back as text; a failed statement throws sql::Error with its SQLSTATE.

#include <libpq-fe.h>

#include <string>

#include "palp/storage/sql/connection.hpp"

namespace palp::storage::postgres::detail {

class PgConnection final : public sql::Connection {
 public:
  // Takes `conn`, connected. `name` is what messages call the database.
  PgConnection(PGconn* conn, std::string name);
  ~PgConnection() override;
  PgConnection(const PgConnection&) = delete;
  PgConnection& operator=(const PgConnection&) = delete;

  sql::Backend backend() const override { return sql::Backend::kPostgres; }
  sql::Statement prepare(const std::string& sql) override;
  void exec(const std::string& sql) override;
  void begin() override;
  void commit() override;
  void rollback() noexcept override;
  int schema_version() override;

  PGconn* handle() { return conn_; }

 private:
  PGconn* conn_;
  std::string name_;
  int next_statement_ = 0;
};

// Throws the sql::Error for a result that is not a success (or for no result at all).
void check_result(PGconn* conn, PGresult* result);

}  // namespace palp::storage::postgres::detail
