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

// Resolved by the rig's configuration: all three devices are the simulator, or none is.
bool uses_sim(const DevicesConfig& d) { return d.simulated; }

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
  OpenedRig rig;
  if (uses_sim(config.devices)) {
    rig.simulator = std::make_shared<devices::sim::Simulator>(simulator_config(config));
    clock = rig.simulator->clock();
  } else if (!clock) {
    clock = devices::make_steady_clock();
  }
  rig.clock = clock;
  // `sim` URIs reach this rig's own simulator, whatever else runs in the process.
  const devices::TransportOpener& opener =
      rig.simulator ? rig.simulator->opener() : devices::default_transport_opener();

  stage_options.reset_on_connect = stage_options.reset_on_connect || config.devices.stage_reset_on_connect;
  auto stage = devices::factory::open_positioner(config.devices.stage, clock, opener, stage_options);
  if (!stage) return stage.error();
  rig.stage = std::move(*stage);
  auto robot =
      devices::factory::open_robot(config.devices.actuators, config.devices.loadcells,
                                   config.robot.parameters, load_cell_options(config), clock, opener);
  if (!robot) return robot.error();
  rig.robot = std::move(*robot);
  return rig;
}

std::string default_weights(const RigConfig& config) {
  return uses_sim(config.devices) ? "sim" : kOperatorWeights;
}

devices::Expected<ValidationDevices> open_validation_devices(const RigConfig& config,
                                                             const std::string& weights) {
  ValidationDevices out;
  if (rig::is_simulator_uri(weights) && !uses_sim(config.devices))
    throw core::ConfigError("--weights",
                            "'sim' is the built-in simulator's pulley, but the devices are not simulated");
  if (weights != kOperatorWeights) {
    try {
      (void)devices::parse_device_uri(weights);  // a malformed URI is refused before anything opens
    } catch (const core::ConfigError& e) {
      throw core::ConfigError("--weights", e.what());
    }
  }
  if (uses_sim(config.devices)) {
    out.simulator = std::make_shared<devices::sim::Simulator>(simulator_config(config));
    out.clock = out.simulator->clock();
  } else {
    out.clock = devices::make_steady_clock();
  }
  const devices::TransportOpener& opener =
      out.simulator ? out.simulator->opener() : devices::default_transport_opener();
  auto robot =
      devices::factory::open_robot(config.devices.actuators, config.devices.loadcells,
                                   config.robot.parameters, load_cell_options(config), out.clock, opener);
  if (!robot) return robot.error();
  out.robot = std::move(*robot);
  if (weights != kOperatorWeights) {
    auto pulley = devices::operator_io::open_pulley_loader(weights, {}, opener);
    if (!pulley) return pulley.error();
    out.loader = std::move(*pulley);
  }
  return out;
}

devices::Expected<OpenedRobot> open_robot_only(const RigConfig& config,
                                               std::shared_ptr<devices::Clock> clock) {
  OpenedRobot out;
  if (uses_sim(config.devices)) {
    out.simulator = std::make_shared<devices::sim::Simulator>(simulator_config(config));
    clock = out.simulator->clock();
  } else if (!clock) {
    clock = devices::make_steady_clock();
  }
  out.clock = clock;
  const devices::TransportOpener& opener =
      out.simulator ? out.simulator->opener() : devices::default_transport_opener();
  auto robot =
      devices::factory::open_robot(config.devices.actuators, config.devices.loadcells,
                                   config.robot.parameters, load_cell_options(config), clock, opener);
  if (!robot) return robot.error();
  out.robot = std::move(*robot);
  return out;
}

}  // namespace palp::rig
