#include "sqlite_errors.hpp"

#include <sqlite3.h>

#include <fmt/format.h>

namespace palp::storage::detail {

StorageError::Kind kind_from_sqlite(int code, int extended_code) {
  switch (code) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED: return StorageError::Kind::kLocked;
    case SQLITE_CORRUPT: return StorageError::Kind::kCorrupt;
    case SQLITE_NOTADB: return StorageError::Kind::kNotADatabase;
    case SQLITE_CANTOPEN: return StorageError::Kind::kNotFound;
    case SQLITE_READONLY: return StorageError::Kind::kReadOnly;
    case SQLITE_CONSTRAINT:
      // The only commit hook is the one that refuses commits to a replaced file.
      if (extended_code == SQLITE_CONSTRAINT_COMMITHOOK) return StorageError::Kind::kReplaced;
      return (extended_code == SQLITE_CONSTRAINT_UNIQUE || extended_code == SQLITE_CONSTRAINT_PRIMARYKEY)
                 ? StorageError::Kind::kDuplicate
                 : StorageError::Kind::kConstraint;
    default: return StorageError::Kind::kOther;
  }
}

void rethrow_sqlite(const SQLite::Exception& e, const std::string& path, const std::string& doing) {
  const int code = e.getErrorCode();
  const int extended = e.getExtendedErrorCode();
  if (kind_from_sqlite(code, extended) == StorageError::Kind::kReplaced) {
    throw StorageError(StorageError::Kind::kReplaced, path, code, extended,
                       fmt::format("{}: the database file was replaced or removed; {} was refused and "
                                   "nothing more is written to it (SQLite code {}, extended {})",
                                   path, doing, code, extended));
  }
  throw StorageError(
      kind_from_sqlite(code, extended), path, code, extended,
      fmt::format("{}: {} failed: {} (SQLite code {}, extended {})", path, doing, e.what(), code, extended));
}

}  // namespace palp::storage::detail
