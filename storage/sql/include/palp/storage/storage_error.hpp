#pragma once
// Errors from the scan database. Every one carries the SQLite result code (and the
// extended code when SQLite gave one) and the database file, so a message can say
// exactly which file and why.

#include <stdexcept>
#include <string>

namespace palp::storage {

class StorageError : public std::runtime_error {
 public:
  // What went wrong, for callers that react differently (the CLI maps these onto exit codes).
  enum class Kind {
    kNotFound,      // the file does not exist and the caller did not ask to create it
    kNotADatabase,  // the file exists but is not an SQLite database, or not a palpate one
    kNewerVersion,  // PRAGMA user_version is above what this build knows
    kCorrupt,       // SQLite reports the file malformed (SQLITE_CORRUPT, quick_check)
    kLocked,        // another connection holds a lock beyond the busy timeout
    kDuplicate,     // a unique constraint (one sample per scan and grid point) was violated
    kConstraint,    // another constraint (foreign key, check)
    kNoSuchRecord,  // e.g. a scan id that does not exist
    kReadOnly,      // a write the medium or the permissions forbid (the file or its folder)
    kReplaced,      // the database's name leads to another file or none since it was opened
    kOther,
  };

  StorageError(Kind kind, std::string path, int sqlite_code, int sqlite_extended_code,
               const std::string& what);

  Kind kind() const { return kind_; }
  const std::string& path() const { return path_; }
  int sqlite_code() const { return sqlite_code_; }                    // e.g. SQLITE_BUSY (5)
  int sqlite_extended_code() const { return sqlite_extended_code_; }  // e.g. SQLITE_CONSTRAINT_UNIQUE

 private:
  Kind kind_;
  std::string path_;
  int sqlite_code_;
  int sqlite_extended_code_;
};

const char* to_string(StorageError::Kind kind);

}  // namespace palp::storage
