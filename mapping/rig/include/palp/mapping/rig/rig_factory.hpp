#pragma once
// Opens the devices a scan configuration names: real ones by URI (serial://, tcp://),
// or the in-process simulator (`sim`, the default when [devices] names none). The
// returned rig owns everything it opened, the simulator included.

#include <functional>
#include <memory>
#include <string>

#include "palp/devices/clock.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/factory/device_factory.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/operator_io/tip_loader.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/robot.hpp"
#include "palp/mapping/rig/rig.hpp"
#include "palp/mapping/rig/rig_config.hpp"

namespace palp::devices::sim {
class Simulator;
}

namespace palp::rig {

struct OpenedRig {
  std::shared_ptr<devices::Clock> clock;
  std::shared_ptr<devices::sim::Simulator> simulator;  // set when any device is `sim`
  std::unique_ptr<devices::Positioner> stage;
  std::unique_ptr<devices::Robot> robot;

  Rig rig() { return {*stage, *robot, *clock}; }
};

// The robot alone (actuators and load cells), for procedures that need no stage (the
// calibrations). Same rules as open_rig.
struct OpenedRobot {
  std::shared_ptr<devices::Clock> clock;
  std::shared_ptr<devices::sim::Simulator> simulator;  // set when a robot device is `sim`
  std::unique_ptr<devices::Robot> robot;
};
devices::Expected<OpenedRobot> open_robot_only(const RigConfig& config,
                                               std::shared_ptr<devices::Clock> clock = nullptr);

// Load-cell driver options from the configuration (calibration, rate, ADC range).
devices::LoadCellOptions load_cell_options(const RigConfig& config);

// Connects stage, actuators and load cells. Device failures come back as the error
// (naming the device); a malformed URI throws core::ConfigError. `clock` times devices
// reached by URI (default: the wall clock); pass a simulator's clock when its servers
// are reached over loopback TCP from the same process (tests, benchmarks). `stage`: what
// to do with a stage that comes up locked (a resume homes it).
devices::Expected<OpenedRig> open_rig(const RigConfig& config,
                                      std::shared_ptr<devices::Clock> clock = nullptr,
                                      devices::factory::PositionerOpenOptions stage = {});

// The devices of a validation (`palpate validate`): the robot, and who hangs the weights.
struct ValidationDevices {
  std::shared_ptr<devices::Clock> clock;
  std::shared_ptr<devices::sim::Simulator> simulator;  // set when the devices are `sim`
  std::unique_ptr<devices::Robot> robot;
  // Null for kOperatorWeights: the caller supplies one.
  std::unique_ptr<devices::operator_io::TipLoader> loader;
};

// Weights hung by hand by the operator, who confirms each at a prompt.
inline constexpr const char* kOperatorWeights = "operator";

// Who hangs the weights when nobody says: the simulator's pulley for simulated devices, else
// the operator.
std::string default_weights(const RigConfig& config);

// Connects the actuators and the load cells and, unless `weights` is kOperatorWeights, the
// pulley at `weights` (`sim`: the in-process simulator's; tcp://: a `palpate sim`'s, ...).
// Throws core::ConfigError("--weights", ...) for `sim` weights on a rig whose devices are not
// the simulator, and for a malformed URI; device failures come back as the error.
devices::Expected<ValidationDevices> open_validation_devices(const RigConfig& config,
                                                             const std::string& weights);

}  // namespace palp::rig
