#pragma once
// One value read from a scan database through the storage seam, for tests that look past the
// repositories (a row count, a column that must be NULL), on either backend.

#include <cstdint>
#include <string>

#include "palp/storage/database.hpp"

namespace palp::testing {

inline std::int64_t query_int(storage::Database& db, const std::string& sql) {
  storage::sql::Statement st = db.prepare(sql);
  if (!st.step()) return 0;
  const storage::sql::Column c = st.column(0);
  // PostgreSQL answers a comparison with a boolean ('t' / 'f' as text).
  if (db.backend() == storage::sql::Backend::kPostgres) {
    const std::string text = c.text();
    if (text == "t") return 1;
    if (text == "f") return 0;
  }
  return c.int64();
}

inline std::string query_text(storage::Database& db, const std::string& sql) {
  storage::sql::Statement st = db.prepare(sql);
  if (!st.step()) return {};
  return st.column(0).text();
}

}  // namespace palp::testing
