#pragma once
// A connection to a scan database of either backend (SQLite file, PostgreSQL server), as the
// repositories see it. Used by one thread at a time, like its statements.

#include <string>
#include <unordered_map>

#include "palp/storage/sql/statement.hpp"

namespace palp::storage::sql {

enum class Backend { kSqlite, kPostgres };

class Connection {
 public:
  virtual ~Connection() = default;
  virtual Backend backend() const = 0;
  // A statement of the shared SQL (statement.hpp). Throws sql::Error.
  virtual Statement prepare(const std::string& sql) = 0;
  // Statements without parameters, separated by semicolons. Throws sql::Error.
  virtual void exec(const std::string& sql) = 0;
  // A write transaction: SQLite takes the write lock at once (BEGIN IMMEDIATE).
  virtual void begin() = 0;
  virtual void commit() = 0;
  virtual void rollback() noexcept = 0;
  virtual int schema_version() = 0;
  // False once the database this connection writes is no longer the one its name leads to (an
  // SQLite file moved over or removed).
  virtual bool is_same_target() const { return true; }

  // The statement for `sql`, prepared on first use and kept with the connection.
  StatementLoan cached(const std::string& sql);

 private:
  std::unordered_map<std::string, Statement> statements_;

 protected:
  // A backend whose statements must go before its connection closes calls this first.
  void drop_cached_statements() { statements_.clear(); }
};

// Begins a write transaction; rolls it back unless commit() was called.
class Transaction {
 public:
  explicit Transaction(Connection& c) : c_(c) { c_.begin(); }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction() {
    if (!done_) c_.rollback();
  }
  void commit() {
    c_.commit();
    done_ = true;
  }

 private:
  Connection& c_;
  bool done_ = false;
};

}  // namespace palp::storage::sql
