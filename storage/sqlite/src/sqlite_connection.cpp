#include "sqlite_connection.hpp"

#include <sqlite3.h>

#include <string_view>

#include <SQLiteCpp/Statement.h>
#include <fmt/format.h>

#include "palp/storage/sql/error.hpp"
#include "sqlite_errors.hpp"

namespace palp::storage::detail {

void throw_sql_error(const SQLite::Exception& e) {
  const int code = e.getErrorCode();
  const int extended = e.getExtendedErrorCode();
  throw sql::Error(kind_from_sqlite(code, extended), code, extended,
                   fmt::format(" (SQLite code {}, extended {})", code, extended), e.what());
}

namespace {

// SQLite runs an `INSERT ... RETURNING id` as the plain INSERT and reads the connection's last
// rowid: the same id, without what RETURNING costs SQLite (about 23,000 instructions a sample).
constexpr std::string_view kReturningId = " RETURNING id";

bool ends_with_returning_id(const std::string& sql) {
  return sql.size() > kReturningId.size() &&
         sql.compare(sql.size() - kReturningId.size(), kReturningId.size(), kReturningId) == 0;
}

std::string without_returning_id(const std::string& sql) {
  return ends_with_returning_id(sql) ? sql.substr(0, sql.size() - kReturningId.size()) : sql;
}

class SqliteStatement final : public sql::StatementBackend {
 public:
  SqliteStatement(SQLite::Database& db, const std::string& sql)
      : db_(db), st_(db, without_returning_id(sql)), returns_id_(ends_with_returning_id(sql)) {}

  void bind_int64(int index, std::int64_t value) override {
    try {
      st_.bind(index, static_cast<int64_t>(value));
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  void bind_real(int index, double value) override {
    try {
      st_.bind(index, value);
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  void bind_text(int index, const std::string& value) override {
    try {
      st_.bind(index, value);
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  void bind_blob(int index, const void* data, std::size_t size) override {
    try {
      st_.bind(index, data, static_cast<int>(size));
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  void bind_null(int index) override {
    try {
      st_.bind(index);
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  int parameter_index(const char* name) const override {
    const int index = st_.getIndex(name);
    if (index == 0) {
      throw sql::Error(StorageError::Kind::kOther, SQLITE_RANGE, SQLITE_RANGE,
                       fmt::format(" (SQLite code {}, extended {})", SQLITE_RANGE, SQLITE_RANGE),
                       fmt::format("no parameter named {}", name));
    }
    return index;
  }
  bool step() override {
    try {
      return st_.executeStep();
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  std::int64_t exec() override {
    try {
      return st_.exec();
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  std::int64_t insert_id() override {
    try {
      if (!returns_id_) {
        if (!st_.executeStep()) {
          throw sql::Error(StorageError::Kind::kOther, 0, 0, "",
                           "an INSERT ... RETURNING id returned no row");
        }
        const std::int64_t id = st_.getColumn(0).getInt64();
        while (st_.executeStep()) {
        }
        return id;
      }
      st_.exec();
      return db_.getLastInsertRowid();
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  // A reset can only fail by repeating the error of the step that failed, which was reported.
  void reset() override { static_cast<void>(st_.tryReset()); }
  void clear_bindings() override {
    try {
      st_.clearBindings();
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  int column_index(const char* name) const override {
    try {
      return st_.getColumnIndex(name);
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  bool is_null(int column) const override { return get(column).isNull(); }
  std::int64_t int64(int column) const override { return get(column).getInt64(); }
  double real(int column) const override { return get(column).getDouble(); }
  std::string text(int column) const override { return get(column).getString(); }

 private:
  SQLite::Column get(int column) const {
    try {
      return st_.getColumn(column);
    } catch (const SQLite::Exception& e) {
      throw_sql_error(e);
    }
  }
  SQLite::Database& db_;
  // mutable: SQLiteCpp's column lookup by name fills a cache.
  mutable SQLite::Statement st_;
  bool returns_id_;
};

}  // namespace

SqliteConnection::SqliteConnection(std::unique_ptr<SQLite::Database> db, const std::string& path,
                                   bool read_only)
    : db_(std::move(db)) {
  if (read_only) return;
  identity_ = std::make_unique<DatabaseIdentity>(path);
  identity_->guard_commits(db_->getHandle());
}

SqliteConnection::~SqliteConnection() {
  // The statements are finalised before their connection closes.
  drop_cached_statements();
  if (identity_ && db_ && !identity_->still_same()) identity_->retire(db_->getHandle());
}

sql::Statement SqliteConnection::prepare(const std::string& sql) {
  try {
    return sql::Statement(std::make_unique<SqliteStatement>(*db_, sql));
  } catch (const SQLite::Exception& e) {
    throw_sql_error(e);
  }
}

void SqliteConnection::exec(const std::string& sql) {
  try {
    db_->exec(sql);
  } catch (const SQLite::Exception& e) {
    throw_sql_error(e);
  }
}

void SqliteConnection::begin() { exec("BEGIN IMMEDIATE"); }
void SqliteConnection::commit() { exec("COMMIT"); }
void SqliteConnection::rollback() noexcept {
  try {
    db_->exec("ROLLBACK");
  } catch (const SQLite::Exception&) {  // NOLINT(bugprone-empty-catch)
    // Nothing left to roll back (a failed COMMIT of a replaced file already rolled back).
  }
}

int SqliteConnection::schema_version() {
  try {
    return db_->execAndGet("PRAGMA user_version").getInt();
  } catch (const SQLite::Exception& e) {
    throw_sql_error(e);
  }
}

bool SqliteConnection::is_same_target() const { return !identity_ || identity_->still_same(); }

}  // namespace palp::storage::detail
