// The real drivers (GrblController/GrblStage, LoadCellBoard, Robot) against the simulated
// devices over loopback TCP, on an instant clock shared with the driver.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "palp/core/notation.hpp"
#include "palp/devices/factory/device_factory.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/robot.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "sim_load_cell_options.hpp"

namespace palp::devices::sim {
using namespace grbl;
using factory::open_robot;
namespace {

using namespace std::chrono_literals;

SimulatorConfig config(bool homing = false) {
  SimulatorConfig c;
  c.world.clock.mode = ClockMode::kInstant;
  c.world.stage.homing_enabled = homing;
  return c;
}

std::unique_ptr<GrblStage> stage_over_tcp(Simulator& sim, BootAlarmPolicy policy = BootAlarmPolicy::kUnlock,
                                          SyncMode sync = SyncMode::kDwell) {
  GrblStageOptions o;
  o.grbl.boot_alarm = policy;
  o.grbl.sync = sync;
  auto s = open_grbl_stage(sim.tcp_uri(kStage), o, sim.clock());
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().describe());
  return s ? std::move(*s) : nullptr;
}

Eigen::Vector3d world_stage_mm(Simulator& sim) { return sim.world().status(Unit::kStage).position_mm; }

LoadCellOptions cell_options(Simulator& sim) { return palp::testing::sim_load_cell_options(sim); }

TEST(SimIntegration, StageConnectsMovesAndReportsStatus) {
  Simulator sim(config());
  sim.start_tcp();
  auto stage = stage_over_tcp(sim);
  ASSERT_TRUE(stage);
  EXPECT_EQ(stage->controller().settings().max_travel_mm[0], 100.0);
  ASSERT_TRUE(stage->move_by(core::Vector3(core::mm_to_m(1.0), 0, 0), 600.0).has_value());
  EXPECT_NEAR(world_stage_mm(sim).x(), 51.0, 1e-9);
  ASSERT_TRUE(
      stage->move_to(core::Vector3(core::mm_to_m(20.0), core::mm_to_m(10.0), core::mm_to_m(5.0)), 1200.0)
          .has_value());
  EXPECT_NEAR((world_stage_mm(sim) - Eigen::Vector3d(20, 10, 5)).norm(), 0.0, 1e-9);
  auto st = stage->controller().status();
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->status.state, GrblState::kIdle);
  EXPECT_NEAR(st->mpos_mm[1], 10.0, 1e-9);
  // Travel is checked by the driver first, and by the emulator's soft limits otherwise.
  auto far = stage->move_to(core::Vector3(core::mm_to_m(150.0), 0, 0), 600.0);
  ASSERT_FALSE(far.has_value());
  EXPECT_EQ(far.error().kind, DeviceErrorKind::kLimit);
}

TEST(SimIntegration, StageSyncByPollingToo) {
  Simulator sim(config());
  sim.start_tcp();
  auto stage = stage_over_tcp(sim, BootAlarmPolicy::kUnlock, SyncMode::kPoll);
  ASSERT_TRUE(stage);
  const auto t0 = sim.clock()->now();
  ASSERT_TRUE(stage->move_by(core::Vector3(0, core::mm_to_m(-3.0), 0), 600.0).has_value());
  EXPECT_NEAR(world_stage_mm(sim).y(), 22.0, 1e-9);
  EXPECT_GE(sim.clock()->now() - t0, 300ms);  // physical duration accounted
}

TEST(SimIntegration, BootAlarmPolicies) {
  Simulator sim(config(true));
  sim.start_tcp();
  {
    GrblStageOptions o;
    o.grbl.boot_alarm = BootAlarmPolicy::kRefuse;
    auto s = open_grbl_stage(sim.tcp_uri(kStage), o, sim.clock());
    ASSERT_FALSE(s.has_value());
    EXPECT_EQ(s.error().kind, DeviceErrorKind::kAlarm);
  }
  {
    auto s = stage_over_tcp(sim, BootAlarmPolicy::kHome);
    ASSERT_TRUE(s);
    EXPECT_NEAR(world_stage_mm(sim).norm(), 0.0, 1e-9);  // homed to (0, 0, 0)
    ASSERT_TRUE(s->move_by(core::Vector3(core::mm_to_m(2.0), 0, 0), 600.0).has_value());
  }
  {
    // Reconnecting after homing: unlocked, position kept.
    auto s = stage_over_tcp(sim, BootAlarmPolicy::kRefuse);
    ASSERT_TRUE(s);
    auto p = s->position_m();
    ASSERT_TRUE(p.has_value());
    EXPECT_NEAR(p->x(), core::mm_to_m(2.0), 1e-12);
  }
}

