// The listener's back-off while it is out of descriptors: the wait before each retry grows
// (10 ms, doubling) to a ceiling of 1 s, so a listener that cannot accept waits instead of
// spinning; an accept that succeeds starts it again at 10 ms.

#include <gtest/gtest.h>

#include <chrono>

#include "palp/console/connection_limit.hpp"

namespace palp::console {
namespace {

using std::chrono::milliseconds;

TEST(AcceptBackoff, GrowsFromTenMillisecondsDoublingToOneSecond) {
  AcceptBackoff backoff;
  EXPECT_EQ(backoff.next(), milliseconds(10));
  EXPECT_EQ(backoff.next(), milliseconds(20));
  EXPECT_EQ(backoff.next(), milliseconds(40));
  milliseconds last{0};
  for (int i = 0; i < 20; ++i) {
    const milliseconds wait = backoff.next();
    EXPECT_GE(wait, last) << "retry " << i;
    EXPECT_LE(wait, milliseconds(1000)) << "retry " << i;
    last = wait;
  }
  EXPECT_EQ(last, milliseconds(1000));
}

TEST(AcceptBackoff, AnAcceptThatSucceedsStartsItAgain) {
  AcceptBackoff backoff;
  for (int i = 0; i < 8; ++i) backoff.next();
  backoff.reset();
  EXPECT_EQ(backoff.next(), milliseconds(10));
}

}  // namespace
}  // namespace palp::console
