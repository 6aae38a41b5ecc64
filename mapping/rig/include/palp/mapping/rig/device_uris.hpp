#pragma once
// The rig's devices pointed at URIs given on the command line instead of the configuration's
// (a resumed scan's devices that moved, a calibration's robot elsewhere), resolved again by the
// rule read_rig_config applies to the file's: all of them the in-process simulator, or none.

#include <optional>
#include <string>
#include <vector>

#include "palp/mapping/rig/rig_config.hpp"

namespace palp::rig {

// The devices' URIs now; an unset one keeps the configuration's.
struct DeviceUris {
  std::optional<std::string> stage;
  std::optional<std::string> actuators;
  std::optional<std::string> loadcells;
};

// Which devices the caller opens: the whole rig (open_rig), or the robot alone
// (open_robot_only), whose stage, never opened, is left out of the rule.
enum class DeviceScope { kRig, kRobot };

// Points `devices` at `now` and resolves DevicesConfig::simulated again over the devices of
// `scope` (for kRobot: whether the robot's two are the simulator). Returns one line per change
// ("stage tcp://a -> tcp://b"); the URIs given count as named. Throws core::ConfigError, with
// `devices` left as it was, naming the option: "--stage" for an empty URI, "--stage URI" for a
// malformed one, and "--stage/--actuators/--loadcells" (the scope's devices) when the simulator
// ('sim') and real devices would mix. A stage given with kRobot is a logic_error.
std::vector<std::string> move_devices(DevicesConfig& devices, const DeviceUris& now,
                                      DeviceScope scope = DeviceScope::kRig);

}  // namespace palp::rig