TEST(SimIntegration, HoldResumeJogAndEmergencyStop) {
  Simulator sim(config(true));
  sim.start_tcp();
  auto stage = stage_over_tcp(sim, BootAlarmPolicy::kHome);
  ASSERT_TRUE(stage);
  auto& g = stage->controller();
  ASSERT_TRUE(g.send_command("G91 G1 X20 F600").has_value());
  sim.clock()->sleep_for(500ms);
  ASSERT_TRUE(g.feed_hold().has_value());
  // Over TCP a real-time byte acts when the server reads it; a status round trip orders
  // it before the test moves the shared instant clock on.
  ASSERT_TRUE(g.status().has_value());
  sim.clock()->sleep_for(1s);
  auto held = g.status();
  ASSERT_TRUE(held.has_value());
  EXPECT_EQ(held->status.state, GrblState::kHold);
  EXPECT_EQ(held->status.substate, 0);
  ASSERT_TRUE(g.resume().has_value());
  ASSERT_TRUE(g.wait_until_idle(5s).has_value());
  EXPECT_NEAR(world_stage_mm(sim).x(), 20.0, 1e-9);

  ASSERT_TRUE(g.jog(AxisTargets{5.0, std::nullopt, std::nullopt}, 300.0).has_value());
  auto jogging = g.status();
  ASSERT_TRUE(jogging.has_value());
  EXPECT_EQ(jogging->status.state, GrblState::kJog);
  sim.clock()->sleep_for(300ms);
  ASSERT_TRUE(g.jog_cancel().has_value());
  ASSERT_TRUE(g.status().has_value());
  sim.clock()->sleep_for(1s);
  EXPECT_LT(world_stage_mm(sim).x(), 25.0);

  ASSERT_TRUE(g.send_command("G91 G1 Y10 F300").has_value());
  sim.clock()->sleep_for(500ms);
  ASSERT_TRUE(g.emergency_stop().has_value());  // reset while moving: ALARM:3
  EXPECT_TRUE(g.position_lost());
  auto moved = stage->move_by(core::Vector3(core::mm_to_m(1.0), 0, 0), 600.0);
  ASSERT_FALSE(moved.has_value());
  EXPECT_EQ(moved.error().kind, DeviceErrorKind::kPositionLost);
  ASSERT_TRUE(stage->home().has_value());
  EXPECT_FALSE(g.position_lost());
  ASSERT_TRUE(stage->move_by(core::Vector3(core::mm_to_m(1.0), 0, 0), 600.0).has_value());
}

TEST(SimIntegration, LoadCellAveragesOverTcp) {
  Simulator sim(config());
  sim.start_tcp();
  auto cells = open_load_cell_board(sim.tcp_uri(kLoadCells), cell_options(sim), sim.clock());
  ASSERT_TRUE(cells.has_value()) << cells.error().describe();
  EXPECT_EQ((*cells)->reported_rate_hz().value_or(0), 80.0);
  auto avg = (*cells)->average(40);
  ASSERT_TRUE(avg.has_value()) << avg.error().describe();
  EXPECT_EQ(avg->samples, 40);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(avg->mean_g[i], 200.0, 8.0);  // pretension, no contact
    EXPECT_GT(avg->std_g[i], 2.0);            // +-10 g uniform noise: std ~ 5.8 g
    EXPECT_LT(avg->std_g[i], 10.0);
  }
  ASSERT_TRUE((*cells)->tare(40).has_value());
  auto zero = (*cells)->average(40);
  ASSERT_TRUE(zero.has_value());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(zero->mean_g[i], 0.0, 5.0);
}

