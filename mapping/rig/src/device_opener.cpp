#include "palp/mapping/rig/device_opener.hpp"

#include <algorithm>

#include "palp/devices/sim/simulator.hpp"

namespace palp::rig {

DeviceOpener device_opener(std::initializer_list<devices::DeviceUri> uris,
                           const devices::TransportOpener* installed) {
  DeviceOpener d;
  if (installed) {
    d.opener_ = installed;
    return d;
  }
  const bool wants_sim = std::any_of(uris.begin(), uris.end(), [](const devices::DeviceUri& u) {
    return u.scheme == devices::DeviceUri::Scheme::kSim;
  });
  if (!wants_sim) return d;
  devices::sim::SimulatorConfig config;
  config.world = devices::sim::paper_world_config();
  config.world.clock.mode = devices::sim::ClockMode::kInstant;  // moves and readings need no waiting
  d.simulator_ = std::make_shared<devices::sim::Simulator>(config);
  d.opener_ = &d.simulator_->opener();
  return d;
}

}  // namespace palp::rig
