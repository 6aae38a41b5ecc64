#pragma once
// The codes a StorageError carries for the refusals the repositories make themselves (before any
// statement runs): SQLite's, whatever the backend, so that a caller meets one set of codes for
// one refusal.

namespace palp::storage::detail {

inline constexpr int kSqliteOk = 0;
inline constexpr int kSqliteConstraint = 19;
inline constexpr int kSqliteConstraintCheck = 275;    // SQLITE_CONSTRAINT_CHECK
inline constexpr int kSqliteConstraintUnique = 2067;  // SQLITE_CONSTRAINT_UNIQUE

}  // namespace palp::storage::detail
