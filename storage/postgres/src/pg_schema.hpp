#pragma once
// Private: the PostgreSQL schema. The first step creates version 9, the version this backend
// started at, whole; each later step (i > 0) brings it from version 8 + i to 9 + i, as the SQLite
// migration of the same number does for a file. Never edit a released step: add one.

#include <string_view>
#include <vector>

namespace palp::storage::postgres::detail {

inline constexpr int kFirstVersion = 9;

const std::vector<std::string_view>& migrations();

}  // namespace palp::storage::postgres::detail
