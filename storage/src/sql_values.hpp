#pragma once
// Binding and reading the values of a statement by name, shared by the repositories. Binding
// and reading by name means adding a column to a statement cannot shift the others.

#include <cmath>
#include <string>

#include "palp/storage/records.hpp"
#include "palp/storage/sql/statement.hpp"

namespace palp::storage::detail {

// NaN means "no value" in memory and NULL in the table.
inline void bind_real(sql::Statement& st, const char* name, double value) {
  if (std::isnan(value)) {
    st.bind_null(name);
  } else {
    st.bind(name, value);
  }
}

inline double column_real(const sql::Statement& st, const char* name) {
  const sql::Column c = st.column(name);
  return c.is_null() ? kMissing : c.real();
}

inline std::string column_text(const sql::Statement& st, const char* name) {
  const sql::Column c = st.column(name);
  return c.is_null() ? std::string() : c.text();
}

}  // namespace palp::storage::detail
