// GRBL 1.1h emulator, byte level: what a host reads back for what it writes.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <regex>
#include <string>

#include "palp/devices/sim/grbl_emulator.hpp"
#include "palp/devices/sim/world.hpp"

namespace palp::devices::sim {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

constexpr const char* kBanner = "\r\nGrbl 1.1h ['$' for help]\r\n";
constexpr const char* kUnlock = "[MSG:'$H'|'$X' to unlock]\r\n";

WorldConfig instant_config() {
  WorldConfig c;
  c.clock.mode = ClockMode::kInstant;
  return c;
}

struct Rig {
  explicit Rig(WorldConfig c = instant_config(), GrblEmulatorOptions o = {})
      : world(std::move(c)), emu(world, Unit::kStage, o) {}
  std::string send(std::string_view bytes) {
    emu.receive(bytes);
    return emu.take_output();
  }
  std::string status() { return send("?"); }
  void let_time_pass(Duration d) { world.clock()->sleep_for(d); }
  World world;
  GrblEmulator emu;
};

TEST(SimGrblEmulator, PowerUpPrintsTheBanner) {
  Rig rig;
  EXPECT_EQ(rig.emu.take_output(), kBanner);
  rig.emu.connect();
  EXPECT_EQ(rig.emu.take_output(), kBanner);
}

TEST(SimGrblEmulator, HomingEnabledBootsLockedInAlarm) {
  WorldConfig c = instant_config();
  c.stage.homing_enabled = true;
  Rig rig(c);
  EXPECT_EQ(rig.emu.take_output(), std::string(kBanner) + kUnlock);
  EXPECT_EQ(rig.send("G0 X1\n"), "error:9\r\n");
  EXPECT_EQ(rig.status().substr(0, 7), "<Alarm|");
  EXPECT_EQ(rig.send("$X\n"), "[MSG:Caution: Unlocked]\r\nok\r\n");
  EXPECT_EQ(rig.status().substr(0, 6), "<Idle|");
}

TEST(SimGrblEmulator, EveryLineGetsOneAnswerEmptyOnesToo) {
  Rig rig;
  rig.emu.take_output();
  EXPECT_EQ(rig.send("\n"), "ok\r\n");
  EXPECT_EQ(rig.send("G21\nG90\n"), "ok\r\nok\r\n");
  // '\r' and '\n' both end a line: CRLF answers twice, like real GRBL.
  EXPECT_EQ(rig.send("G21\r\n"), "ok\r\nok\r\n");
  // Split across reads: the answer comes with the line end.
  EXPECT_EQ(rig.send("G9"), "");
  EXPECT_EQ(rig.send("1\n"), "ok\r\n");
  // Comments and whitespace vanish; lower case is raised.
  EXPECT_EQ(rig.send("g91 (relative) ; rest\n"), "ok\r\n");
}

TEST(SimGrblEmulator, LinesOver79CharactersAreError11) {
  Rig rig;
  rig.emu.take_output();
  auto line_of = [](std::size_t n) {
    std::string s = "G4P0.";
    s += std::string(n - s.size(), '0');
    return s;
  };
  ASSERT_EQ(line_of(79).size(), 79u);
  EXPECT_EQ(rig.send(line_of(79) + "\n"), "ok\r\n");
  EXPECT_EQ(rig.send(line_of(80) + "\n"), "error:11\r\n");
  // Spaces are not counted (they never reach the line buffer).
  EXPECT_EQ(rig.send("G4 " + std::string(100, ' ') + "P0\n"), "ok\r\n");
}

TEST(SimGrblEmulator, ReceiveBufferKeeps127BytesAndDropsTheRest) {
  Rig rig;
  rig.emu.take_output();
  rig.send(std::string(200, 'A'));
  EXPECT_EQ(rig.emu.rx_buffered(), 127u);
  EXPECT_EQ(rig.emu.rx_dropped(), 73u);
  // Real-time bytes never enter the buffer, even when it is full.
  EXPECT_EQ(rig.status().substr(0, 6), "<Idle|");
  // The line end does not fit either: the host is stuck until it resets.
  EXPECT_EQ(rig.send("\n"), "");
  EXPECT_EQ(rig.emu.rx_dropped(), 74u);
  EXPECT_EQ(rig.send("\x18"), kBanner);
  EXPECT_EQ(rig.emu.rx_buffered(), 0u);
}

TEST(SimGrblEmulator, StatusReportFieldsAndRefreshCounters) {
  GrblEmulatorOptions o;
  o.status_mask = 3;  // MPos + buffer state
  Rig rig(instant_config(), o);
  rig.emu.take_output();
  EXPECT_EQ(rig.status(), "<Idle|MPos:50.000,25.000,0.000|Bf:15,128|FS:0,0|Pn:Z|WCO:0.000,0.000,0.000>\r\n");
  EXPECT_EQ(rig.status(), "<Idle|MPos:50.000,25.000,0.000|Bf:15,128|FS:0,0|Pn:Z|Ov:100,100,100>\r\n");
  int wco = 0;
  for (int i = 0; i < 20; ++i) wco += rig.status().find("|WCO:") != std::string::npos;
  EXPECT_EQ(wco, 2);  // every 10th report while idle
  EXPECT_EQ(rig.send("$10=0\n"), "ok\r\n");
  EXPECT_THAT(rig.status(), HasSubstr("|WPos:50.000,25.000,0.000|FS:0,0"));
}

TEST(SimGrblEmulator, RelativeMoveRunsAndDwellAnswersWhenDrained) {
  Rig rig;
  rig.emu.take_output();
  EXPECT_EQ(rig.send("G91 G1 X1 F600\n"), "ok\r\n");
  const Duration t0 = rig.world.now();
  EXPECT_EQ(rig.status().substr(0, 5), "<Run|");
  // G4 P0 only answers once the planner has drained; an instant clock jumps there.
  EXPECT_EQ(rig.send("G4 P0\n"), "ok\r\n");
  const Duration took = rig.world.now() - t0;
  EXPECT_GT(took, 90ms);  // 1 mm at 10 mm/s plus acceleration
  EXPECT_LT(took, 200ms);
  EXPECT_EQ(rig.status().substr(0, 29), "<Idle|MPos:51.000,25.000,0.00");
  // Absolute, machine coordinates, as the driver sends them.
  EXPECT_EQ(rig.send("G90 G53 G1 X10 Y5.5 Z2 F1200\nG4 P0\n"), "ok\r\nok\r\n");
  EXPECT_THAT(rig.status(), HasSubstr("MPos:10.000,5.500,2.000"));
}

TEST(SimGrblEmulator, StatusPollAfterSleepingSeesTheMoveDone) {
  Rig rig;
  rig.emu.take_output();
  rig.send("G91 G0 Y-5\n");
  EXPECT_EQ(rig.status().substr(0, 5), "<Run|");
  rig.let_time_pass(2s);
  EXPECT_EQ(rig.status().substr(0, 29), "<Idle|MPos:50.000,20.000,0.00");
}

TEST(SimGrblEmulator, LinesWaitBehindABlockedDwell) {
  Rig rig;
  rig.emu.take_output();
  rig.send("G91 G1 X2 F60\n");  // 2 s
  // With a real-time clock the dwell would hold back the next line; instant moves on.
  EXPECT_EQ(rig.send("G4 P0\nG4 P0.5\n"), "ok\r\nok\r\n");
  EXPECT_FALSE(rig.emu.waiting_for_motion());
}

TEST(SimGrblEmulator, RealtimeClockDwellWaitsForTime) {
  WorldConfig c;
  c.clock.mode = ClockMode::kScaled;
  c.clock.factor = 100.0;  // 100 simulated s per wall s
  Rig rig(c);
  rig.emu.take_output();
  EXPECT_EQ(rig.send("G91 G1 X1 F600\nG4 P0\nG21\n"), "ok\r\n");
  EXPECT_TRUE(rig.emu.waiting_for_motion());
  const auto next = rig.emu.next_event();
  ASSERT_TRUE(next.has_value());
  ASSERT_TRUE(rig.world.clock()->wait_until(*next, 5s));
  rig.emu.advance();
  EXPECT_EQ(rig.emu.take_output(), "ok\r\nok\r\n");
}

TEST(SimGrblEmulator, SoftLimitRaisesAlarm2AndHaltsUntilReset) {
  Rig rig;
  rig.emu.take_output();
  EXPECT_EQ(rig.send("G90 G1 X500 F600\n"), "ALARM:2\r\n[MSG:Reset to continue]\r\n");
  EXPECT_TRUE(rig.emu.critical_halt());
  EXPECT_EQ(rig.send("$X\n"), "");  // ignored until reset
  EXPECT_EQ(rig.status().substr(0, 7), "<Alarm|");
  EXPECT_EQ(rig.send("\x18"), std::string(kBanner) + kUnlock);
  EXPECT_EQ(rig.send("G0 X1\n"), "error:9\r\n");
  EXPECT_EQ(rig.send("$X\n"), "[MSG:Caution: Unlocked]\r\nok\r\n");
  EXPECT_EQ(rig.send("G0 X1\n"), "ok\r\n");
}

TEST(SimGrblEmulator, ResetWhileMovingIsAlarm3AndLocks) {
  Rig rig;
  rig.emu.take_output();
  rig.send("G91 G1 X10 F600\n");
  rig.let_time_pass(200ms);
  EXPECT_EQ(rig.send("\x18"), std::string("ALARM:3\r\n") + kBanner + kUnlock);
  EXPECT_EQ(rig.send("G0 X1\n"), "error:9\r\n");
  const std::string st = rig.status();
  EXPECT_EQ(st.substr(0, 7), "<Alarm|");
  EXPECT_THAT(st, ::testing::Not(HasSubstr("MPos:50.000")));  // stopped part way
}

TEST(SimGrblEmulator, ResetWhileIdleKeepsStateAndPosition) {
  Rig rig;
  rig.emu.take_output();
  rig.send("G91 G0 X3\nG4 P0\n");
  EXPECT_EQ(rig.send("\x18"), kBanner);
  EXPECT_THAT(rig.status(), HasSubstr("MPos:53.000,25.000,0.000"));
  // The parser's modes are reset (G90 again).
  EXPECT_THAT(rig.send("$G\n"), HasSubstr("G90"));
}

TEST(SimGrblEmulator, HoldThenResume) {
  Rig rig;
  rig.emu.take_output();
  rig.send("G91 G1 X10 F600\n");
  rig.let_time_pass(300ms);
  rig.send("!");
  EXPECT_EQ(rig.status().substr(0, 8), "<Hold:1|");
  rig.let_time_pass(1s);
  const std::string held = rig.status();
  EXPECT_EQ(held.substr(0, 8), "<Hold:0|");
  rig.let_time_pass(1s);
  EXPECT_EQ(rig.status().substr(11, 6), held.substr(11, 6));  // not moving
  rig.send("~");
  EXPECT_EQ(rig.status().substr(0, 5), "<Run|");
  EXPECT_EQ(rig.send("G4 P0\n"), "ok\r\n");
  EXPECT_THAT(rig.status(), HasSubstr("MPos:60.000"));
}

TEST(SimGrblEmulator, CycleStartIsIgnoredWhileDeceleratingAndNoLineRunsWhileHeld) {
  Rig rig;
  rig.emu.take_output();
  rig.send("G91 G1 X10 F600\n");
  rig.let_time_pass(300ms);
  rig.send("!");
  EXPECT_EQ(rig.status().substr(0, 8), "<Hold:1|");
  rig.send("~");  // GRBL resumes only a complete hold
  EXPECT_EQ(rig.status().substr(0, 8), "<Hold:1|");
  rig.let_time_pass(1s);
  const std::string held = rig.status();
  ASSERT_EQ(held.substr(0, 8), "<Hold:0|");
  // The dwell waits behind the hold: no ok, no motion, however long the hold lasts.
  EXPECT_EQ(rig.send("G4 P0\n"), "");
  rig.let_time_pass(5s);
  EXPECT_EQ(rig.send("G21\n"), "");
  EXPECT_EQ(rig.status().substr(0, 30), held.substr(0, 30));
  // Cycle start: the rest of the move runs, then both lines answer.
  EXPECT_EQ(rig.send("~"), "ok\r\nok\r\n");
  EXPECT_THAT(rig.status(), HasSubstr("<Idle|MPos:60.000,25.000,0.000"));
}

TEST(SimGrblEmulator, HoldWhileIdleIsCompleteAtOnceAndKeepsTheNextMove) {
  Rig rig;
  rig.emu.take_output();
  rig.send("!");
  EXPECT_EQ(rig.status().substr(0, 8), "<Hold:0|");
  EXPECT_EQ(rig.send("G91 G0 X1\n"), "");
  rig.let_time_pass(2s);
  EXPECT_THAT(rig.status(), HasSubstr("<Hold:0|MPos:50.000,25.000,0.000"));
  EXPECT_EQ(rig.send("~"), "ok\r\n");
  EXPECT_EQ(rig.send("G4 P0\n"), "ok\r\n");
  EXPECT_THAT(rig.status(), HasSubstr("<Idle|MPos:51.000,25.000,0.000"));
}

TEST(SimGrblEmulator, TheOperatorsHoldDelaysTheDwellsOk) {
  Rig rig;
  rig.emu.take_output();
  GrblFaults f;
  f.hold_match = LinePattern("X10");
  f.hold_delay = 300ms;
  f.hold_release = 4s;
  rig.emu.set_faults(f);
  const Duration t0 = rig.world.now();
  // On an instant clock the press stops the clock until the host asks '?': a polling host
  // sees the hold and its end, as on a real controller.
  EXPECT_EQ(rig.send("G91 G1 X10 F600\nG4 P0\n"), "ok\r\n");
  EXPECT_EQ(rig.world.now() - t0, 300ms);
  EXPECT_EQ(rig.send(""), "");  // no host poll: the clock stays
  EXPECT_EQ(rig.world.now() - t0, 300ms);
  EXPECT_EQ(rig.status().substr(0, 8), "<Hold:1|");
  EXPECT_EQ(rig.world.now() - t0, 300ms) << "read at the time it was seen";
  EXPECT_EQ(rig.send(""), "");                  // the host comes back: the clock goes on
  EXPECT_EQ(rig.world.now() - t0, 300ms + 4s);  // cycle start pressed: stopped again
  EXPECT_EQ(rig.status().substr(0, 5), "<Run|");
  EXPECT_EQ(rig.send(""), "ok\r\n") << "the dwell answers once the move is done";
  const Duration took = rig.world.now() - t0;
  EXPECT_GT(took, 1s + 4s);  // the move plus the hold
  EXPECT_LT(took, 1s + 4s + 300ms);
  EXPECT_THAT(rig.status(), HasSubstr("<Idle|MPos:60.000,25.000,0.000"));
}

TEST(SimGrblEmulator, InputLagsAWriteAsInTheHostBuildOfGrbl) {
  Rig rig;
  rig.emu.take_output();
  GrblFaults f;
  f.input_lags_a_write = true;
  rig.emu.set_faults(f);
  EXPECT_EQ(rig.send("G4 P0\n"), "") << "only the 'G' is read";
  rig.let_time_pass(1s);
  rig.emu.advance();
  EXPECT_EQ(rig.emu.take_output(), "") << "the rest waits, however long";
  const std::string next = rig.send("?");  // the next write lets it in
  EXPECT_THAT(next, HasSubstr("ok\r\n"));
  EXPECT_THAT(next, HasSubstr("<Idle|MPos:"));
  // One byte at a time, nothing lags.
  std::string answer;
  for (const char c : std::string("G4 P0\n")) answer += rig.send(std::string(1, c));
  EXPECT_EQ(answer, "ok\r\n");
}

TEST(SimGrblEmulator, ResetAtACompleteHoldKeepsThePositionWithoutAnAlarm) {
  Rig rig;
  rig.emu.take_output();
  rig.send("G91 G1 X10 F600\n");
  rig.let_time_pass(300ms);
  rig.send("!");
  rig.let_time_pass(1s);
  const std::string held = rig.status();
  ASSERT_EQ(held.substr(0, 8), "<Hold:0|");
  // mc_reset raises ALARM:3 only while steps are generated: not at Hold:0.
  EXPECT_EQ(rig.send("\x18"), kBanner);
  const std::string after = rig.status();
  EXPECT_EQ(after.substr(0, 6), "<Idle|") << after;
  EXPECT_EQ(after.substr(6, 24), held.substr(8, 24)) << "the position where the hold stopped";
  EXPECT_EQ(rig.send("G4 P0\n"), "ok\r\n");
  EXPECT_EQ(rig.status().substr(6, 24), held.substr(8, 24)) << "the rest of the move is gone";
}

namespace {

// Simulated time from a line to the ok of the dwell after it.
Duration timed(Rig& rig, const std::string& line) {
  const Duration t0 = rig.world.now();
  EXPECT_EQ(rig.send(line + "\nG4 P0\n"), "ok\r\nok\r\n");
  return rig.world.now() - t0;
}
double secs_of(Duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

TEST(SimGrblEmulator, FeedOverridesChangeTheDurationNotTheEnd) {
  Rig rig;
  rig.emu.take_output();
  const double full = secs_of(timed(rig, "G91 G1 X20 F600"));  // 2 s + 50 ms of ramps
  EXPECT_NEAR(full, 2.05, 0.01);
  for (int i = 0; i < 5; ++i) rig.send("\x92");  // -10 % five times
  // Ov comes in the next report after a change (or the one after, when that one has WCO).
  const std::string st = rig.status() + rig.status();
  EXPECT_THAT(st, HasSubstr("|Ov:50,100,100"));
  EXPECT_NEAR(secs_of(timed(rig, "G91 G1 X20 F600")), 4.0 + 0.025, 0.01);
  EXPECT_THAT(rig.status(), HasSubstr("MPos:90.000,25.000,0.000"));
  rig.send("\x90\x93\x93\x94");  // 100 %, +1, +1, -1
  EXPECT_THAT((rig.status() + rig.status()), HasSubstr("|Ov:101,100,100"));
  for (int i = 0; i < 20; ++i) rig.send("\x92");
  EXPECT_THAT((rig.status() + rig.status()), HasSubstr("|Ov:10,100,100"));  // clamped
  for (int i = 0; i < 30; ++i) rig.send("\x91");
  EXPECT_THAT((rig.status() + rig.status()), HasSubstr("|Ov:200,100,100"));
  EXPECT_NEAR(secs_of(timed(rig, "G91 G1 X-20 F600")), 1.0 + 0.1, 0.01);  // 20 mm/s
  // Changed half way through a move: the move still ends on its target.
  rig.send("\x90");
  rig.send("G91 G1 X-20 F600\n");
  rig.let_time_pass(1s);
  for (int i = 0; i < 5; ++i) rig.send("\x92");
  const double mixed = secs_of(timed(rig, "G21")) + 1.0;
  EXPECT_GT(mixed, full + 0.9);
  EXPECT_LT(mixed, full + 1.1);
  EXPECT_THAT(rig.status(), HasSubstr("MPos:50.000,25.000,0.000"));
  // Rapids: 25 % of the max rate; feed moves ignore the rapid override.
  rig.send("\x90\x97");
  EXPECT_THAT((rig.status() + rig.status()), HasSubstr("|Ov:100,25,100"));
  EXPECT_NEAR(secs_of(timed(rig, "G91 G0 X20")), 20.0 / 12.5 + 12.5 / 200.0, 0.01);
  EXPECT_NEAR(secs_of(timed(rig, "G91 G1 X-20 F600")), 2.05, 0.01);
  // A reset restores 100 %.
  rig.send("\x18");
  EXPECT_THAT((rig.status() + rig.status()), HasSubstr("|Ov:100,100,100"));
}

TEST(SimGrblEmulator, MotionTimeScaleSlowsMotionButNotDwells) {
  WorldConfig slow = instant_config();
  slow.stage.motion_time_scale = 3.0;
  Rig fast_rig;
  Rig slow_rig(slow);
  fast_rig.emu.take_output();
  slow_rig.emu.take_output();
  for (const char* line : {"G91 G1 X1 F600", "G91 G1 X-7 Y3 F1500", "G91 G0 Z5"}) {
    EXPECT_NEAR(secs_of(timed(slow_rig, line)), 3.0 * secs_of(timed(fast_rig, line)), 1e-3) << line;
  }
  EXPECT_EQ(slow_rig.status().substr(0, 29), fast_rig.status().substr(0, 29));  // same end point
  EXPECT_NEAR(secs_of(timed(slow_rig, "G4 P0.5")), 0.5, 1e-3);
  // The status reports the speed the machine really makes.
  slow_rig.send("G91 G1 X10 F600\n");
  slow_rig.let_time_pass(1s);
  EXPECT_THAT(slow_rig.status(), HasSubstr("|FS:200,0"));
}

TEST(SimGrblEmulator, JogRunsCancelsAndRespectsTravel) {
  Rig rig;
  rig.emu.take_output();
  EXPECT_EQ(rig.send("$J=G91 X5 F300\n"), "ok\r\n");
  EXPECT_EQ(rig.status().substr(0, 5), "<Jog|");
  EXPECT_EQ(rig.send("G0 X1\n"), "error:9\r\n");  // G-code locked while jogging
  rig.let_time_pass(200ms);
  rig.send("\x85");
  rig.let_time_pass(1s);
  const std::string st = rig.status();
  EXPECT_EQ(st.substr(0, 6), "<Idle|");
  EXPECT_THAT(st, ::testing::Not(HasSubstr("MPos:55.000")));  // cancelled before the end
  EXPECT_EQ(rig.send("$J=G91 X1000 F300\n"), "error:15\r\n");
  EXPECT_EQ(rig.send("$J=G91 X1\n"), "error:22\r\n");
  EXPECT_EQ(rig.send("$J=G91 G1 X1 F100\n"), "error:16\r\n");
  EXPECT_EQ(rig.send("$JG91X1F100\n"), "error:3\r\n");
  // The jog does not change the parser's distance mode.
  EXPECT_THAT(rig.send("$G\n"), HasSubstr("G90"));
}

TEST(SimGrblEmulator, HomingDisabledIsError5EnabledHomes) {
  {
    Rig rig;
    rig.emu.take_output();
    EXPECT_EQ(rig.send("$H\n"), "error:5\r\n");
  }
  WorldConfig c = instant_config();
  c.stage.homing_enabled = true;
  Rig rig(c);
  rig.emu.take_output();
  EXPECT_EQ(rig.send("$H\n"), "ok\r\n");
  EXPECT_THAT(rig.status(), HasSubstr("<Idle|MPos:0.000,0.000,0.000"));
  EXPECT_GT(rig.world.now(), 1s);  // homing took its time
}

TEST(SimGrblEmulator, SettingsDumpBuildInfoAndParserState) {
  Rig rig;
  rig.emu.take_output();
  const std::string dump = rig.send("$$\n");
  EXPECT_THAT(dump, HasSubstr("$0=10\r\n"));
  EXPECT_THAT(dump, HasSubstr("$22=0\r\n"));
  EXPECT_THAT(dump, HasSubstr("$110=3000.000\r\n"));
  EXPECT_THAT(dump, HasSubstr("$122=100.000\r\n"));
  EXPECT_THAT(dump, HasSubstr("$130=100.000\r\n$131=50.000\r\n$132=40.000\r\nok\r\n"));
  EXPECT_EQ(rig.send("$I\n"), "[VER:1.1h.20190830:]\r\n[OPT:V,15,128]\r\nok\r\n");
  EXPECT_EQ(rig.send("$G\n"), "[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]\r\nok\r\n");
  rig.send("G91 G1 F750\n");
  EXPECT_EQ(rig.send("$G\n"), "[GC:G1 G54 G17 G21 G91 G94 M5 M9 T0 F750 S0]\r\nok\r\n");
  EXPECT_EQ(rig.send("$110=500\n"), "ok\r\n");
  EXPECT_THAT(rig.send("$$\n"), HasSubstr("$110=500.000"));
  EXPECT_EQ(rig.send("$999=1\n"), "error:3\r\n");
  EXPECT_EQ(rig.send("$110=-5\n"), "error:4\r\n");
  EXPECT_EQ(rig.send("$20=1\n"), "error:10\r\n");  // soft limits need homing
}

TEST(SimGrblEmulator, GcodeErrorCodes) {
  Rig rig;
  rig.emu.take_output();
  EXPECT_EQ(rig.send("G1 X1\n"), "error:22\r\n");  // no feed yet
  EXPECT_EQ(rig.send("G0 X1 X2\n"), "error:25\r\n");
  EXPECT_EQ(rig.send("G0 G1 X1\n"), "error:21\r\n");
  EXPECT_EQ(rig.send("G5 X1\n"), "error:20\r\n");
  EXPECT_EQ(rig.send("1\n"), "error:1\r\n");
  EXPECT_EQ(rig.send("GX\n"), "error:2\r\n");
  EXPECT_EQ(rig.send("G4\n"), "error:28\r\n");
  EXPECT_EQ(rig.send("G80 X1\n"), "error:31\r\n");
  EXPECT_EQ(rig.send("G1.5 X1\n"), "error:23\r\n");
  EXPECT_EQ(rig.send("F-1\n"), "error:4\r\n");
  EXPECT_EQ(rig.send("G0 X1 I2\n"), "error:36\r\n");
}

TEST(SimGrblEmulator, FullPlannerHoldsBackTheOk) {
  WorldConfig c;
  c.clock.mode = ClockMode::kScaled;
  c.clock.factor = 1.0;
  GrblEmulatorOptions o;
  o.status_mask = 3;
  Rig rig(c, o);
  rig.emu.take_output();
  std::string out;
  for (int i = 0; i < 16; ++i) out += rig.send("G91 G1 X0.1 F60\n");
  std::size_t oks = 0;
  for (std::size_t p = out.find("ok"); p != std::string::npos; p = out.find("ok", p + 1)) ++oks;
  EXPECT_EQ(oks, 15u);
  EXPECT_TRUE(rig.emu.waiting_for_motion());
  EXPECT_THAT(rig.status(), HasSubstr("|Bf:0,"));
  rig.send("\x18");  // don't wait in a unit test
}

TEST(SimGrblEmulator, StateSurvivesReconnect) {
  Rig rig;
  rig.send("G91 G0 X-2\nG4 P0\n");
  rig.send("G9");  // partial line, lost on reconnect
  rig.emu.connect();
  EXPECT_EQ(rig.emu.take_output(), kBanner);
  EXPECT_EQ(rig.send("1\n"), "error:1\r\n");  // "G9" was dropped: "1" alone has no letter
  EXPECT_THAT(rig.status(), HasSubstr("MPos:48.000,25.000,0.000"));
}

TEST(SimGrblEmulator, InjectedErrorSilenceGarbageAndDrop) {
  Rig rig;
  rig.emu.take_output();
  GrblFaults f;
  f.error_match = LinePattern("^G1");
  f.error_code = 33;
  f.silent_match = LinePattern("P7");
  rig.emu.set_faults(f);
  EXPECT_EQ(rig.send("G1 X1 F100\n"), "error:33\r\n");
  EXPECT_EQ(rig.send("G1 X1 F100\n"), "ok\r\n");  // one-shot
  EXPECT_EQ(rig.send("G4 P7\n"), "");
  EXPECT_EQ(rig.send("G4 P0\n"), "ok\r\n");

  GrblFaults g;
  g.garbage_every_lines = 2;
  g.drop_after_lines = 3;
  rig.emu.set_faults(g);
  rig.emu.connect();
  rig.emu.take_output();
  EXPECT_EQ(rig.send("\n"), "ok\r\n");
  EXPECT_EQ(rig.send("\n"), std::string(kDefaultGarbage) + "ok\r\n");
  EXPECT_FALSE(rig.emu.take_disconnect_request());
  EXPECT_EQ(rig.send("\n"), "ok\r\n");
  EXPECT_TRUE(rig.emu.take_disconnect_request());
}

TEST(SimGrblEmulator, InjectedAlarmDuringAMove) {
  Rig rig;
  rig.emu.take_output();
  GrblFaults f;
  f.alarm_on_move = 1;
  f.alarm_code = 1;
  rig.emu.set_faults(f);
  EXPECT_EQ(rig.send("G91 G1 X4 F600\n"), "ok\r\n");
  // The dwell never gets its ok: the alarm comes first.
  EXPECT_EQ(rig.send("G4 P0\n"), "ALARM:1\r\n[MSG:Reset to continue]\r\n");
  EXPECT_EQ(rig.status().substr(0, 7), "<Alarm|");
  EXPECT_EQ(rig.send("\x18"), std::string(kBanner) + kUnlock);
}

}  // namespace
}  // namespace palp::devices::sim
