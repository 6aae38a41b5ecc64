// What sliding palpation needs of the drivers, against the in-process simulator on an instant
// clock: a move that runs while the host works (start_move_to, report), a halt that keeps the
// position, and load-cell readings streamed one by one with their arrival stamped.

#include <atomic>
#include <chrono>
#include <cmath>

#include <gtest/gtest.h>

#include "palp/core/notation.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "sim_load_cell_options.hpp"

namespace palp::devices::sim {
using namespace grbl;
namespace {

using namespace std::chrono_literals;

SimulatorConfig instant_world(double latency_ms) {
  SimulatorConfig c;
  c.world.clock.mode = ClockMode::kInstant;
  c.world.load_cells.latency_ms = latency_ms;
  return c;
}

LoadCellOptions cell_options(Simulator& sim, std::chrono::nanoseconds latency) {
  return palp::testing::sim_load_cell_options(sim, latency);
}

core::Vector3 mm(double x, double y, double z) { return core::mm_to_m(core::Vector3(x, y, z)); }

TEST(SimStreaming, AStartedMoveRunsWhileTheHostPollsItsReports) {
  Simulator sim(instant_world(20.0));
  auto stage = open_grbl_stage("sim", {}, nullptr, sim.opener());
  ASSERT_TRUE(stage.has_value()) << stage.error().describe();
  auto& s = **stage;
  ASSERT_TRUE(s.move_to(mm(10, 10, 0), 3000).has_value());
  ASSERT_TRUE(s.start_move_to(mm(40, 10, 0), 600).has_value());  // 30 mm at 10 mm/s: 3 s
  const auto started = sim.clock()->now();
  int moving = 0;
  double last_x = 10.0;
  while (true) {
    sim.clock()->sleep_for(100ms);
    auto r = s.report();
    ASSERT_TRUE(r.has_value()) << r.error().describe();
    const double x = core::m_to_mm(r->p_SO_S.x());
    EXPECT_GE(x, last_x - 1e-9) << "the position only advances";
    EXPECT_NEAR(x, sim.world().status(Unit::kStage).position_mm.x(), 0.01)
        << "the report is the stage's state";
    last_x = x;
    if (r->motion == StageReport::Motion::kIdle) break;
    EXPECT_EQ(r->motion, StageReport::Motion::kMoving);
    ++moving;
    ASSERT_LT(moving, 100) << "the move never ended";
  }
  EXPECT_GE(moving, 28) << "about 30 reports of a 3 s move at 10 Hz";
  EXPECT_NEAR(last_x, 40.0, 1e-6);
  EXPECT_NEAR(std::chrono::duration<double>(sim.clock()->now() - started).count(), 3.05, 0.15);
  // The next ordinary move starts from where the reports said.
  ASSERT_TRUE(s.move_by(mm(1, 0, 0), 600).has_value());
  EXPECT_NEAR(sim.world().status(Unit::kStage).position_mm.x(), 41.0, 1e-9);
}

TEST(SimStreaming, HaltStopsAMoveEarlyAndKeepsThePosition) {
  Simulator sim(instant_world(20.0));
  auto stage = open_grbl_stage("sim", {}, nullptr, sim.opener());
  ASSERT_TRUE(stage.has_value()) << stage.error().describe();
  auto& s = **stage;
  ASSERT_TRUE(s.start_move_to(mm(90, 25, 0), 600).has_value());
  sim.clock()->sleep_for(500ms);
  ASSERT_TRUE(s.halt().has_value());
  const Eigen::Vector3d stopped = sim.world().status(Unit::kStage).position_mm;
  // 5 mm run from x = 50, then 10 mm/s decelerated at 200 mm/s^2: 0.25 mm more.
  EXPECT_NEAR(stopped.x(), 55.25, 0.3);
  EXPECT_EQ(sim.world().status(Unit::kStage).state, StageState::kIdle);
  sim.clock()->sleep_for(2s);
  EXPECT_NEAR(sim.world().status(Unit::kStage).position_mm.x(), stopped.x(), 1e-9) << "the rest was dropped";
  auto p = s.position_m();
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(core::m_to_mm(p->x()), stopped.x(), 1e-3);
  EXPECT_FALSE(s.controller().position_lost());
  ASSERT_TRUE(s.move_by(mm(-1, 0, 0), 600).has_value()) << "no homing needed after a halt";
  // A halt with nothing moving sends nothing and succeeds.
  ASSERT_TRUE(s.halt().has_value());
}

TEST(SimStreaming, AnEmergencyRequestReachesAStartedMoveAtTheNextReport) {
  Simulator sim(instant_world(20.0));
  auto stage = open_grbl_stage("sim", {}, nullptr, sim.opener());
  ASSERT_TRUE(stage.has_value()) << stage.error().describe();
  auto& s = **stage;
  std::atomic<bool> emergency{false};
  s.set_emergency_request(&emergency);
  ASSERT_TRUE(s.start_move_to(mm(90, 25, 0), 600).has_value());
  sim.clock()->sleep_for(300ms);
  emergency = true;
  auto r = s.report();
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kPositionLost);
  sim.clock()->sleep_for(2s);
  EXPECT_LT(sim.world().status(Unit::kStage).position_mm.x(), 54.0) << "stopped where it was, not at 90";
  EXPECT_TRUE(s.controller().position_lost());
}

TEST(SimStreaming, StreamedReadingsAreStampedOnArrivalAndPlacedBackByTheLatency) {
  Simulator sim(instant_world(25.0));
  auto cells = open_load_cell_board("sim", cell_options(sim, 25ms), nullptr, sim.opener());
  ASSERT_TRUE(cells.has_value()) << cells.error().describe();
  auto& c = **cells;
  ASSERT_TRUE(c.start_stream().has_value());
  const auto period = sim.world().load_cell_period();
  std::chrono::nanoseconds previous{0};
  for (int i = 0; i < 40; ++i) {
    auto r = c.next_reading();
    ASSERT_TRUE(r.has_value()) << r.error().describe();
    EXPECT_EQ(r->arrived - r->acted, 25ms);
    // Sample k leaves the board at k periods: the stamp is within an eighth of a period after.
    const auto since_due = r->arrived % period;
    EXPECT_LE(since_due, period / 8 + 1us) << "reading " << i;
    if (i > 0) {
      EXPECT_NEAR(std::chrono::duration<double>(r->arrived - previous).count(), 0.0125, 0.002);
    }
    previous = r->arrived;
  }
}

TEST(SimStreaming, AReadingShowsTheForceOfTheLatencyBefore) {
  // Two worlds alike but for the latency (two periods), with no noise or drift: while the stage
  // presses into the sample, sample k of the slow board is sample k - 2 of the prompt one.
  SimulatorConfig slow = instant_world(25.0);
  SimulatorConfig prompt = instant_world(0.0);
  for (SimulatorConfig* c : {&slow, &prompt}) {
    c->world.noise.load_cell_g = 0.0;
    c->world.noise.drift_g = 0.0;
    c->world.load_cells.adc_bits = 20;
  }
  World a(slow.world);
  World b(prompt.world);
  const Eigen::Vector3d q_mm =
      core::m_to_mm(core::joint_positions(a.config().robot.parameters(), {core::deg_to_rad(60.0), 0.0}));
  std::chrono::nanoseconds pressing_from{0};
  for (World* w : {&a, &b}) {
    w->queue_move(Unit::kActuators, q_mm, 600, MoveKind::kFeed);
    ASSERT_TRUE(w->finish_motion(Unit::kActuators));
    const double contact_z = w->contact_stage_z_mm({50.0, 25.0});
    w->queue_move(Unit::kStage, {50.0, 25.0, contact_z - 0.1}, 1200, MoveKind::kFeed);
    ASSERT_TRUE(w->finish_motion(Unit::kStage));
    w->queue_move(Unit::kStage, {50.0, 25.0, contact_z + 1.0}, 60, MoveKind::kFeed);  // 1 mm/s
    pressing_from = w->now();
    ASSERT_TRUE(w->clock()->advance_to(w->now() + std::chrono::seconds(1)));
  }
  ASSERT_EQ(a.now(), b.now());
  const auto period = a.load_cell_period();
  const std::int64_t first = (pressing_from + 25ms) / period + 1;
  const std::int64_t last = a.now() / period;
  ASSERT_GT(last - first, 60);
  int changed = 0;
  for (std::int64_t k = first; k <= last; ++k) {
    EXPECT_EQ(a.load_cell_sample(k).counts, b.load_cell_sample(k - 2).counts) << "sample " << k;
    if (a.load_cell_sample(k).counts != b.load_cell_sample(k).counts) ++changed;
  }
  EXPECT_GT(changed, (last - first) / 2)
      << "the force must change while pressing, else the test tells nothing";
}

}  // namespace
}  // namespace palp::devices::sim
