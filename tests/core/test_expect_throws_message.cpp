// PALP_EXPECT_THROWS_MESSAGE, the suites' check of an exception's message: it passes on a
// substring or a regular expression, and its failures say what happened instead (the actual
// message, another exception, nothing thrown).

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "expect_throws_message.hpp"

namespace {

void throws_range(const std::string& message) { throw std::out_of_range(message); }

TEST(ExpectThrowsMessage, PassesOnASubstringOrARegularExpression) {
  PALP_EXPECT_THROWS_MESSAGE(throws_range("grid.spacing_mm: must be > 0"), std::out_of_range, "spacing_mm");
  PALP_EXPECT_THROWS_MESSAGE(throws_range("grid.spacing_mm: must be > 0"), std::logic_error,
                             R"(must be > \d)");
  PALP_EXPECT_THROWS_MESSAGE(throws_range("(unbalanced"), std::exception, "(unbalanced");  // not a regex
  PALP_EXPECT_THROWS_MESSAGE(const std::string s = std::string().substr(1), std::out_of_range, "substr");
}

TEST(ExpectThrowsMessage, AMismatchPrintsTheActualMessage) {
  EXPECT_NONFATAL_FAILURE(
      PALP_EXPECT_THROWS_MESSAGE(throws_range("the real message"), std::out_of_range, "other"),
      "the real message");
}

TEST(ExpectThrowsMessage, AnotherExceptionOrNoneFails) {
  EXPECT_NONFATAL_FAILURE(PALP_EXPECT_THROWS_MESSAGE(throws_range("x"), std::invalid_argument, "x"),
                          "another exception");
  EXPECT_NONFATAL_FAILURE(PALP_EXPECT_THROWS_MESSAGE(static_cast<void>(0), std::exception, "x"),
                          "it throws nothing");
  EXPECT_NONFATAL_FAILURE(PALP_EXPECT_THROWS_MESSAGE(throws_range("x"), std::out_of_range, "y") << "context",
                          "context");
}

}  // namespace
