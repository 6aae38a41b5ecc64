// The GRBL drivers and the load-cell board seen through the capability interfaces only
// (positioner.hpp, actuation_unit.hpp, load_cells.hpp), against scripted fakes. What a scan
// reads of a stage, its travel and its max rates, comes from the controller's $$ settings.

#include <gtest/gtest.h>

#include <memory>
#include <type_traits>

#include "palp/core/notation.hpp"
#include "palp/devices/grbl/grbl_actuation_unit.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "test_grbl_fake.hpp"

namespace palp::devices {
using namespace grbl;
namespace {

using namespace std::chrono_literals;
using Chunk = FakeTransport::Chunk;

static_assert(std::is_base_of_v<Positioner, GrblStage>);
static_assert(std::is_base_of_v<ActuationUnit, GrblActuationUnit>);
static_assert(std::is_base_of_v<LoadCells, LoadCellBoard>);

TEST(GrblStageAsPositioner, TravelAndMaxRatesComeFromTheSettings) {
  GrblStage grbl(testing::make_grbl_fake("stage"), std::make_shared<ManualClock>());
  Positioner& stage = grbl;
  ASSERT_TRUE(stage.connect());
  // kSettingsDump: $130-$132 = 200, 150, 50 mm; TravelSpan::kPositive puts them at [0, T].
  const auto [lo, hi] = stage.travel_m();
  EXPECT_EQ(lo, core::Vector3::Zero());
  EXPECT_DOUBLE_EQ(hi.x(), core::mm_to_m(200.0));
  EXPECT_DOUBLE_EQ(hi.y(), core::mm_to_m(150.0));
  EXPECT_DOUBLE_EQ(hi.z(), core::mm_to_m(50.0));
  // $110-$112 = 1000, 1000, 500 mm/min.
  const core::Vector3 rates = stage.max_rate_mm_per_min();
  EXPECT_DOUBLE_EQ(rates.x(), 1000.0);
  EXPECT_DOUBLE_EQ(rates.y(), 1000.0);
  EXPECT_DOUBLE_EQ(rates.z(), 500.0);
  const auto& settings = grbl.controller().settings().max_rate_mm_per_min;
  EXPECT_EQ(rates, core::Vector3(settings[0], settings[1], settings[2]));
}

TEST(GrblStageAsPositioner, TravelFollowsTheTravelSpan) {
  GrblStageOptions o;
  o.grbl.travel_span = TravelSpan::kNegative;  // GRBL's default after homing: [-T, 0]
  GrblStage grbl(testing::make_grbl_fake("stage"), std::make_shared<ManualClock>(), o);
  Positioner& stage = grbl;
  ASSERT_TRUE(stage.connect());
  const auto [lo, hi] = stage.travel_m();
  EXPECT_DOUBLE_EQ(lo.x(), core::mm_to_m(-200.0));
  EXPECT_DOUBLE_EQ(lo.z(), core::mm_to_m(-50.0));
  EXPECT_EQ(hi, core::Vector3::Zero());
  // The interface refuses what lies outside it, before sending.
  auto far = stage.move_to(core::Vector3(core::mm_to_m(10.0), 0.0, 0.0), 600.0);
  ASSERT_FALSE(far);
  EXPECT_EQ(far.error().kind, DeviceErrorKind::kLimit);
}

TEST(GrblStageAsPositioner, MovesAndPositionInMetresThroughTheInterface) {
  auto fake = testing::make_grbl_fake("stage", "<Idle|MPos:12.500,3.000,1.000|FS:0,0>\r\n");
  FakeTransport* f = fake.get();
  GrblStage grbl(std::move(fake), std::make_shared<ManualClock>());
  Positioner& stage = grbl;
  ASSERT_TRUE(stage.connect());
  auto p = stage.position_m();
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->x(), 0.0125);
  EXPECT_DOUBLE_EQ(p->z(), 0.001);
  f->clear_written();
  ASSERT_TRUE(stage.move_to(core::Vector3(0.1, 0.02, 0.005), 300.0));
  EXPECT_EQ(f->written_lines()[0], "G90 G53 G1 X100.000 Y20.000 Z5.000 F300.000");
  f->clear_written();
  ASSERT_TRUE(stage.move_by(core::Vector3(0.0, 0.0, -0.0005), 60.0));
  EXPECT_EQ(f->written_lines()[0], "G91 G1 Z-0.500 F60.000");
}

TEST(GrblStageAsPositioner, HoldResumeUnlockHomeAndStopAreTheGrblCommands) {
  auto fake = testing::make_grbl_fake("stage");
  FakeTransport* f = fake.get();
  GrblStage grbl(std::move(fake), std::make_shared<ManualClock>());
  Positioner& stage = grbl;
  ASSERT_TRUE(stage.connect());
  f->clear_written();
  ASSERT_TRUE(stage.feed_hold());
  ASSERT_TRUE(stage.resume());
  EXPECT_EQ(f->count_written_byte(grbl_rt::kFeedHold), 1u);
  EXPECT_EQ(f->count_written_byte(grbl_rt::kCycleStart), 1u);
  ASSERT_TRUE(stage.unlock());
  EXPECT_EQ(f->count_written("$X"), 1u);

  ASSERT_TRUE(stage.emergency_stop());
  EXPECT_EQ(f->count_written_byte(grbl_rt::kSoftReset), 1u);
  auto lost = stage.move_by(core::Vector3(0.001, 0.0, 0.0), 600.0);
  ASSERT_FALSE(lost);
  EXPECT_EQ(lost.error().kind, DeviceErrorKind::kPositionLost);
  ASSERT_TRUE(stage.home());
  EXPECT_EQ(f->count_written("$H"), 1u);
  EXPECT_TRUE(stage.move_by(core::Vector3(0.001, 0.0, 0.0), 600.0));
}

TEST(GrblActuationUnitAsActuationUnit, JointsInMetresAndTheDefaultFeed) {
  auto fake = testing::make_grbl_fake("actuators", "<Idle|MPos:-1.000,0.500,0.250|FS:0,0>\r\n");
  FakeTransport* f = fake.get();
  GrblActuationUnitOptions o;
  o.default_feed_mm_per_min = 90.0;
  GrblActuationUnit grbl(std::move(fake), std::make_shared<ManualClock>(), o);
  ActuationUnit& unit = grbl;
  ASSERT_TRUE(unit.connect());
  EXPECT_DOUBLE_EQ(unit.default_feed_mm_per_min(), 90.0);
  auto q = unit.joint_positions_m();
  ASSERT_TRUE(q);
  EXPECT_DOUBLE_EQ((*q)(0), -0.001);
  f->clear_written();
  ASSERT_TRUE(unit.set_joint_positions_m(core::Vector3(0.001, -0.002, 0.0), unit.default_feed_mm_per_min()));
  EXPECT_EQ(f->written_lines()[0], "G90 G53 G1 X1.000 Y-2.000 Z0.000 F90.000");
  // kCentered: $130 = 200 -> q_1 in [-100, 100] mm.
  auto far = unit.set_joint_positions_m(core::Vector3(0.101, 0.0, 0.0), 90.0);
  ASSERT_FALSE(far);
  EXPECT_EQ(far.error().kind, DeviceErrorKind::kLimit);
}

TEST(LoadCellBoardAsLoadCells, AverageAndTareThroughTheInterface) {
  auto clock = std::make_shared<ManualClock>();
  auto c = std::make_unique<FakeTransport>("loadcells");
  FakeTransport* f = c.get();
  c->push({"# palpate-hx711x3 1.0 rate=80\r\n", "0,0,0\r\n"});
  LoadCellOptions o;
  for (auto& cal : o.calibration) cal.gain_g_per_count = 0.5;
  LoadCellBoard board(std::move(c), clock, o);
  LoadCells& cells = board;
  ASSERT_TRUE(cells.connect());
  for (int i = 0; i < 2; ++i) f->push(Chunk{i % 2 ? "120,40,-20\r\n" : "80,40,-20\r\n", 1ms});
  auto a = cells.average(2);
  ASSERT_TRUE(a) << a.error().describe();
  EXPECT_EQ(a->samples, 2);
  EXPECT_DOUBLE_EQ(a->mean_g(0), 50.0);
  EXPECT_DOUBLE_EQ(a->mean_g(1), 20.0);
  EXPECT_NEAR(a->mean_n()(2), -10.0 * core::kNewtonsPerGramForce, 1e-15);
  for (int i = 0; i < 2; ++i) f->push(Chunk{"100,40,-20\r\n", 1ms});
  ASSERT_TRUE(cells.tare(2));
  EXPECT_DOUBLE_EQ(cells.calibration()[0].offset_counts, 100.0);
  EXPECT_DOUBLE_EQ(cells.calibration()[2].offset_counts, -20.0);
  EXPECT_DOUBLE_EQ(cells.calibration()[1].gain_g_per_count, 0.5);
}

}  // namespace
}  // namespace palp::devices
