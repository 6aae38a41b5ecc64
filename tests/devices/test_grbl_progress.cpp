// A move is waited for while it progresses, and a controller is looked at without being
// touched: scripted GRBL peers that are slower than their settings, held by the operator,
// stalled, silent, or just booted.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <vector>

#include <fmt/format.h>

#include "palp/devices/grbl/grbl_controller.hpp"
#include "test_grbl_fake.hpp"

namespace palp::devices::grbl {
namespace {

using namespace std::chrono_literals;
using testing::kBanner;
using testing::kIdleReport;
using testing::kSettingsDump;
using Chunk = FakeTransport::Chunk;
using Reply = FakeTransport::Reply;
using ::testing::HasSubstr;

// The report for poll number `n` (1 = connect's '?'); `done` answers the dwell with ok
// after that report.
struct Script {
  std::function<std::string(int n)> report;
  std::function<bool(int n)> done = [](int) { return false; };
};

std::string run_report(const char* state, double x) {
  return fmt::format("<{}|MPos:{:.3f},0.000,0.000|FS:600,0>\r\n", state, x);
}

std::unique_ptr<FakeTransport> scripted(const Script& script, int* polls) {
  auto fake = std::make_unique<FakeTransport>("stage");
  fake->on_byte(grbl_rt::kSoftReset, {kBanner});
  fake->on_line("$$", {kSettingsDump});
  fake->responder([script, polls](const std::string& w, bool realtime) -> std::optional<Reply> {
    if (!realtime) return w == "G4 P0" ? Reply{} : Reply{"ok\r\n"};
    if (w != "?") return std::nullopt;
    ++*polls;
    std::string r = script.report(*polls);
    if (script.done(*polls)) r += "ok\r\n";
    return Reply{r};
  });
  return fake;
}

struct Rig {
  FakeTransport* fake = nullptr;
  std::shared_ptr<ManualClock> clock = std::make_shared<ManualClock>();
  std::unique_ptr<GrblController> grbl;
  int polls = 0;

  Rig(const Script& script, const GrblControllerOptions& o = {}) {
    auto f = scripted(script, &polls);
    fake = f.get();
    grbl = std::make_unique<GrblController>(std::move(f), clock, o);
    auto s = grbl->connect();
    EXPECT_TRUE(s) << s.error().describe();
    fake->clear_written();
  }
  Status move_x(double x_mm) {
    AxisTargets t;
    t.x_mm = x_mm;
    return grbl->move_to(t, 600.0);
  }
};

// 10 mm at 600 mm/min and 50 mm/s^2 plans as 1.2 s; this peer takes 30 s and reports
// Run with the position creeping forward the whole time.
TEST(GrblProgress, SlowMoveThatProgressesIsWaitedFor) {
  for (const SyncMode sync : {SyncMode::kDwell, SyncMode::kPoll}) {
    constexpr int kLast = 150;  // 150 polls of 200 ms
    Script script;
    script.report = [](int n) {
      if (n <= 2) return std::string(kIdleReport);
      return n < kLast ? run_report("Run", 10.0 * n / kLast) : run_report("Idle", 10.0);
    };
    script.done = [](int n) { return n >= kLast; };
    GrblControllerOptions o;
    o.sync = sync;
    Rig rig(script, o);
    auto s = rig.move_x(10.0);
    ASSERT_TRUE(s) << s.error().describe();
    EXPECT_EQ(rig.polls, kLast);
    EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 0u);
  }
}

TEST(GrblProgress, FrozenPositionInRunIsAStallTimeoutWithoutReset) {
  for (const SyncMode sync : {SyncMode::kDwell, SyncMode::kPoll}) {
    Script script;
    script.report = [](int n) { return n <= 2 ? std::string(kIdleReport) : run_report("Run", 2.5); };
    GrblControllerOptions o;
    o.sync = sync;
    o.stall_timeout = 3s;
    Rig rig(script, o);
    auto s = rig.move_x(10.0);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, DeviceErrorKind::kTimeout);
    EXPECT_THAT(s.error().message, HasSubstr("stalled"));
    EXPECT_THAT(s.error().message, HasSubstr("3.0 s"));
    EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 0u);
    // One report to start from, then 3 s of 200 ms polls with the position unchanged.
    EXPECT_EQ(rig.polls, 2 + 1 + 15);
  }
}

