#include "device_command.hpp"

#include <ostream>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"
#include "palp/devices/sim/simulator.hpp"

namespace palp::cli {

devices::DeviceUri parse_uri_flag(const char* flag, const std::string& text) {
  try {
    return devices::parse_device_uri(text);
  } catch (const core::ConfigError& e) {
    throw UsageError(fmt::format("{} {}: {}", flag, text, e.reason()));
  }
}

BuiltInSimulator::BuiltInSimulator(CommandContext& ctx,
                                   std::initializer_list<const devices::DeviceUri*> uris) {
  if (ctx.opener) {
    opener_ = ctx.opener;
    return;
  }
  bool wants_sim = false;
  for (const auto* u : uris) wants_sim = wants_sim || u->scheme == devices::DeviceUri::Scheme::kSim;
  if (!wants_sim) return;
  devices::sim::SimulatorConfig config;
  config.world = devices::sim::paper_world_config();
  config.world.clock.mode = devices::sim::ClockMode::kInstant;  // moves and readings need no waiting
  simulator_ = std::make_unique<devices::sim::Simulator>(config);
  opener_ = &simulator_->opener();
  ctx.err << "palpate: using the built-in simulator (paper world, instant clock); its state is not kept "
             "between commands\n";
}

BuiltInSimulator::~BuiltInSimulator() = default;

}  // namespace palp::cli