TEST(SimIntegration, RobotSetReadTare) {
  Simulator sim(config());
  sim.start_tcp();
  const auto params = sim.config().world.robot.parameters();
  auto robot =
      open_robot(sim.tcp_uri(kActuators), sim.tcp_uri(kLoadCells), params, cell_options(sim), sim.clock());
  ASSERT_TRUE(robot.has_value()) << robot.error().describe();
  auto& r = **robot;
  const core::Configuration psi{core::deg_to_rad(60.0), 0.0};
  ASSERT_TRUE(r.set_configuration(psi).has_value());
  const auto truth = sim.world().psi();
  EXPECT_NEAR(truth.theta_L_rad, psi.theta_L_rad, 1e-3);
  auto read = r.configuration();
  ASSERT_TRUE(read.has_value());
  EXPECT_NEAR(read->theta_L_rad, psi.theta_L_rad, 1e-3);
  auto tau = r.read_tau(20);
  ASSERT_TRUE(tau.has_value()) << tau.error().describe();
  const Eigen::Vector3d expected_g = sim.world().tau_true_n() / core::grams_to_newtons(1.0) +
                                     Eigen::Vector3d::Constant(sim.config().world.load_cells.pretension_g);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(tau->tau_g[i], expected_g[i], 10.0);
  ASSERT_TRUE(r.tare(20).has_value());
  auto tared = r.read_tau(20);
  ASSERT_TRUE(tared.has_value());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(tared->tau_g[i], 0.0, 6.0);
}

TEST(SimIntegration, InProcessSimUriGivesTheSameDevices) {
  Simulator sim(config());
  auto stage = open_grbl_stage("sim", {}, nullptr, sim.opener());
  ASSERT_TRUE(stage.has_value()) << stage.error().describe();
  ASSERT_TRUE((*stage)->move_by(core::Vector3(0, 0, core::mm_to_m(4.0))).has_value());
  EXPECT_NEAR(world_stage_mm(sim).z(), 4.0, 1e-9);
  auto cells = open_load_cell_board("sim", cell_options(sim), nullptr, sim.opener());
  ASSERT_TRUE(cells.has_value()) << cells.error().describe();
  ASSERT_TRUE((*cells)->average(10).has_value());
  stage->reset();
  cells->reset();
}

TEST(SimIntegration, TwoSimulatorsInOneProcessEachServeTheirOwnSimUris) {
  auto first = std::make_unique<Simulator>(config());
  Simulator second(config());
  auto a = open_grbl_stage("sim", {}, nullptr, first->opener());
  auto b = open_grbl_stage("sim", {}, nullptr, second.opener());
  ASSERT_TRUE(a.has_value()) << a.error().describe();
  ASSERT_TRUE(b.has_value()) << b.error().describe();
  ASSERT_TRUE((*a)->move_to(core::Vector3(core::mm_to_m(10.0), 0, 0), 1200.0).has_value());
  ASSERT_TRUE((*b)->move_to(core::Vector3(core::mm_to_m(20.0), 0, 0), 1200.0).has_value());
  EXPECT_NEAR(world_stage_mm(*first).x(), 10.0, 1e-9);
  EXPECT_NEAR(world_stage_mm(second).x(), 20.0, 1e-9);
  // Each device waits on its own simulator's clock.
  EXPECT_EQ(first->opener().clock_for(parse_device_uri("sim")).get(), first->clock().get());
  EXPECT_EQ(second.opener().clock_for(parse_device_uri("sim")).get(), second.clock().get());

  // The first one going away leaves the second one's `sim` URIs working.
  a->reset();
  first.reset();
  const double z0_mm = world_stage_mm(second).z();
  ASSERT_TRUE((*b)->move_by(core::Vector3(0, 0, core::mm_to_m(3.0)), 600.0).has_value());
  EXPECT_NEAR(world_stage_mm(second).z(), z0_mm + 3.0, 1e-9);
  auto again = open_load_cell_board("sim", cell_options(second), nullptr, second.opener());
  ASSERT_TRUE(again.has_value()) << again.error().describe();
  EXPECT_TRUE((*again)->average(5).has_value());
  again->reset();
  b->reset();
}

}  // namespace
}  // namespace palp::devices::sim
