#pragma once
// Opening a transport from a URI. serial:// and tcp:// are handled here; `sim` is resolved
// by the simulator, which installs a SimBackend (the devices library itself does not
// depend on the simulator being started).

#include <functional>
#include <memory>
#include <string_view>

#include "palp/devices/clock.hpp"
#include "palp/devices/transport.hpp"
#include "palp/devices/uri.hpp"

namespace palp::devices {

struct SimBackend {
  // Opens an in-process connection to the simulated device named by options.device
  // ("stage", "actuators", "loadcells"); uri.sim_target may override the name.
  std::function<Expected<std::unique_ptr<LineTransport>>(const DeviceUri& uri, const TransportOptions& options)>
      open;
  // The simulated world's clock (drivers of sim devices must wait on it).
  std::function<std::shared_ptr<Clock>()> clock;
};

// Installs (or, with an empty backend, removes) the resolver for `sim` URIs. Thread-safe.
void install_sim_backend(SimBackend backend);
bool has_sim_backend();

// Throws core::ConfigError for a malformed URI. Returns kConnectFailed if the device is
// unreachable, or for `sim` when no simulator backend is installed.
Expected<std::unique_ptr<LineTransport>> open_transport(const DeviceUri& uri, const TransportOptions& options);
Expected<std::unique_ptr<LineTransport>> open_transport(std::string_view uri, const TransportOptions& options);

// The clock drivers of this device should use: the simulator's for `sim` (when installed),
// otherwise `fallback` (a SteadyClock when null). Note: a simulator reached over tcp://
// runs on its own clock; use a real clock (or the sim's real-time mode) with it.
std::shared_ptr<Clock> clock_for(const DeviceUri& uri, std::shared_ptr<Clock> fallback = nullptr);

}  // namespace palp::devices
