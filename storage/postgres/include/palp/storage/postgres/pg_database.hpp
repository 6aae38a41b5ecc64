#pragma once
// The PostgreSQL backend: a scan database in one schema of a PostgreSQL database, named by a
// libpq URI, "postgresql://user@host:port/dbname?sslmode=...". The tables go into the
// connection's current schema (the first of its search_path), so a lab can give palpate one
// schema and nothing else.
//
// The password comes from PGPASSWORD or ~/.pgpass, as libpq finds it: a URI that carries one is
// refused, and no message ever holds one. Connecting waits at most the URI's connect_timeout, else
// OpenOptions::busy_timeout (5 s). Before anything is written the database is checked: a table
// palpate_schema holds the application marker ('palpate') and the schema version; a schema with
// tables but no marker belongs to another application and is refused, as is a newer version.
// A new schema is created, and a migration applied, in one transaction that holds an advisory
// lock, so two processes opening one empty database cannot both create it.

#include <memory>
#include <string>

#include "palp/storage/sql/connection.hpp"
#include "palp/storage/sql/open_options.hpp"

namespace palp::storage::postgres {

struct Opened {
  std::unique_ptr<sql::Connection> connection;
  bool read_only = false;
};

// Database::open for a URI (database.hpp says what each mode does). Throws StorageError.
Opened open(const std::string& uri, const OpenOptions& options);
// Connects and checks the database as opening it for writing would, and that the role may write
// there (StorageError::Kind::kReadOnly if not); writes nothing. Throws StorageError.
void check_writable(const std::string& uri);
// A connection that checks nothing of the schema (the run lock holds its advisory lock on one),
// shown to the server as `application_name`. Throws StorageError.
std::unique_ptr<sql::Connection> connect(const std::string& uri, const std::string& application_name);
// The URI as messages show it: without a password, if it had one.
std::string display_name(const std::string& uri);
// The schema version this backend's migrations reach.
int latest_schema_version();

}  // namespace palp::storage::postgres
