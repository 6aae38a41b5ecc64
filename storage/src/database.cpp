#include "palp/storage/database.hpp"

#include "palp/storage/postgres/pg_database.hpp"
#include "palp/storage/sqlite/sqlite_database.hpp"

namespace palp::storage {

bool is_postgres_uri(const std::string& target) {
  return target.rfind("postgresql://", 0) == 0 || target.rfind("postgres://", 0) == 0;
}

int latest_schema_version() { return kSchemaVersion; }

Database Database::open(const std::filesystem::path& target, const OpenOptions& options) {
  if (is_postgres_uri(target.string())) {
    postgres::Opened pg = postgres::open(target.string(), options);
    return Database(std::move(pg.connection), target, postgres::display_name(target.string()), pg.read_only);
  }
  sqlite::Opened file = sqlite::open(target, options);
  return Database(std::move(file.connection), target, target.string(), file.read_only);
}

void Database::check_writable(const std::filesystem::path& target) {
  if (is_postgres_uri(target.string())) {
    postgres::check_writable(target.string());
  } else {
    sqlite::check_writable(target);
  }
}

Database::Database(std::unique_ptr<sql::Connection> connection, std::filesystem::path path, std::string name,
                   bool read_only)
    : connection_(std::move(connection)),
      path_(std::move(path)),
      name_(std::move(name)),
      read_only_(read_only) {}
Database::Database(Database&&) noexcept = default;
Database& Database::operator=(Database&&) noexcept = default;
Database::~Database() = default;

int Database::schema_version() { return connection_->schema_version(); }

bool Database::is_same_file() const { return connection_->is_same_target(); }

}  // namespace palp::storage
