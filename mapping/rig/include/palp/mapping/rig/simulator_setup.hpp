#pragma once
// Inside RigConfig::simulator: the simulated world and its faults, read once from
// [simulator] (or the defaults when the devices are simulated and the file has none).
// Included by the rig's own sources, compare and the program only: no scan header shows the
// simulator.

#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/rig/rig_config.hpp"

namespace palp::rig {

struct SimulatorSetup {
  devices::sim::SimulatorConfig config;  // world and faults
  bool from_table = false;               // the file has a [simulator] table
};

// The world of the rig's simulator; null when it has none.
const devices::sim::WorldConfig* simulated_world(const RigConfig& config);
// The simulator to build for the rig: its setup's, or the defaults when it has none.
devices::sim::SimulatorConfig simulator_config(const RigConfig& config);

}  // namespace palp::rig
