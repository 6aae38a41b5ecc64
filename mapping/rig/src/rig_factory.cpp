#include "palp/mapping/rig/rig_factory.hpp"

#include <chrono>
#include <cmath>

#include "palp/core/config_error.hpp"
#include "palp/devices/factory/device_factory.hpp"
#include "palp/devices/operator_io/pulley_loader.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/rig/simulator_setup.hpp"

namespace palp::rig {
namespace {

// What every opening of the rig's devices starts from, decided once by the configuration
// (DevicesConfig::simulated): the simulator when the devices are simulated, the clock the
// devices are timed by (the simulator's, else the caller's or the wall clock), and the opener of
// their URIs (`sim` reaches this rig's own simulator, whatever else runs in the process).
struct Assembly {
  std::shared_ptr<devices::sim::Simulator> simulator;
  std::shared_ptr<devices::Clock> clock;
  const devices::TransportOpener* opener = &devices::default_transport_opener();
};

Assembly assemble(const RigConfig& config, std::shared_ptr<devices::Clock> clock) {
  Assembly a;
  if (config.devices.simulated) {
    a.simulator = std::make_shared<devices::sim::Simulator>(simulator_config(config));
    a.clock = a.simulator->clock();
    a.opener = &a.simulator->opener();
  } else {
    a.clock = clock ? std::move(clock) : devices::make_steady_clock();
  }
  return a;
}

devices::Expected<std::unique_ptr<devices::Robot>> open_robot(const RigConfig& config, const Assembly& a) {
  return devices::factory::open_robot(config.devices.actuators, config.devices.loadcells,
                                      config.robot.parameters, load_cell_options(config), a.clock, *a.opener);
}

}  // namespace

devices::LoadCellOptions load_cell_options(const RigConfig& config) {
  devices::LoadCellOptions options;
  options.sample_period = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(1.0 / config.loadcells.rate_hz));
  options.latency = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double, std::milli>(config.loadcells.latency_ms));
  for (int i = 0; i < 3; ++i) {
    options.calibration[i].gain_g_per_count = config.loadcells.gain_g_per_count[i];
    options.calibration[i].offset_counts = config.loadcells.offset_counts[i];
  }
  if (const devices::sim::WorldConfig* world = rig::simulated_world(config)) {
    // The simulated board's A/D range, so saturation is detected where it happens.
    const int bits = world->load_cells.adc_bits;
    options.adc_max = static_cast<std::int32_t>((std::int64_t{1} << (bits - 1)) - 1);
    options.adc_min = static_cast<std::int32_t>(-(std::int64_t{1} << (bits - 1)));
  }
  return options;
}

devices::Expected<OpenedRig> open_rig(const RigConfig& config, std::shared_ptr<devices::Clock> clock,
                                      devices::factory::PositionerOpenOptions stage_options) {
  Assembly a = assemble(config, std::move(clock));
  stage_options.reset_on_connect = stage_options.reset_on_connect || config.devices.stage_reset_on_connect;
  auto stage = devices::factory::open_positioner(config.devices.stage, a.clock, *a.opener, stage_options);
  if (!stage) return stage.error();
  auto robot = open_robot(config, a);
  if (!robot) return robot.error();
  return OpenedRig{std::move(a.clock), std::move(a.simulator), std::move(*stage), std::move(*robot)};
}

std::string default_weights(const RigConfig& config) {
  return config.devices.simulated ? "sim" : kOperatorWeights;
}

devices::Expected<ValidationDevices> open_validation_devices(const RigConfig& config,
                                                             const std::string& weights) {
  if (rig::is_simulator_uri(weights) && !config.devices.simulated)
    throw core::ConfigError("--weights",
                            "'sim' is the built-in simulator's pulley, but the devices are not simulated");
  const bool by_operator = weights == kOperatorWeights;
  if (!by_operator) {
    try {
      (void)devices::parse_device_uri(weights);  // a malformed URI is refused before anything opens
    } catch (const core::ConfigError& e) {
      throw core::ConfigError("--weights", e.what());
    }
  }
  Assembly a = assemble(config, nullptr);
  auto robot = open_robot(config, a);
  if (!robot) return robot.error();
  std::unique_ptr<devices::operator_io::TipLoader> loader;
  if (!by_operator) {
    auto pulley = devices::operator_io::open_pulley_loader(weights, {}, *a.opener);
    if (!pulley) return pulley.error();
    loader = std::move(*pulley);
  }
  return ValidationDevices{std::move(a.clock), std::move(a.simulator), std::move(*robot), std::move(loader)};
}

devices::Expected<OpenedRobot> open_robot_only(const RigConfig& config,
                                               std::shared_ptr<devices::Clock> clock) {
  Assembly a = assemble(config, std::move(clock));
  auto robot = open_robot(config, a);
  if (!robot) return robot.error();
  return OpenedRobot{std::move(a.clock), std::move(a.simulator), std::move(*robot)};
}

}  // namespace palp::rig
