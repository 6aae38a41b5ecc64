// GrblStage, GrblActuationUnit and Robot against scripted GRBL / load-cell fakes.

#include <gtest/gtest.h>

#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/grbl/grbl_actuation_unit.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/robot.hpp"
#include "test_grbl_fake.hpp"

namespace palp::devices {
using namespace grbl;
namespace {

using namespace std::chrono_literals;
using Chunk = FakeTransport::Chunk;

TEST(Stage, MetresAtTheApiMillimetresOnTheWire) {
  auto fake = testing::make_grbl_fake("stage", "<Idle|MPos:12.500,3.000,1.000|FS:0,0>\r\n");
  FakeTransport* f = fake.get();
  GrblStage stage(std::move(fake), std::make_shared<ManualClock>());
  ASSERT_TRUE(stage.connect());
  auto p = stage.position_m();
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->x(), 0.0125);
  f->clear_written();
  ASSERT_TRUE(stage.move_by(core::Vector3(0.001, 0.0, 0.0), 600.0));
  EXPECT_EQ(f->written_lines()[0], "G91 G1 X1.000 F600.000");
  ASSERT_TRUE(stage.move_to(core::Vector3(0.1, 0.02, 0.005)));
  EXPECT_EQ(f->written_lines()[2], "G90 G53 G1 X100.000 Y20.000 Z5.000 F600.000");
  const auto [lo, hi] = stage.travel_m();
  EXPECT_DOUBLE_EQ(lo.x(), 0.0);
  EXPECT_DOUBLE_EQ(hi.y(), 0.150);
  EXPECT_EQ(stage.move_to(core::Vector3(0.3, 0.0, 0.0)).error().kind, DeviceErrorKind::kLimit);
}

TEST(ActuatorUnit, BackbonesAreXyzInMillimetres) {
  auto fake = testing::make_grbl_fake("actuators", "<Idle|MPos:-1.000,0.500,0.250|FS:0,0>\r\n");
  FakeTransport* f = fake.get();
  GrblActuationUnit unit(std::move(fake), std::make_shared<ManualClock>());
  ASSERT_TRUE(unit.connect());
  auto q = unit.joint_positions_m();
  ASSERT_TRUE(q);
  EXPECT_DOUBLE_EQ((*q)(0), -0.001);
  EXPECT_DOUBLE_EQ((*q)(2), 0.00025);
  f->clear_written();
  ASSERT_TRUE(unit.set_joint_positions_m(core::Vector3(-0.002, 0.001, 0.001), 100.0));
  EXPECT_EQ(f->written_lines()[0], "G90 G53 G1 X-2.000 Y1.000 Z1.000 F100.000");
  // kCentered: $132 = 50 -> q_3 in [-25, 25] mm.
  auto far = unit.set_joint_positions_m(core::Vector3(0.0, 0.0, 0.026), 100.0);
  ASSERT_FALSE(far);
  EXPECT_EQ(far.error().kind, DeviceErrorKind::kLimit);
  EXPECT_EQ(far.error().device, "actuators");
}

struct RobotRig {
  FakeTransport* act = nullptr;
  FakeTransport* cells = nullptr;
  std::unique_ptr<Robot> robot;
  core::RobotParameters params = core::table_ii_parameters();