TEST(GrblProgress, LongHoldIsWaitedForThenResumes) {
  for (const SyncMode sync : {SyncMode::kDwell, SyncMode::kPoll}) {
    // Moving for polls 3..9, held (position frozen) for polls 10..609 (two minutes), then
    // moving again and done at poll 620.
    Script script;
    script.report = [](int n) {
      if (n <= 2) return std::string(kIdleReport);
      if (n < 10) return run_report("Run", 0.1 * n);
      if (n < 610) return run_report(n < 12 ? "Hold:1" : "Hold:0", 1.0);
      if (n < 620) return run_report("Run", 1.0 + 0.5 * (n - 609));
      return run_report("Idle", 10.0);
    };
    script.done = [](int n) { return n >= 620; };
    GrblControllerOptions o;
    o.sync = sync;
    o.stall_timeout = 2s;
    Rig rig(script, o);
    auto s = rig.move_x(10.0);
    ASSERT_TRUE(s) << s.error().describe();
    EXPECT_EQ(rig.polls, 620);
    EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 0u);
  }
}

struct HoldLog final : HoldObserver {
  std::vector<bool> changes;
  void on_hold_changed(bool held) override { changes.push_back(held); }
};

// Moving for polls 3..5, held (Hold:1 decelerating, then Hold:0) from poll 6 until
// `release` (never if 0), then moving again and done 5 polls later.
Script held_move(int release) {
  Script script;
  script.report = [release](int n) {
    if (n <= 2) return std::string(kIdleReport);
    if (n < 6) return run_report("Run", 0.1 * n);
    if (release == 0 || n < release) return run_report(n < 8 ? "Hold:1" : "Hold:0", 0.7);
    if (n < release + 5) return run_report("Run", 0.7 + 0.5 * (n - release + 1));
    return run_report("Idle", 10.0);
  };
  script.done = [release](int n) { return release != 0 && n >= release + 5; };
  return script;
}

TEST(GrblProgress, AHoldIsCountedOnceAndToldToTheObserver) {
  for (const SyncMode sync : {SyncMode::kDwell, SyncMode::kPoll}) {
    GrblControllerOptions o;
    o.sync = sync;
    Rig rig(held_move(40), o);
    HoldLog log;
    rig.grbl->set_hold_observer(&log);
    const std::atomic<bool> stop{false};
    rig.grbl->set_stop_request(&stop);
    EXPECT_EQ(rig.grbl->holds_seen(), 0u);
    auto s = rig.move_x(10.0);
    ASSERT_TRUE(s) << s.error().describe();
    EXPECT_EQ(rig.grbl->holds_seen(), 1u) << "Hold:1 and Hold:0 are one hold";
    EXPECT_EQ(log.changes, (std::vector<bool>{true, false}));
    EXPECT_FALSE(rig.grbl->held());
    EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 0u);
  }
}

TEST(GrblProgress, AStopDuringAHoldGivesTheMoveUpOnceStoppedKeepingThePosition) {
  for (const SyncMode sync : {SyncMode::kDwell, SyncMode::kPoll}) {
    GrblControllerOptions o;
    o.sync = sync;
    std::atomic<bool> stop{false};
    Script script = held_move(0);  // the operator never releases
    std::size_t resets_while_decelerating = 99;
    Rig rig(script, o);
    HoldLog log;
    rig.grbl->set_hold_observer(&log);
    rig.grbl->set_stop_request(&stop);
    // The stop comes while the hold still decelerates (Hold:1): the move is given up only
    // once the controller stands still (Hold:0), when GRBL's reset keeps the position.
    rig.fake->responder([&](const std::string& w, bool realtime) -> std::optional<Reply> {
      if (!realtime) return w == "G4 P0" ? Reply{} : Reply{"ok\r\n"};
      if (w != "?") return std::nullopt;
      ++rig.polls;
      if (rig.polls == 6) stop = true;
      if (rig.polls == 8) resets_while_decelerating = rig.fake->count_written_byte(grbl_rt::kSoftReset);
      return Reply{script.report(rig.polls)};
    });
    auto s = rig.move_x(10.0);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, DeviceErrorKind::kInterrupted) << s.error().describe();
    EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 1u);
    EXPECT_EQ(resets_while_decelerating, 0u) << "not while decelerating";
    EXPECT_FALSE(rig.grbl->position_lost());
    EXPECT_EQ(log.changes, (std::vector<bool>{true, false}));
  }
}

