// Wrong tokens counted per address (auth_throttle.hpp) on a clock the test steps, and the
// console's token rules (console_token.hpp).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <string>
#include <vector>

#include "palp/console/auth_throttle.hpp"
#include "palp/console/console_token.hpp"

namespace palp::console {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

struct SteppedClock {
  AuthThrottle::Clock::time_point now{std::chrono::hours(1)};
  AuthThrottle::Now reader() {
    return [this] { return now; };
  }
};

TEST(AuthThrottle, FiveWrongTokensMakeTheAddressWaitLongerEachTime) {
  SteppedClock clock;
  AuthThrottle throttle(clock.reader());
  for (int i = 0; i < 4; ++i) {
    throttle.failed("10.0.0.9");
    EXPECT_EQ(throttle.retry_after("10.0.0.9"), std::nullopt) << "failure " << i + 1;
  }
  throttle.failed("10.0.0.9");
  EXPECT_EQ(throttle.retry_after("10.0.0.9"), 1s);
  EXPECT_EQ(throttle.retry_after("10.0.0.10"), std::nullopt) << "another address is not held";
  clock.now += 1s;
  EXPECT_EQ(throttle.retry_after("10.0.0.9"), std::nullopt);
  throttle.failed("10.0.0.9");
  EXPECT_EQ(throttle.retry_after("10.0.0.9"), 2s);
  clock.now += 2s;
  throttle.failed("10.0.0.9");
  EXPECT_EQ(throttle.retry_after("10.0.0.9"), 4s);
  clock.now += 1500ms;
  EXPECT_EQ(throttle.retry_after("10.0.0.9"), 3s) << "what is left, rounded up";
  // The wait stops doubling at a minute.
  for (int i = 0; i < 20; ++i) {
    if (const auto wait = throttle.retry_after("10.0.0.9")) clock.now += *wait;
    throttle.failed("10.0.0.9");
  }
  EXPECT_EQ(throttle.retry_after("10.0.0.9"), 60s);
}

TEST(AuthThrottle, ARightTokenOrAQuietWindowStartsTheCountAgain) {
  SteppedClock clock;
  AuthThrottle throttle(clock.reader());
  for (int i = 0; i < 4; ++i) throttle.failed("a");
  throttle.succeeded("a");
  for (int i = 0; i < 4; ++i) throttle.failed("a");
  EXPECT_EQ(throttle.retry_after("a"), std::nullopt);
  clock.now += 61s;
  for (int i = 0; i < 4; ++i) throttle.failed("a");
  EXPECT_EQ(throttle.retry_after("a"), std::nullopt) << "the failures a minute ago are forgotten";
  throttle.failed("a");
  EXPECT_TRUE(throttle.retry_after("a").has_value());
}

TEST(AuthThrottle, RemembersABoundedNumberOfAddresses) {
  SteppedClock clock;
  AuthThrottle::Policy policy;
  policy.max_addresses = 3;
  AuthThrottle throttle(clock.reader(), policy);
  for (int i = 0; i < 5; ++i) throttle.failed("first");
  EXPECT_TRUE(throttle.retry_after("first").has_value());
  for (const char* other : {"b", "c", "d"}) {
    clock.now += 1ms;
    throttle.failed(other);
  }
  EXPECT_EQ(throttle.retry_after("first"), std::nullopt) << "the oldest was forgotten";
}

TEST(ConsoleToken, AtLeastSixteenCharactersWithNoSpace) {
  EXPECT_EQ(token_weakness("0123456789abcdef"), std::nullopt);
  for (const std::string& weak : {std::string(" "), std::string("a"), std::string("0123456789abcde")}) {
    const auto why = token_weakness(weak);
    ASSERT_TRUE(why.has_value()) << "'" << weak << "'";
  }
  EXPECT_THAT(*token_weakness("0123456789abcde"), HasSubstr("fewer than 16"));
  for (const std::string& bad : std::vector<std::string>{"0123456789 abcdef", "0123456789abcdef\n",
                                                         std::string("0123456789\0abcdef", 17),
                                                         "0123456789;abcdef", "0123456789abcdéf"}) {
    ASSERT_TRUE(token_weakness(bad).has_value()) << bad;
    EXPECT_THAT(*token_weakness(bad), HasSubstr("byte 0x"));
  }
}

TEST(ConsoleToken, AGeneratedTokenIs256BitsOfUrlSafeText) {
  std::set<std::string> seen;
  for (int i = 0; i < 50; ++i) {
    const std::string token = generate_token();
    EXPECT_EQ(token.size(), 43u);  // 256 bits at 6 a character
    EXPECT_EQ(token.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_"),
              std::string::npos)
        << token;
    EXPECT_EQ(token_weakness(token), std::nullopt);
    seen.insert(token);
  }
  EXPECT_EQ(seen.size(), 50u);
}

}  // namespace
}  // namespace palp::console
