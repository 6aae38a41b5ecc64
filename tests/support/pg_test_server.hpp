#pragma once
// The throwaway PostgreSQL cluster that ctest starts for the suites (the pg_cluster fixture:
// tests/support/pg_cluster.sh), and a schema of its own for each test, dropped afterwards, so
// tests running at once never meet each other's tables. The cluster's state folder comes in
// $PALP_TEST_PG_STATE; a suite run by hand without it skips the PostgreSQL tests, while under
// ctest a cluster that is not there fails them.

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "palp/storage/postgres/pg_database.hpp"

namespace palp::testing {

inline std::string pg_state_dir() {
  const char* dir = std::getenv("PALP_TEST_PG_STATE");
  return dir ? dir : "";
}

inline std::string pg_state_value(const std::string& name) {
  std::ifstream in(pg_state_dir() + "/" + name);
  std::string value;
  std::getline(in, value);
  return value;
}

// The test role's URI ("postgresql://palpate_test@127.0.0.1:PORT/palpate_test"), or empty.
inline std::string pg_base_uri() { return pg_state_dir().empty() ? "" : pg_state_value("uri"); }
inline std::string pg_port() { return pg_state_value("port"); }

// In a test body: skips outside ctest, fails when ctest's cluster is missing.
#define PALP_REQUIRE_PG_SERVER()                                                                     \
  do {                                                                                               \
    if (::palp::testing::pg_state_dir().empty())                                                     \
      GTEST_SKIP() << "no PostgreSQL cluster (PALP_TEST_PG_STATE unset: run the suite under ctest)"; \
    ASSERT_FALSE(::palp::testing::pg_base_uri().empty())                                             \
        << "the pg_cluster fixture left no URI in " << ::palp::testing::pg_state_dir();              \
  } while (0)

// A new schema in the test database, dropped with everything in it when this goes.
class PgScratchSchema {
 public:
  PgScratchSchema() {
    static std::atomic<int> counter{0};
    name_ = "palp_t_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
    admin_ = storage::postgres::connect(pg_base_uri(), "palpate test schemas");
    admin_->exec("DROP SCHEMA IF EXISTS " + name_ + " CASCADE; CREATE SCHEMA " + name_);
    uri_ = pg_base_uri() + "?options=-csearch_path%3D" + name_;
  }
  ~PgScratchSchema() {
    try {
      admin_->exec("DROP SCHEMA IF EXISTS " + name_ + " CASCADE");
    } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch)
      // A server already gone takes the schema with it.
    }
  }
  PgScratchSchema(const PgScratchSchema&) = delete;
  PgScratchSchema& operator=(const PgScratchSchema&) = delete;

  // The URI whose tables go into this schema.
  const std::string& uri() const { return uri_; }
  const std::string& name() const { return name_; }
  // SQL run as the test role on the database, outside the schema unless it names it.
  void exec(const std::string& sql) { admin_->exec(sql); }
  std::int64_t query_int(const std::string& sql) {
    storage::sql::Statement st = admin_->prepare(sql);
    return st.step() ? st.column(0).int64() : 0;
  }
  // How many tables the schema holds.
  std::int64_t tables() {
    return query_int("SELECT count(*) FROM pg_tables WHERE schemaname = '" + name_ + "'");
  }

 private:
  std::unique_ptr<storage::sql::Connection> admin_;
  std::string name_;
  std::string uri_;
};

}  // namespace palp::testing
