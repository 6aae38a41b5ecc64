#pragma once
// Checks that what a reader gives for an absent key is the key list's default: the caller
// names, for every key of a table that has a numeric default (fallback), the value the
// product's reader produced from a minimal file and the struct's own default; a key with a
// fallback the caller did not name fails too, so a key added without a check is caught.

#include <map>
#include <set>
#include <string>
#include <string_view>

#include <gtest/gtest.h>

#include "palp/config/key_list.hpp"

namespace palp::testing {

struct DefaultSeen {
  double read;         // what the reader gave for a file without the key
  double constructed;  // the struct's member, default-constructed
};

inline void expect_key_defaults(const config::KeyTable& table,
                                const std::map<std::string_view, DefaultSeen>& seen,
                                const std::set<std::string_view>& not_the_struct = {}) {
  SCOPED_TRACE(std::string(table.name));
  for (const config::Key& k : table.keys) {
    const auto it = seen.find(k.name);
    if (!k.has_fallback()) {
      EXPECT_EQ(it, seen.end()) << k.name << " has no fallback in its key list";
      continue;
    }
    if (it == seen.end()) {
      ADD_FAILURE() << k.name << " has a default (" << k.fallback << ") the test does not check";
      continue;
    }
    // To a few ulps: a default in other units than the file's goes through a conversion.
    EXPECT_DOUBLE_EQ(it->second.read, k.fallback) << k.name << ": the reader's default";
    if (!not_the_struct.contains(k.name)) {
      EXPECT_DOUBLE_EQ(it->second.constructed, k.fallback) << k.name << ": the struct's default";
    }
  }
  for (const auto& [name, value] : seen)
    EXPECT_NE(table.find(name), nullptr) << name << " is not in the list";
}

}  // namespace palp::testing
