#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "palp/devices/sim/clock.hpp"
#include "wait_until.hpp"

namespace palp::devices::sim {
namespace {

using namespace std::chrono_literals;

TEST(SimClock, InstantSleepAdvancesWithoutSleeping) {
  SimClock clock(ClockMode::kInstant);
  EXPECT_EQ(clock.now(), Clock::Duration::zero());
  // Had these slept, the test would not return within its timeout (ten minutes).
  clock.sleep_for(3600s);
  clock.sleep_for(250ms);
  EXPECT_EQ(clock.now(), Clock::Duration(3600s + 250ms));
  EXPECT_TRUE(clock.advance_to(4000s));
  EXPECT_EQ(clock.now(), Clock::Duration(4000s));
  EXPECT_TRUE(clock.advance_to(1s));  // never goes back
  EXPECT_EQ(clock.now(), Clock::Duration(4000s));
}

TEST(SimClock, InstantWaitUntilWakesWhenAnotherThreadSleeps) {
  SimClock clock(ClockMode::kInstant);
  std::atomic<bool> reached{false};
  std::atomic<bool> waiting{false};
  std::thread waiter([&] {
    waiting = true;
    reached = clock.wait_until(Clock::Duration(100ms), 3600s);  // only the clock can end it
  });
  ASSERT_TRUE(::palp::testing::wait_until([&] { return waiting.load(); }));
  clock.sleep_for(50ms);
  EXPECT_FALSE(reached.load());
  clock.sleep_for(50ms);
  waiter.join();
  EXPECT_TRUE(reached.load());
}

TEST(SimClock, InstantWaitUntilTimesOutAndCanBeInterrupted) {
  SimClock clock(ClockMode::kInstant);
  EXPECT_FALSE(clock.wait_until(Clock::Duration(1s), 10ms));
  std::atomic<bool> done{false};
  std::thread waiter([&] {
    clock.wait_until(Clock::Duration(1s), 3600s);  // only an interrupt (or the clock) ends it
    done = true;
  });
  // Interrupted (again, should the first come before it waits) until it has returned.
  const bool interrupted = ::palp::testing::wait_until([&] {
    clock.interrupt_waiters();
    return done.load();
  });
  if (!interrupted) clock.advance_to(Clock::Duration(2s));  // lets it go, to fail below
  waiter.join();
  EXPECT_TRUE(interrupted) << "interrupt_waiters() never woke the waiter";
  EXPECT_TRUE(clock.wait_until(Clock::Duration::zero(), 0ms));
}

TEST(SimClock, ScaledRunsFasterThanTheWall) {
  SimClock clock(ClockMode::kScaled, 1000.0);
  const auto wall0 = std::chrono::steady_clock::now();
  clock.sleep_for(2s);  // 2 ms of wall time
  const auto wall = std::chrono::steady_clock::now() - wall0;
  EXPECT_GE(clock.now(), Clock::Duration(2s));
  EXPECT_GE(wall, 2ms);
  // At least 10 ms of wall time (the wall passing, as the clock reads it): at least 10 s of it.
  const Clock::Duration before = clock.now();
  std::this_thread::sleep_for(10ms);
  EXPECT_GE(clock.now() - before, Clock::Duration(9900ms));
  EXPECT_FALSE(clock.advance_to(Clock::Duration(1000s)));                // only instant mode jumps
  EXPECT_TRUE(clock.wait_until(clock.now() + Clock::Duration(1s), 2s));  // ~1 ms of wall time
}

TEST(SimClock, RealtimeFollowsTheWallAndRejectsBadFactors) {
  SimClock clock(ClockMode::kRealtime, 50.0);  // the factor is ignored in realtime
  EXPECT_EQ(clock.factor(), 1.0);
  clock.sleep_for(3ms);
  EXPECT_GE(clock.now(), Clock::Duration(3ms));
  EXPECT_THROW(SimClock(ClockMode::kScaled, 0.0), std::invalid_argument);
  EXPECT_THROW(parse_clock_mode("fast"), std::invalid_argument);
  EXPECT_EQ(parse_clock_mode("scaled"), ClockMode::kScaled);
}

}  // namespace
}  // namespace palp::devices::sim