// hold_on_stop: the hold went out just as the move ended, so GRBL sits in a hold while idle;
// the driver releases it with cycle start and the move counts as done.
TEST(GrblProgress, AStopHoldThatCameAfterTheMoveEndedIsReleased) {
  GrblControllerOptions o;
  o.sync = SyncMode::kDwell;
  o.hold_on_stop = true;
  std::atomic<bool> stop{false};
  Script script;
  script.report = [](int) { return std::string(kIdleReport); };
  Rig rig(script, o);
  rig.grbl->set_stop_request(&stop);
  bool hold_pressed = false;
  rig.fake->responder([&](const std::string& w, bool realtime) -> std::optional<Reply> {
    if (!realtime) return w == "G4 P0" ? Reply{} : Reply{"ok\r\n"};
    if (w == "!") {
      hold_pressed = true;
      return Reply{"ok\r\n"};  // the dwell's: the move had just ended
    }
    if (w == "~") {
      hold_pressed = false;
      return Reply{};
    }
    if (w != "?") return std::nullopt;
    stop = true;  // from the first poll of the move on
    if (hold_pressed) return Reply{run_report("Hold:0", 10.0)};
    return Reply{run_report("Run", 9.0 + 0.1 * ++rig.polls)};
  });
  auto s = rig.move_x(10.0);
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kFeedHold), 1u);
  EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kCycleStart), 1u);
  EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 0u);
  EXPECT_FALSE(hold_pressed);
}

// GRBL parses no line while held: a move sent during a hold (pressed while the stage stood
// still) gets its ok only after cycle start, which may be minutes later.
TEST(GrblProgress, AMoveSentDuringAHoldWaitsForTheReleaseInsteadOfTimingOut) {
  for (const SyncMode sync : {SyncMode::kDwell, SyncMode::kPoll}) {
    GrblControllerOptions o;
    o.sync = sync;
    constexpr int kRelease = 60;  // 12 s of polls, far beyond command_timeout (2 s)
    Rig rig(held_move(0), o);
    bool line_answered = false;
    rig.fake->responder([&](const std::string& w, bool realtime) -> std::optional<Reply> {
      if (!realtime) return Reply{};  // neither the move nor its dwell is parsed while held
      if (w != "?") return std::nullopt;
      ++rig.polls;
      if (rig.polls < kRelease) return Reply{run_report("Hold:0", 0.0)};
      std::string r = run_report("Idle", 10.0);
      if (!line_answered) r += sync == SyncMode::kDwell ? "ok\r\nok\r\n" : "ok\r\n";
      line_answered = true;
      return Reply{r};
    });
    auto s = rig.move_x(10.0);
    ASSERT_TRUE(s) << s.error().describe();
    EXPECT_GE(rig.polls, kRelease);
    EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 0u);
  }
}

TEST(GrblProgress, SilentControllerIsATimeoutWithoutReset) {
  for (const SyncMode sync : {SyncMode::kDwell, SyncMode::kPoll}) {
    Script script;
    script.report = [](int n) {
      return n <= 3 ? run_report(n <= 2 ? "Idle" : "Run", 0.1 * n) : std::string();
    };
    GrblControllerOptions o;
    o.sync = sync;
    Rig rig(script, o);
    auto s = rig.move_x(10.0);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, DeviceErrorKind::kTimeout);
    EXPECT_THAT(s.error().message, HasSubstr("not answering"));
    EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 0u);
  }
}

// ---- connect: looking does not touch --------------------------------------------------------

TEST(GrblConnect, AnsweringControllerIsNotReset) {
  auto fake = testing::make_grbl_fake("stage", "<Jog|MPos:3.000,0.000,0.000|FS:100,0>\r\n");
  auto* f = fake.get();
  GrblController grbl(std::move(fake), std::make_shared<ManualClock>());
  auto s = grbl.connect();
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(f->count_written_byte(grbl_rt::kSoftReset), 0u);
  EXPECT_EQ(f->written_bytes(), "?$$\n");
  ASSERT_TRUE(grbl.last_snapshot());
  EXPECT_EQ(grbl.last_snapshot()->status.state, GrblState::kJog);
  EXPECT_DOUBLE_EQ(grbl.settings().max_travel_mm[1], 150.0);
}

