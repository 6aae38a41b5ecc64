#pragma once
// Binding and reading the values of a statement by name, shared by the repositories. Binding
// and reading by name means adding a column to a statement cannot shift the others.

#include <cmath>
#include <string>

#include <SQLiteCpp/Statement.h>

#include "palp/storage/records.hpp"

namespace palp::storage::detail {

// NaN means "no value" in memory and NULL in the table.
inline void bind_real(SQLite::Statement& st, const char* name, double value) {
  if (std::isnan(value)) {
    st.bind(name);
  } else {
    st.bind(name, value);
  }
}

inline double column_real(const SQLite::Statement& st, const char* name) {
  const SQLite::Column c = st.getColumn(name);
  return c.isNull() ? kMissing : c.getDouble();
}

inline std::string column_text(const SQLite::Statement& st, const char* name) {
  const SQLite::Column c = st.getColumn(name);
  return c.isNull() ? std::string() : c.getString();
}

}  // namespace palp::storage::detail