  explicit RobotRig(const std::string& report = testing::kIdleReport) {
    auto clock = std::make_shared<ManualClock>();
    auto a = testing::make_grbl_fake("actuators", report);
    act = a.get();
    auto c = std::make_unique<FakeTransport>("loadcells");
    cells = c.get();
    c->push({"# palpate-hx711x3 1.0 rate=80\r\n", "0,0,0\r\n"});
    LoadCellOptions lo;
    for (auto& cal : lo.calibration) cal.gain_g_per_count = 0.1;
    robot = std::make_unique<Robot>(std::make_unique<GrblActuationUnit>(std::move(a), clock),
                                    std::make_unique<LoadCellBoard>(std::move(c), clock, lo), params);
  }
};

TEST(Robot, SetConfigurationSendsInverseKinematics) {
  RobotRig rig;
  ASSERT_TRUE(rig.robot->connect());
  rig.act->clear_written();
  const core::Configuration psi{core::deg_to_rad(60.0), core::deg_to_rad(30.0)};
  ASSERT_TRUE(rig.robot->set_configuration(psi, 100.0));
  const core::Vector3 q = core::joint_positions(rig.params, psi);
  const std::string expected = "G90 G53 G1 X" + format_grbl_number(core::m_to_mm(q(0))) + " Y" +
                               format_grbl_number(core::m_to_mm(q(1))) + " Z" +
                               format_grbl_number(core::m_to_mm(q(2))) + " F100.000";
  EXPECT_EQ(rig.act->written_lines()[0], expected);
  ASSERT_TRUE(rig.robot->commanded());
  EXPECT_DOUBLE_EQ(rig.robot->commanded()->delta_rad, psi.delta_rad);
  EXPECT_THROW((void)rig.robot->set_configuration({std::nan(""), 0.0}), std::invalid_argument);
}

TEST(Robot, ConfigurationFromMeasuredJoints) {
  const core::RobotParameters params = core::table_ii_parameters();
  const core::Configuration psi{core::deg_to_rad(70.0), core::deg_to_rad(-45.0)};
  const core::Vector3 q_mm = core::joint_positions(params, psi) * 1000.0;
  RobotRig rig("<Idle|MPos:" + format_grbl_number(q_mm(0)) + "," + format_grbl_number(q_mm(1)) + "," +
               format_grbl_number(q_mm(2)) + "|FS:0,0>\r\n");
  ASSERT_TRUE(rig.robot->connect());
  auto c = rig.robot->configuration();
  ASSERT_TRUE(c) << c.error().describe();
  EXPECT_NEAR(c->theta_L_rad, psi.theta_L_rad, 2e-3);  // q is quantised to 1 um on the wire
  EXPECT_NEAR(c->delta_rad, psi.delta_rad, 2e-3);
}

TEST(Robot, ReadTauAndTare) {
  RobotRig rig;
  ASSERT_TRUE(rig.robot->connect());
  for (int i = 0; i < 4; ++i) rig.cells->push(Chunk{i % 2 ? "110,200,-100\r\n" : "90,200,-100\r\n", 1ms});
  auto t = rig.robot->read_tau(4);
  ASSERT_TRUE(t) << t.error().describe();
  EXPECT_EQ(t->samples, 4);
  EXPECT_DOUBLE_EQ(t->tau_g(0), 10.0);
  EXPECT_DOUBLE_EQ(t->tau_g(1), 20.0);
  EXPECT_DOUBLE_EQ(t->tau_g(2), -10.0);
  EXPECT_NEAR(t->std_g(0), 0.1 * std::sqrt(400.0 / 3.0), 1e-9);
  EXPECT_NEAR(t->tau_N(1), core::grams_to_newtons(20.0), 1e-12);
  for (int i = 0; i < 2; ++i) rig.cells->push(Chunk{"100,200,-100\r\n", 1ms});
  ASSERT_TRUE(rig.robot->tare(2));
  rig.cells->push(Chunk{"110,200,-100\r\n", 1ms});
  auto z = rig.robot->read_tau(1);
  ASSERT_TRUE(z);
  EXPECT_NEAR(z->tau_g(0), 1.0, 1e-12);
  EXPECT_NEAR(z->tau_g(1), 0.0, 1e-12);
}

TEST(Robot, LoadCellFailureIsTyped) {
  RobotRig rig;
  ASSERT_TRUE(rig.robot->connect());
  auto t = rig.robot->read_tau(3);  // nothing more streams
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().kind, DeviceErrorKind::kStale);
  EXPECT_EQ(t.error().device, "loadcells");
}

}  // namespace
}  // namespace palp::devices
