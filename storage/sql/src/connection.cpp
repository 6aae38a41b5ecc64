#include "palp/storage/sql/connection.hpp"

#include <fmt/format.h>

#include "palp/storage/sql/error.hpp"

namespace palp::storage::sql {

StatementLoan::~StatementLoan() {
  // A reset can only fail by repeating the error of the step that failed; that error has
  // already reached the borrower, and a destructor must not throw.
  try {
    st_->reset();
  } catch (const Error&) {  // NOLINT(bugprone-empty-catch)
  }
  try {
    st_->clear_bindings();
  } catch (const Error&) {  // NOLINT(bugprone-empty-catch)
  }
}

StatementLoan Connection::cached(const std::string& sql) {
  auto it = statements_.find(sql);
  if (it == statements_.end()) it = statements_.emplace(sql, prepare(sql)).first;
  return StatementLoan(it->second);
}

void rethrow(const Error& e, const std::string& target, const std::string& doing) {
  if (e.kind() == StorageError::Kind::kReplaced) {
    throw StorageError(StorageError::Kind::kReplaced, target, e.sqlite_code(), e.sqlite_extended_code(),
                       fmt::format("{}: the database file was replaced or removed; {} was refused and "
                                   "nothing more is written to it{}",
                                   target, doing, e.codes()));
  }
  throw StorageError(e.kind(), target, e.sqlite_code(), e.sqlite_extended_code(),
                     fmt::format("{}: {} failed: {}{}", target, doing, e.what(), e.codes()));
}

}  // namespace palp::storage::sql
