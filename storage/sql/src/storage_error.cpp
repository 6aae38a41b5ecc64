#include "palp/storage/storage_error.hpp"

namespace palp::storage {

StorageError::StorageError(Kind kind, std::string path, int sqlite_code, int sqlite_extended_code,
                           const std::string& what)
    : std::runtime_error(what),
      kind_(kind),
      path_(std::move(path)),
      sqlite_code_(sqlite_code),
      sqlite_extended_code_(sqlite_extended_code) {}

const char* to_string(StorageError::Kind kind) {
  switch (kind) {
    case StorageError::Kind::kNotFound: return "not_found";
    case StorageError::Kind::kNotADatabase: return "not_a_database";
    case StorageError::Kind::kNewerVersion: return "newer_version";
    case StorageError::Kind::kCorrupt: return "corrupt";
    case StorageError::Kind::kLocked: return "locked";
    case StorageError::Kind::kDuplicate: return "duplicate";
    case StorageError::Kind::kConstraint: return "constraint";
    case StorageError::Kind::kNoSuchRecord: return "no_such_record";
    case StorageError::Kind::kReadOnly: return "read_only";
    case StorageError::Kind::kReplaced: return "replaced";
    case StorageError::Kind::kOther: return "other";
  }
  return "other";
}

}  // namespace palp::storage
