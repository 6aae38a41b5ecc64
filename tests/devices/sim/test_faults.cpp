// Every injected fault ends in its typed error within its timeout: the real drivers over
// loopback TCP against a simulator told to misbehave. No hang, no crash, no leaked socket.

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <utility>

#include "expect_throws_message.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "wait_until.hpp"

namespace palp::devices::sim {
using namespace grbl;
namespace {

using namespace std::chrono_literals;

SimulatorConfig instant() {
  SimulatorConfig c;
  c.world.clock.mode = ClockMode::kInstant;
  return c;
}

GrblStageOptions quick_stage() {
  GrblStageOptions o;
  o.grbl.command_timeout = 300ms;
  o.grbl.status_timeout = 300ms;
  o.grbl.reset_timeout = 500ms;
  o.grbl.stall_timeout = 600ms;
  return o;
}

std::unique_ptr<GrblStage> stage(Simulator& sim) {
  auto s = open_grbl_stage(sim.tcp_uri(kStage), quick_stage(), sim.clock());
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().describe());
  return s ? std::move(*s) : nullptr;
}

LoadCellOptions quick_cells(Simulator& sim) {
  LoadCellOptions o;
  o.adc_min = -2048;
  o.adc_max = 2047;
  o.sample_period = std::chrono::duration_cast<std::chrono::nanoseconds>(sim.world().load_cell_period());
  o.read_timeout = 200ms;
  o.stale_repeat_limit = 10;
  return o;
}

core::Vector3 mm(double x, double y = 0, double z = 0) {
  return core::Vector3(core::mm_to_m(x), core::mm_to_m(y), core::mm_to_m(z));
}

// Runs f and checks the error kind (that it comes at all is the call's own deadline).
template <typename F>
void expect_error(F&& f, DeviceErrorKind kind) {
  const auto r = f();
  ASSERT_FALSE(r.has_value()) << "expected " << to_string(kind);
  EXPECT_EQ(r.error().kind, kind) << r.error().describe();
}

TEST(SimFaults, InjectedErrorBecomesDeviceErrorWithItsCode) {
  Simulator sim(instant());
  sim.start_tcp();
  auto s = stage(sim);
  ASSERT_TRUE(s);
  GrblFaults f;
  f.error_match = LinePattern("G1");
  f.error_code = 24;
  sim.set_faults(kStage, f);
  auto r = s->move_by(mm(1));
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kDeviceError);
  EXPECT_EQ(r.error().code, 24);
  EXPECT_TRUE(s->move_by(mm(1)).has_value());  // one-shot
}

TEST(SimFaults, MissingAnswerIsATimeout) {
  Simulator sim(instant());
  sim.start_tcp();
  auto s = stage(sim);
  ASSERT_TRUE(s);
  GrblFaults f;
  f.silent_match = LinePattern("^\\$X");
  sim.set_faults(kStage, f);
  expect_error([&] { return s->unlock(); }, DeviceErrorKind::kTimeout);
}

TEST(SimFaults, SlowAnswersBeyondTheTimeoutAreTimeouts) {
  Simulator sim(instant());
  sim.start_tcp();
  auto s = stage(sim);
  ASSERT_TRUE(s);
  GrblFaults f;
  f.response_delay = 600ms;
  sim.set_faults(kStage, f);
  expect_error([&] { return s->controller().send_command("G21"); }, DeviceErrorKind::kTimeout);
  // A delay within the timeout only slows things down.
  f.response_delay = 50ms;
  sim.set_faults(kStage, f);
  s.reset();  // one host per device: the first lets go before the second connects
  auto again = open_grbl_stage(sim.tcp_uri(kStage), quick_stage(), sim.clock());
  ASSERT_TRUE(again.has_value()) << again.error().describe();
  EXPECT_TRUE((*again)->controller().send_command("G21").has_value());
}

TEST(SimFaults, DroppedConnectionIsDisconnected) {
  Simulator sim(instant());
  sim.start_tcp();
  auto s = stage(sim);
  ASSERT_TRUE(s);
  GrblFaults f;
  f.drop_after_lines = 1;
  sim.set_faults(kStage, f);
  EXPECT_TRUE(s->controller().send_command("G21").has_value());  // answered, then dropped
  expect_error([&] { return s->controller().send_command("G21"); }, DeviceErrorKind::kDisconnected);
  EXPECT_TRUE(::palp::testing::wait_until([&] { return sim.open_tcp_connections() == 0; }))
      << sim.open_tcp_connections() << " connections still open after the drop";
  // The fault was one-shot: a new connection works, the position was kept. The dropped
  // stage is let go first, since it holds the device's rig lock while it lives.
  s.reset();
  auto t = stage(sim);
  ASSERT_TRUE(t);
  EXPECT_TRUE(t->move_by(mm(-1)).has_value());
}

TEST(SimFaults, GarbageLinesAreTolerated) {
  Simulator sim(instant());
  sim.start_tcp();
  auto s = stage(sim);
  ASSERT_TRUE(s);
  GrblFaults f;
  f.garbage_every_lines = 1;
  sim.set_faults(kStage, f);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(s->move_by(mm(0.5)).has_value());
  EXPECT_NEAR(sim.world().status(Unit::kStage).position_mm.x(), 52.5, 1e-9);
}

