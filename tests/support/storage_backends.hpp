#pragma once
// One storage test, run on both backends: TEST_P on a fixture derived from OnBothBackends, and
// PALP_ON_BOTH_BACKENDS(fixture) once. target(name) is the database a test opens: a file in its
// scratch folder on SQLite, a schema of its own on the PostgreSQL test cluster (the same name
// gives the same database within one test).

#include <map>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "pg_test_server.hpp"
#include "scratch_dir.hpp"

namespace palp::testing {

enum class TestBackend { kSqlite, kPostgres };

class OnBothBackends : public ::testing::TestWithParam<TestBackend> {
 protected:
  void SetUp() override {
    if (GetParam() == TestBackend::kPostgres) PALP_REQUIRE_PG_SERVER();
  }
  bool on_sqlite() const { return GetParam() == TestBackend::kSqlite; }
  std::string target(const std::string& name = "a.db") {
    if (on_sqlite()) return dir_.file(name);
    auto& schema = schemas_[name];
    if (!schema) schema = std::make_unique<PgScratchSchema>();
    return schema->uri();
  }
  const ScratchDir& dir() const { return dir_; }

 private:
  ScratchDir dir_;
  std::map<std::string, std::unique_ptr<PgScratchSchema>> schemas_;
};

inline std::string backend_name(const ::testing::TestParamInfo<TestBackend>& info) {
  return info.param == TestBackend::kSqlite ? "Sqlite" : "Postgres";
}

#define PALP_ON_BOTH_BACKENDS(fixture)                                                                   \
  INSTANTIATE_TEST_SUITE_P(                                                                              \
      Backends, fixture,                                                                                 \
      ::testing::Values(::palp::testing::TestBackend::kSqlite, ::palp::testing::TestBackend::kPostgres), \
      ::palp::testing::backend_name)

}  // namespace palp::testing
