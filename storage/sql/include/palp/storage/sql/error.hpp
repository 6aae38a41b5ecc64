#pragma once
// What a backend throws when the database refuses a statement: the kind the repositories and the
// CLI act on, and the backend's own codes, kept for the message. The repositories turn it into a
// StorageError that also says which database and what was being done.

#include <stdexcept>
#include <string>

#include "palp/storage/storage_error.hpp"

namespace palp::storage::sql {

class Error : public std::runtime_error {
 public:
  // `codes` is the backend's code suffix for messages, e.g. " (SQLite code 19, extended 2067)" or
  // " (SQLSTATE 23505)"; the SQLite codes are 0 for another backend.
  Error(StorageError::Kind kind, int sqlite_code, int sqlite_extended_code, std::string codes,
        const std::string& what)
      : std::runtime_error(what),
        kind_(kind),
        sqlite_code_(sqlite_code),
        sqlite_extended_code_(sqlite_extended_code),
        codes_(std::move(codes)) {}

  StorageError::Kind kind() const { return kind_; }
  int sqlite_code() const { return sqlite_code_; }
  int sqlite_extended_code() const { return sqlite_extended_code_; }
  const std::string& codes() const { return codes_; }

 private:
  StorageError::Kind kind_;
  int sqlite_code_;
  int sqlite_extended_code_;
  std::string codes_;
};

// The StorageError for `e`, raised while `doing` on the database `target`:
// "<target>: <doing> failed: <what><codes>" (a replaced file has its own wording).
[[noreturn]] void rethrow(const Error& e, const std::string& target, const std::string& doing);

}  // namespace palp::storage::sql