TEST(GrblConnect, RunningControllerIsNotAskedForSettingsUntilItMoves) {
  auto fake = testing::make_grbl_fake("stage", "<Run|MPos:3.000,0.000,0.000|FS:100,0>\r\n");
  auto* f = fake.get();
  GrblController grbl(std::move(fake), std::make_shared<ManualClock>());
  ASSERT_TRUE(grbl.connect());
  EXPECT_EQ(f->written_bytes(), "?");  // `$$` in a cycle would be error:8
}

TEST(GrblConnect, ResetOnConnectResets) {
  auto fake = testing::make_grbl_fake();
  auto* f = fake.get();
  GrblControllerOptions o;
  o.reset_on_connect = true;
  GrblController grbl(std::move(fake), std::make_shared<ManualClock>(), o);
  ASSERT_TRUE(grbl.connect());
  EXPECT_EQ(f->count_written_byte(grbl_rt::kSoftReset), 1u);
  EXPECT_EQ(grbl.banner(), "Grbl 1.1h ['$' for help]");
}

TEST(GrblConnect, ControllerThatDoesNotAnswerIsReset) {
  auto fake = std::make_unique<FakeTransport>("stage");
  auto* f = fake.get();
  bool reset = false;
  fake->on_line("$$", {kSettingsDump});
  fake->responder([&reset](const std::string& w, bool realtime) -> std::optional<Reply> {
    if (!realtime) return Reply{"ok\r\n"};
    if (w == "\x18") {
      reset = true;
      return Reply{kBanner};
    }
    if (w == "?" && reset) return Reply{kIdleReport};
    return Reply{};  // a wedged controller: '?' unanswered until reset
  });
  GrblController grbl(std::move(fake), std::make_shared<ManualClock>());
  auto s = grbl.connect();
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(f->count_written_byte(grbl_rt::kSoftReset), 1u);
  EXPECT_EQ(f->written_bytes(), std::string("?\x18$$\n?", 6));
}

// A board that resets when its port opens: the banner arrives, and the first '?' went to
// its bootloader. The driver reads the banner, asks again, and applies the boot-alarm
// policy to the lock the banner announced, without a reset of its own.
TEST(GrblConnect, BootBannerIsReadAndItsAlarmHandled) {
  auto fake = std::make_unique<FakeTransport>("stage");
  auto* f = fake.get();
  fake->push(Chunk{kBanner + "[MSG:'$H'|'$X' to unlock]\r\n", 500ms});
  fake->expect_byte('?', {});  // lost in the bootloader
  fake->on_byte('?', {"<Alarm|MPos:0.000,0.000,0.000|FS:0,0>\r\n"});
  fake->on_line("$$", {"$22=1\r\n$130=200\r\nok\r\n"});
  fake->on_line("$X", {"[MSG:Caution: Unlocked]\r\nok\r\n"});
  GrblController grbl(std::move(fake), std::make_shared<ManualClock>());
  auto s = grbl.connect();
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(f->count_written_byte(grbl_rt::kSoftReset), 0u);
  EXPECT_EQ(f->count_written("$X"), 1u);
  EXPECT_EQ(grbl.banner(), "Grbl 1.1h ['$' for help]");
}

TEST(GrblConnect, ReportPolicyLeavesTheAlarm) {
  auto fake = testing::make_grbl_fake("stage", "<Alarm|MPos:0.000,0.000,0.000|FS:0,0>\r\n");
  auto* f = fake.get();
  GrblControllerOptions o;
  o.boot_alarm = BootAlarmPolicy::kReport;
  GrblController grbl(std::move(fake), std::make_shared<ManualClock>(), o);
  ASSERT_TRUE(grbl.connect());
  EXPECT_EQ(f->written_bytes(),
            "?");  // `$$` waits for the first motion (after a hard limit it goes unanswered)
  EXPECT_EQ(grbl.last_snapshot()->status.state, GrblState::kAlarm);
}

}  // namespace
}  // namespace palp::devices::grbl
