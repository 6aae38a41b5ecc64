#pragma once
// The ordered schema migrations. Migration i (1-based) brings user_version from i-1 to i.
// Never edit a released migration: add a new one.

#include <string_view>
#include <vector>

namespace palp::storage::detail {

const std::vector<std::string_view>& migrations();

}  // namespace palp::storage::detail
