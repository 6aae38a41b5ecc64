// The stage driver against an emulator whose motion runs slower than its $110/$120 say
// (motion_time_scale), as the host build of GRBL does: a move and its completion (dwell
// and poll) must come through at every factor, ending on the target.
//
// Dwell sync waits in wall time, so it runs on a real-time clock (a few seconds per
// factor); poll sync times itself on the driver's clock, so an instant clock shows it.

#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "palp/core/notation.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/sim/simulator.hpp"

namespace palp::devices::sim {
using namespace grbl;
namespace {

struct Case {
  double factor;
  SyncMode sync;
};

std::string name_of(const testing::TestParamInfo<Case>& info) {
  return std::string(info.param.sync == SyncMode::kDwell ? "Dwell" : "Poll") + "x" +
         std::to_string(static_cast<int>(info.param.factor));
}

class SlowFirmware : public testing::TestWithParam<Case> {};

TEST_P(SlowFirmware, MoveAndSyncComeThroughOnTheTarget) {
  const Case c = GetParam();
  // 2 mm at 300 mm/min plans 0.43 s; a controller 8 times slower needs 3.4 s. The driver
  // keeps waiting while the controller reports progress, however long the move takes.
  SimulatorConfig config;
  config.world.clock.mode = c.sync == SyncMode::kDwell ? ClockMode::kRealtime : ClockMode::kInstant;
  config.world.stage.motion_time_scale = c.factor;
  Simulator sim(config);
  sim.start_tcp();
  GrblStageOptions o;
  o.grbl.sync = c.sync;
  auto stage = open_grbl_stage(sim.tcp_uri(kStage), o, sim.clock());
  ASSERT_TRUE(stage.has_value()) << stage.error().describe();
  const Duration t0 = sim.world().now();
  const auto moved = (*stage)->move_by(core::Vector3(core::mm_to_m(2.0), 0, 0), 300.0);
  ASSERT_TRUE(moved.has_value()) << moved.error().describe();
  const double took_s = std::chrono::duration<double>(sim.world().now() - t0).count();
  EXPECT_GT(took_s, c.factor * 0.4);  // the controller really was that slow
  EXPECT_NEAR(sim.world().status(Unit::kStage).position_mm.x(), 52.0, 1e-9);
  EXPECT_EQ(sim.world().status(Unit::kStage).state, StageState::kIdle);
  // The stage still answers and keeps its position: nothing reset it.
  const auto p = (*stage)->position_m();
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(core::m_to_mm((*p)(0)), 52.0, 1e-3);
}

// The host build of GRBL reads the rest of a write only when the host writes again: '$$' and
// a move's dwell are answered once the driver next asks '?'. Connecting, reading the status
// and moving work, and nothing resets the controller.
class InputLagsAWrite : public testing::TestWithParam<SyncMode> {};

TEST_P(InputLagsAWrite, ConnectStatusAndMoveComeThrough) {
  SimulatorConfig config;
  config.world.clock.mode = ClockMode::kRealtime;
  config.world.stage.motion_time_scale = 3.0;
  config.faults.stage.input_lags_a_write = true;
  Simulator sim(config);
  sim.start_tcp();
  GrblStageOptions o;
  o.grbl.sync = GetParam();
  auto stage = open_grbl_stage(sim.tcp_uri(kStage), o, sim.clock());
  ASSERT_TRUE(stage.has_value()) << stage.error().describe();
  const auto p0 = (*stage)->position_m();
  ASSERT_TRUE(p0.has_value()) << p0.error().describe();
  const auto moved = (*stage)->move_by(core::Vector3(core::mm_to_m(1.0), core::mm_to_m(0.5), 0), 300.0);
  ASSERT_TRUE(moved.has_value()) << moved.error().describe();
  EXPECT_EQ(sim.world().status(Unit::kStage).state, StageState::kIdle);
  const auto p = (*stage)->position_m();
  ASSERT_TRUE(p.has_value()) << p.error().describe();
  EXPECT_NEAR(core::m_to_mm((*p)(0) - (*p0)(0)), 1.0, 1e-3);
  EXPECT_NEAR(core::m_to_mm((*p)(1) - (*p0)(1)), 0.5, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Sync, InputLagsAWrite, testing::Values(SyncMode::kDwell, SyncMode::kPoll),
                         [](const testing::TestParamInfo<SyncMode>& info) {
                           return std::string(info.param == SyncMode::kDwell ? "Dwell" : "Poll");
                         });

INSTANTIATE_TEST_SUITE_P(Factors, SlowFirmware,
                         testing::Values(Case{1.0, SyncMode::kDwell}, Case{3.0, SyncMode::kDwell},
                                         Case{8.0, SyncMode::kDwell}, Case{1.0, SyncMode::kPoll},
                                         Case{3.0, SyncMode::kPoll}, Case{8.0, SyncMode::kPoll}),
                         name_of);

}  // namespace
}  // namespace palp::devices::sim
