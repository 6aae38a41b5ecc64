// The simulated pulley: the weights it hangs are a pure tip force in the base XY-plane that
// the load cells see through the true robot's statics, Eq. (15), and the driver that speaks
// its protocol.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "eigen_testing.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"
#include "palp/devices/operator_io/pulley_loader.hpp"
#include "palp/devices/sim/simulator.hpp"

namespace palp::devices::sim {
using operator_io::PulleyLoader;
namespace {

using ::testing::HasSubstr;

SimulatorConfig instant() {
  SimulatorConfig c;
  c.world.clock.mode = ClockMode::kInstant;
  return c;
}

std::unique_ptr<PulleyLoader> connect(Simulator& sim) {
  auto loader = operator_io::open_pulley_loader("sim", {}, sim.opener());
  EXPECT_TRUE(loader.has_value()) << (loader ? "" : loader.error().describe());
  return loader ? std::move(*loader) : nullptr;
}

TEST(Pulley, HangsAPureForceParallelToTheBaseXyPlane) {
  Simulator sim(instant());
  auto loader = connect(sim);
  ASSERT_TRUE(loader);
  ASSERT_TRUE(loader->apply(25.4, core::deg_to_rad(-31.2)).has_value());
  const Eigen::Vector3d F = sim.world().tip_load();
  const double n = core::grams_to_newtons(25.4);
  EXPECT_NEAR(F.x(), n * std::cos(core::deg_to_rad(-31.2)), 1e-9);
  EXPECT_NEAR(F.y(), n * std::sin(core::deg_to_rad(-31.2)), 1e-9);
  EXPECT_EQ(F.z(), 0.0);
  ASSERT_TRUE(loader->remove().has_value());
  EXPECT_EQ(sim.world().tip_load(), Eigen::Vector3d::Zero());
}

// The load cells see the load as Eq. (15) of the true robot says, on top of the contact.
TEST(Pulley, TheLoadCellsSeeTheLoadThroughTheTrueStatics) {
  SimulatorConfig config = instant();
  config.world.robot.kappa = 1.169;
  config.world.robot.theta_c_deg = 15.21;
  Simulator sim(config);
  const Eigen::Vector3d unloaded = sim.world().tau_true_n();
  const Eigen::Vector3d F(0.3, -0.2, 0.0);
  sim.world().set_tip_load(F);
  core::Vector6 W = core::Vector6::Zero();
  W.head<3>() = F;
  const ContactTruth truth = sim.world().contact();
  EXPECT_FALSE(truth.contact.in_contact);
  const Eigen::Vector3d expected = core::actuation_forces(sim.world().robot().parameters(), truth.psi, W);
  EXPECT_MATRIX_NEAR(truth.tau_n, expected, 1e-12);
  EXPECT_GT((truth.tau_n - unloaded).norm(), 1e-3);
  EXPECT_MATRIX_NEAR(truth.F_load_T_B, F, 0.0);
}

TEST(Pulley, RefusesWhatIsNotALoad) {
  Simulator sim(instant());
  auto t = sim.open_transport(kWeights);
  ASSERT_EQ(*t->read_line(std::chrono::seconds(1)), "# palpate-pulley 1.0");
  for (const char* bad :
       {"LOAD", "LOAD 5", "LOAD -1 0", "LOAD 5000 0", "LOAD 5 0 7", "LOAD x 0", "HANG 5 0"}) {
    ASSERT_TRUE(t->write_line(bad).has_value());
    const auto reply = t->read_line(std::chrono::seconds(1));
    ASSERT_TRUE(reply.has_value()) << bad;
    EXPECT_EQ(reply->rfind("error:", 0), 0u) << bad << " -> " << *reply;
  }
  EXPECT_EQ(sim.world().tip_load(), Eigen::Vector3d::Zero());
  ASSERT_TRUE(t->write_line("LOAD 10 90").has_value());
  EXPECT_EQ(*t->read_line(std::chrono::seconds(1)), "ok");
  ASSERT_TRUE(t->write_line("?").has_value());
  EXPECT_EQ(*t->read_line(std::chrono::seconds(1)), "load 10 90");
}

TEST(Pulley, TheDriverReportsTheDevicesErrorAndRefusesAnotherDevice) {
  Simulator sim(instant());
  auto loader = connect(sim);
  ASSERT_TRUE(loader);
  const Status s = loader->apply(5000.0, 0.0);
  ASSERT_FALSE(s.has_value());
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kDeviceError);
  EXPECT_THAT(s.error().message, HasSubstr("outside"));
  // A load-cell board where a pulley was expected: not a pulley.
  PulleyLoader wrong(sim.open_transport(kLoadCells), {"weights", std::chrono::milliseconds(300)});
  const Status c = wrong.connect();
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().kind, DeviceErrorKind::kProtocol);
}

// For the load-cell calibration the same rig hangs a known mass on one backbone.
TEST(Pulley, HangsAMassOnOneBackboneAndTakesItOff) {
  Simulator sim(instant());
  auto loader = connect(sim);
  ASSERT_TRUE(loader);
  operator_io::CalibrationWeights& weights = *loader;
  ASSERT_TRUE(weights.hang(1, 200.0).has_value());
  EXPECT_EQ(sim.world().hung_masses_g(), (std::array<double, 3>{0.0, 200.0, 0.0}));
  EXPECT_EQ(sim.world().tip_load(), Eigen::Vector3d::Zero()) << "not at the tip";
  ASSERT_TRUE(weights.remove(1).has_value());
  EXPECT_EQ(sim.world().hung_masses_g(), (std::array<double, 3>{0.0, 0.0, 0.0}));
  EXPECT_THROW((void)weights.hang(3, 10.0), std::invalid_argument);
  EXPECT_THROW((void)weights.hang(0, -1.0), std::invalid_argument);
  auto t = sim.open_transport(kWeights);
  ASSERT_EQ(*t->read_line(std::chrono::seconds(1)), "# palpate-pulley 1.0");
  for (const char* bad : {"HANG 0 5", "HANG 4 5", "HANG 2", "HANG 2 -1", "HANG 2 5000", "HANG 2 5 9",
                          "UNHANG", "UNHANG 4", "UNHANG 1 2"}) {
    ASSERT_TRUE(t->write_line(bad).has_value());
    const auto reply = t->read_line(std::chrono::seconds(1));
    ASSERT_TRUE(reply.has_value()) << bad;
    EXPECT_EQ(reply->rfind("error:", 0), 0u) << bad << " -> " << *reply;
  }
  EXPECT_EQ(sim.world().hung_masses_g(), (std::array<double, 3>{0.0, 0.0, 0.0}));
}

TEST(Pulley, ServedOverTcpLikeTheOtherDevices) {
  Simulator sim(instant());
  sim.start_tcp();
  auto loader = operator_io::open_pulley_loader(sim.tcp_uri(kWeights));
  ASSERT_TRUE(loader.has_value()) << loader.error().describe();
  ASSERT_TRUE((*loader)->apply(15.4, 0.0).has_value());
  EXPECT_NEAR(sim.world().tip_load().x(), core::grams_to_newtons(15.4), 1e-9);
}

}  // namespace
}  // namespace palp::devices::sim