TEST(SimFaults, AlarmDuringAMoveIsAnAlarm) {
  Simulator sim(instant());
  sim.start_tcp();
  auto s = stage(sim);
  ASSERT_TRUE(s);
  GrblFaults f;
  f.alarm_on_move = 1;
  f.alarm_code = 1;
  sim.set_faults(kStage, f);
  auto r = s->move_by(mm(5));
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kAlarm) << r.error().describe();
  EXPECT_EQ(r.error().code, 1);
  const double x = sim.world().status(Unit::kStage).position_mm.x();
  EXPECT_GT(x, 50.0);
  EXPECT_LT(x, 55.0);  // stopped part way
}

TEST(SimFaults, SoftLimitAlarmWhenTheDriverDoesNotCheck) {
  Simulator sim(instant());
  sim.start_tcp();
  GrblStageOptions o = quick_stage();
  o.grbl.check_limits = false;
  auto s = open_grbl_stage(sim.tcp_uri(kStage), o, sim.clock());
  ASSERT_TRUE(s.has_value());
  auto r = (*s)->move_to(mm(500, 10, 0), 600.0);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kAlarm);
  EXPECT_EQ(r.error().code, 2);
}

TEST(SimFaults, LoadCellFaults) {
  Simulator sim(instant());
  sim.start_tcp();
  auto board = open_load_cell_board(sim.tcp_uri(kLoadCells), quick_cells(sim), sim.clock());
  ASSERT_TRUE(board.has_value()) << board.error().describe();
  auto& b = **board;
  ASSERT_TRUE(b.average(5).has_value());

  LoadCellFaults saturated;
  saturated.saturated_channel = 2;
  sim.set_load_cell_faults(saturated);
  {
    SCOPED_TRACE("saturated");
    expect_error([&] { return b.average(5); }, DeviceErrorKind::kSaturated);
  }

  LoadCellFaults stuck;
  stuck.stuck = true;
  sim.set_load_cell_faults(stuck);
  {
    SCOPED_TRACE("stuck");
    expect_error([&] { return b.average(30); }, DeviceErrorKind::kStale);
  }

  sim.set_load_cell_faults(LoadCellFaults{});
  ASSERT_TRUE(b.average(5).has_value());

  LoadCellFaults silent;
  silent.silent_after_lines = 1;
  sim.set_load_cell_faults(silent);
  ASSERT_TRUE(b.transport().reconnect().has_value());
  // As a driver does after connecting: wait for the first reading, so that the board has
  // taken the new connection before the simulated clock jumps ahead.
  ASSERT_TRUE(b.connect().has_value());
  {
    SCOPED_TRACE("silent");
    expect_error([&] { return b.average(5); }, DeviceErrorKind::kStale);
  }

  LoadCellFaults drop;
  drop.drop_after_lines = 3;
  sim.set_load_cell_faults(drop);
  ASSERT_TRUE(b.transport().reconnect().has_value());
  ASSERT_TRUE(b.connect().has_value());
  {
    SCOPED_TRACE("drop");
    expect_error([&] { return b.average(10); }, DeviceErrorKind::kDisconnected);
  }
}

TEST(SimFaults, FaultsFromTheConfigFile) {
  const auto table = toml::parse(R"(
    [faults.stage]
    error_match = "^\\$\\$"
    error_code = 3
    [faults.loadcells]
    saturated_channel = 1
  )");
  SimulatorConfig c = simulator_config_from_toml(table);
  c.world.clock.mode = ClockMode::kInstant;
  Simulator sim(c);
  sim.start_tcp();
  // connect() reads `$$`: the injected error:3 fails it.
  auto s = open_grbl_stage(sim.tcp_uri(kStage), quick_stage(), sim.clock());
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kDeviceError);
  EXPECT_EQ(s.error().code, 3);
  auto b = open_load_cell_board(sim.tcp_uri(kLoadCells), quick_cells(sim), sim.clock());
  ASSERT_FALSE(b.has_value());
  EXPECT_EQ(b.error().kind, DeviceErrorKind::kSaturated);
}

// Each bad [faults] entry names its dotted key; the simulator never starts half-configured.
TEST(SimFaults, BadFaultKeysNameTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"[faults.stage]\nerror_cod = 3", "faults.stage.error_cod: unknown key"},
      {"[faults.stage]\nerror_code = 0", "faults.stage.error_code: must be in [1, 255], got 0"},
      {"[faults.stage]\nrapid_override = 30", "faults.stage.rapid_override: must be 25, 50 or 100"},
      {"[faults.stage]\nhold_match = \"(\"", "faults.stage.hold_match: bad fault pattern"},
      {"[faults.stage]\nresponse_delay_ms = 1.5", "faults.stage.response_delay_ms: must be an integer"},
      {"[faults.loadcells]\nstuck = 1", "faults.loadcells.stuck: must be true or false"},
      {"[faults.loadcells]\nsaturated_channel = 4", "faults.loadcells.saturated_channel: must be in [0, 3]"},
      {"[faults.robot]\nstuck = true", "faults.robot: unknown key"},
      {"[faults]\nstage = 1", "faults.stage: must be a table"},
  };
  for (const auto& [text, expected] : cases) {
    const auto table = toml::parse(text);
    PALP_EXPECT_THROWS_MESSAGE((void)simulator_config_from_toml(table), core::ConfigError, expected)
        << "\nwanted: " << expected;
  }
}

}  // namespace
}  // namespace palp::devices::sim
