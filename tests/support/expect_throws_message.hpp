#pragma once
// PALP_EXPECT_THROWS_MESSAGE(statement, ExceptionType, pattern): `statement` throws an
// ExceptionType whose what() contains `pattern` as a substring or matches it as an ECMAScript
// regular expression (searched, not anchored). On failure it prints the actual message, or
// what was thrown instead, or that nothing was. PALP_ASSERT_THROWS_MESSAGE ends the test.
//
//   PALP_EXPECT_THROWS_MESSAGE(load_scan_config(path), ConfigError, "grid.spacing_mm");

#include <exception>
#include <regex>
#include <string>
#include <type_traits>

#include <gtest/gtest.h>

namespace palp::testing {

// `message` contains `pattern`, or a search for the regular expression `pattern` finds it.
inline bool message_matches(const std::string& message, const std::string& pattern) {
  if (message.find(pattern) != std::string::npos) return true;
  try {
    return std::regex_search(message, std::regex(pattern));
  } catch (const std::regex_error&) {
    return false;  // not a regular expression: the substring test was the test
  }
}

// Runs `statement` and says whether it threw an E whose message matches `pattern`; if not,
// what happened instead (the actual message, another exception, nothing).
template <typename E, typename Statement>
::testing::AssertionResult throws_message(Statement&& statement, const char* statement_text,
                                          const char* type_text, const std::string& pattern) {
  const auto expected = [&] {
    return ::testing::AssertionFailure() << "Expected: " << statement_text << " throws " << type_text
                                         << " with a message matching \"" << pattern << "\"\n  Actual: ";
  };
  try {
    statement();
  } catch (const std::exception& e) {
    if constexpr (!std::is_same_v<E, std::exception>) {
      if (dynamic_cast<const E*>(&e) == nullptr)
        return expected() << "another exception: \"" << e.what() << "\"";
    }
    if (message_matches(e.what(), pattern)) return ::testing::AssertionSuccess();
    return expected() << "the message \"" << e.what() << "\"";
  } catch (...) {
    return expected() << "something that is not a std::exception";
  }
  return expected() << "it throws nothing";
}

}  // namespace palp::testing

// `statement` may be an expression or a declaration (it runs in a lambda of its own, capturing
// by reference); more context can be streamed after the macro, as after EXPECT_*.
#define PALP_THROWS_MESSAGE_IMPL_(statement, exception_type, pattern, fail)                            \
  GTEST_AMBIGUOUS_ELSE_BLOCKER_                                                                        \
  if (const ::testing::AssertionResult palp_throws_ = ::palp::testing::throws_message<exception_type>( \
          [&] { statement; }, #statement, #exception_type, (pattern)))                                 \
    ;                                                                                                  \
  else                                                                                                 \
    fail() << palp_throws_.message()

#define PALP_EXPECT_THROWS_MESSAGE(statement, exception_type, pattern) \
  PALP_THROWS_MESSAGE_IMPL_(statement, exception_type, pattern, ADD_FAILURE)
#define PALP_ASSERT_THROWS_MESSAGE(statement, exception_type, pattern) \
  PALP_THROWS_MESSAGE_IMPL_(statement, exception_type, pattern, GTEST_FAIL)
