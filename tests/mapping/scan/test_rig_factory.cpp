// open_rig: the devices a scan configuration names, connected as it says.

#include <string>

#include <gtest/gtest.h>

#include "palp/devices/sim/simulator.hpp"
#include "palp/devices/sim/world_config_toml.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::read_fixture;

// The one-ball world served over loopback TCP in this process, and a scan config naming
// its three ports.
std::string tcp_config(const devices::sim::Simulator& sim, const std::string& extra) {
  std::string text = read_fixture("test_one_ball.toml");
  text = edit(text, "stage = \"sim\"", "stage = \"" + sim.tcp_uri(devices::sim::kStage) + "\"");
  text = edit(text, "actuators = \"sim\"", "actuators = \"" + sim.tcp_uri(devices::sim::kActuators) + "\"");
  text = edit(text, "loadcells = \"sim\"", "loadcells = \"" + sim.tcp_uri(devices::sim::kLoadCells) + "\"");
  return text + extra;
}

devices::sim::SimulatorConfig one_ball_world() {
  const toml::table table = toml::parse(read_fixture("test_one_ball.toml"));
  return devices::sim::simulator_config_from_toml(*table["simulator"].as_table(), "simulator");
}

TEST(OpenRig, StageResetOnConnectAbortsWhatTheStageRunsElseItIsLeftAlone) {
  for (const bool reset : {false, true}) {
    devices::sim::Simulator sim(one_ball_world());
    sim.start_tcp();
    // Another job's long move is under way when the scan connects.
    auto& world = sim.world();
    ASSERT_EQ(world.queue_move(devices::sim::Unit::kStage, Eigen::Vector3d(90.0, 25.0, 0.0), 60.0,
                               devices::sim::MoveKind::kFeed),
              devices::sim::MoveResult::kQueued);
    const ScanConfig config =
        parse_scan_config(tcp_config(sim, reset ? "\n[stage]\nreset_on_connect = true\n" : ""), "tcp.toml");
    EXPECT_EQ(config.devices.stage_reset_on_connect, reset);
    auto rig = rig::open_rig(config, sim.clock());
    ASSERT_TRUE(rig) << rig.error().describe();
    const auto st = world.status(devices::sim::Unit::kStage);
    if (reset) {
      // 0x18 in motion: GRBL's ALARM:3, position lost; the default boot policy unlocks.
      EXPECT_NE(st.state, devices::sim::StageState::kRun);
      EXPECT_TRUE(st.position_lost);
    } else {
      EXPECT_EQ(st.state, devices::sim::StageState::kRun) << "connecting only looked";
      EXPECT_FALSE(st.position_lost);
    }
  }
}

}  // namespace
}  // namespace palp::scan
