// A stop request during a move, as `palpate stage move` gets it from Ctrl-C: with
// hold_on_stop the driver presses feed hold and gives the move up once the stage stands
// still, so GRBL's reset keeps the position; without it (a scan's short moves) the move runs
// to its end. Against the emulator on a real-time clock, over TCP.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "palp/core/notation.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "wait_until.hpp"

namespace palp::devices::sim {
using namespace grbl;
namespace {

using namespace std::chrono_literals;

struct Outcome {
  Status moved = ok();
  double x_mm = 0.0;  // where the stage stands afterwards (the simulator's truth)
  double start_mm = 0.0;
  StageState state = StageState::kIdle;
  bool position_lost = true;
  Status next_move = ok();  // a move after the stop
};

Outcome stop_during_a_move(SyncMode sync, bool hold_on_stop) {
  SimulatorConfig config;
  config.world.clock.mode = ClockMode::kRealtime;
  Simulator sim(config);
  sim.start_tcp();
  GrblStageOptions o;
  o.grbl.sync = sync;
  o.grbl.hold_on_stop = hold_on_stop;
  auto stage = open_grbl_stage(sim.tcp_uri(kStage), o, sim.clock());
  EXPECT_TRUE(stage.has_value()) << stage.error().describe();
  if (!stage) return {};
  std::atomic<bool> stop{false};
  (*stage)->set_stop_request(&stop);
  Outcome out;
  out.start_mm = sim.world().status(Unit::kStage).position_mm.x();
  // 5 mm at 300 mm/min: a second; the stop comes once the stage is seen 1 mm on its way.
  std::atomic<bool> returned{false};
  std::thread presser([&] {
    ::palp::testing::wait_until([&] {
      return returned.load() || sim.world().status(Unit::kStage).position_mm.x() > out.start_mm + 1.0;
    });
    stop = true;
  });
  out.moved = (*stage)->move_by(core::Vector3(core::mm_to_m(5.0), 0, 0), 300.0);
  returned = true;
  presser.join();
  out.x_mm = sim.world().status(Unit::kStage).position_mm.x();
  out.state = sim.world().status(Unit::kStage).state;
  out.position_lost = (*stage)->controller().position_lost();
  (*stage)->set_stop_request(nullptr);
  out.next_move = (*stage)->move_by(core::Vector3(core::mm_to_m(0.5), 0, 0), 600.0);
  return out;
}

class StopDuringAMove : public ::testing::TestWithParam<SyncMode> {};

TEST_P(StopDuringAMove, HoldOnStopCancelsTheRestKeepingThePosition) {
  const Outcome o = stop_during_a_move(GetParam(), true);
  ASSERT_FALSE(o.moved);
  EXPECT_EQ(o.moved.error().kind, DeviceErrorKind::kInterrupted) << o.moved.error().describe();
  EXPECT_GT(o.x_mm, o.start_mm + 0.5) << "it had moved";
  EXPECT_LT(o.x_mm, o.start_mm + 4.5) << "the rest was cancelled";
  EXPECT_EQ(o.state, StageState::kIdle);
  EXPECT_FALSE(o.position_lost);
  EXPECT_TRUE(o.next_move) << o.next_move.error().describe();
}

TEST_P(StopDuringAMove, WithoutHoldOnStopTheMoveRunsToItsEnd) {
  const Outcome o = stop_during_a_move(GetParam(), false);
  EXPECT_TRUE(o.moved) << o.moved.error().describe();
  EXPECT_NEAR(o.x_mm, o.start_mm + 5.0, 1e-9);
  EXPECT_FALSE(o.position_lost);
}

// The console's emergency stop: the request comes from another thread in the middle of a long
// move; the driver resets the controller from inside its wait, so the stage stops dead long
// before the target and the call returns at once with the position lost.
TEST_P(StopDuringAMove, AnEmergencyRequestStopsTheStageAtOnce) {
  SimulatorConfig config;
  config.world.clock.mode = ClockMode::kRealtime;
  Simulator sim(config);
  sim.start_tcp();
  GrblStageOptions o;
  o.grbl.sync = GetParam();
  auto stage = open_grbl_stage(sim.tcp_uri(kStage), o, sim.clock());
  ASSERT_TRUE(stage.has_value()) << stage.error().describe();
  std::atomic<bool> emergency{false};
  (*stage)->set_emergency_request(&emergency);
  const double start_mm = sim.world().status(Unit::kStage).position_mm.x();
  // 20 mm at 300 mm/min: four seconds; the request comes once the stage is seen 1.5 mm on its
  // way. (How soon after it the call returns is a figure of the machine's load; that the stage
  // stopped long before the target is the observable.)
  std::atomic<bool> returned{false};
  std::thread presser([&] {
    ::palp::testing::wait_until(
        [&] { return returned.load() || sim.world().status(Unit::kStage).position_mm.x() > start_mm + 1.5; });
    emergency = true;
  });
  const Status moved = (*stage)->move_by(core::Vector3(core::mm_to_m(20.0), 0, 0), 300.0);
  returned = true;
  presser.join();
  ASSERT_FALSE(moved);
  EXPECT_EQ(moved.error().kind, DeviceErrorKind::kPositionLost) << moved.error().describe();
  const double x_mm = sim.world().status(Unit::kStage).position_mm.x();
  EXPECT_GT(x_mm, start_mm + 1.0) << "it had moved";
  EXPECT_LT(x_mm, start_mm + 8.0) << "it stopped well before the target";
  EXPECT_TRUE((*stage)->controller().position_lost());
  // It stays stopped: the next move is refused without moving, until homed.
  const Status next = (*stage)->move_by(core::Vector3(core::mm_to_m(1.0), 0, 0), 600.0);
  ASSERT_FALSE(next);
  EXPECT_EQ(next.error().kind, DeviceErrorKind::kPositionLost);
  EXPECT_EQ(sim.world().status(Unit::kStage).position_mm.x(), x_mm);
  emergency = false;
  EXPECT_FALSE((*stage)->move_by(core::Vector3(core::mm_to_m(1.0), 0, 0), 600.0)) << "lost until homed";
}

INSTANTIATE_TEST_SUITE_P(Sync, StopDuringAMove, ::testing::Values(SyncMode::kDwell, SyncMode::kPoll),
                         [](const ::testing::TestParamInfo<SyncMode>& info) {
                           return std::string(info.param == SyncMode::kDwell ? "Dwell" : "Poll");
                         });

}  // namespace
}  // namespace palp::devices::sim
