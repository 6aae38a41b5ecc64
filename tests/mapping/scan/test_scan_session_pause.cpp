// Pausing a scan session: the probe in progress finishes, the tip is retracted and the session
// holds between points until resumed (or stopped), and every event it logs reaches its listener.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "test_scan_session_support.hpp"
#include "wait_until.hpp"

namespace palp::scan {
namespace {

using testing::read_fixture;
using testing::ScanHarness;

TEST(ScanSessionPause, HoldsRetractedBetweenPointsUntilResumed) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  std::atomic<bool> stop{false};
  std::atomic<bool> pause{false};
  ScanHarness::Controls controls;
  controls.pause = &pause;
  std::vector<std::string> heard;  // on the session's thread
  std::atomic<bool> holding{false};
  controls.on_event = [&](storage::EventLevel, const std::string& kind, const std::string&) {
    heard.push_back(kind);
    if (kind == "pause") holding.store(true);
  };
  int held_at = -1;
  bool in_contact_while_paused = true;
  std::thread operator_thread;
  controls.on_progress = [&](const ScanProgress& p) {
    if (p.done == 5) {
      pause.store(true);
      held_at = p.done;
      operator_thread = std::thread([&] {
        // Once the session holds (it logged "pause"), it touches neither devices nor database:
        // the tip is out, nothing more is probed; then it resumes.
        EXPECT_TRUE(::palp::testing::wait_until([&] { return holding.load(); })) << "the session never held";
        // However often it is looked at while held.
        in_contact_while_paused = false;
        for (int look = 0; look < 20; ++look) {
          in_contact_while_paused = in_contact_while_paused || h.world().contact().contact.in_contact;
          EXPECT_EQ(h.repo().count_samples(h.scan_id()), 5) << "probed while paused (look " << look << ")";
        }
        pause.store(false);
      });
    }
  };
  const ScanResult r = h.run(stop, controls);
  operator_thread.join();
  EXPECT_EQ(held_at, 5);
  EXPECT_FALSE(in_contact_while_paused) << "the tip stays in the sample while paused";
  EXPECT_EQ(r.end, ScanEnd::kComplete);
  EXPECT_EQ(r.total_samples, 24);
  const auto pause_at = std::find(heard.begin(), heard.end(), "pause");
  ASSERT_NE(pause_at, heard.end());
  EXPECT_NE(std::find(pause_at, heard.end(), "resume"), heard.end());
  EXPECT_EQ(heard.back(), "complete");
  // The listener hears what the session stores, nothing else (the "start" event is the
  // lifecycle's, stored when the scan was recorded).
  const auto stored = h.repo().list_events(h.scan_id());
  ASSERT_FALSE(stored.empty());
  EXPECT_EQ(stored.front().kind, "start");
  EXPECT_EQ(stored.size(), heard.size() + 1);
}

TEST(ScanSessionPause, AStopEndsTheHoldInterrupted) {
  ScanHarness h(read_fixture("test_one_ball.toml"));
  std::atomic<bool> stop{false};
  std::atomic<bool> pause{false};
  ScanHarness::Controls controls;
  controls.pause = &pause;
  std::atomic<bool> holding{false};
  controls.on_event = [&](storage::EventLevel, const std::string& kind, const std::string&) {
    if (kind == "pause") holding.store(true);
  };
  std::thread stopper;
  controls.on_progress = [&](const ScanProgress& p) {
    if (p.done == 3) {
      pause.store(true);
      stopper = std::thread([&] {  // the operator stops the held scan
        EXPECT_TRUE(::palp::testing::wait_until([&] { return holding.load(); })) << "the session never held";
        stop.store(true);
      });
    }
  };
  const ScanResult r = h.run(stop, controls);
  stopper.join();
  EXPECT_EQ(r.end, ScanEnd::kInterrupted);
  EXPECT_EQ(r.total_samples, 3);
  EXPECT_EQ(h.status(), storage::ScanStatus::kInterrupted);
}

}  // namespace
}  // namespace palp::scan
