#include "palp/console/rig_allowlist.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "palp/console/scan_controller.hpp"
#include "palp/devices/uri.hpp"

namespace palp::console {
namespace {

// What a URI reaches; empty for the in-process simulator.
std::string endpoint_of(const std::string& uri) {
  const devices::DeviceUri parsed = devices::parse_device_uri(uri);  // ConfigError
  switch (parsed.scheme) {
    case devices::DeviceUri::Scheme::kSim: return {};
    case devices::DeviceUri::Scheme::kTcp: return fmt::format("tcp://{}:{}", parsed.host, parsed.port);
    case devices::DeviceUri::Scheme::kSerial: return fmt::format("serial://{}", parsed.serial_path);
  }
  return uri;
}

void add_devices(std::set<std::string>& stage, std::set<std::string>& actuators,
                 std::set<std::string>& loadcells, const scan::DevicesConfig& d) {
  if (auto e = endpoint_of(d.stage); !e.empty()) stage.insert(e);
  if (auto e = endpoint_of(d.actuators); !e.empty()) actuators.insert(e);
  if (auto e = endpoint_of(d.loadcells); !e.empty()) loadcells.insert(e);
}

}  // namespace

RigAllowlist::RigAllowlist(const std::optional<scan::ScanConfig>& rig_config, ConfigFolder configs)
    : configs_(std::move(configs)) {
  if (rig_config)
    add_devices(started_with_.stage, started_with_.actuators, started_with_.loadcells, rig_config->devices);
}

RigAllowlist::Known RigAllowlist::known() const {
  Known k = started_with_;
  for (const std::string& name : configs_.list()) {
    // A file that cannot be read or parsed names no device: a scan of it fails at its own
    // parse with the reason, and a page cannot start one naming its devices either.
    try {
      const auto text = configs_.read(name);
      if (!text) continue;
      const scan::ScanConfig config = scan::parse_scan_config(*text, name);
      add_devices(k.stage, k.actuators, k.loadcells, config.devices);
    } catch (const std::invalid_argument&) {  // core::ConfigError among them
      continue;
    } catch (const std::runtime_error&) {  // too large or unreadable
      continue;
    }
  }
  return k;
}

void RigAllowlist::check(const scan::DevicesConfig& devices) const {
  if (devices.simulated) return;
  const Known k = known();
  const auto require = [](const std::set<std::string>& allowed, const char* key, const std::string& uri) {
    const std::string endpoint = endpoint_of(uri);
    if (endpoint.empty() || allowed.contains(endpoint)) return;
    throw ControlError(403,
                       fmt::format("{}: not a device of the rig this console was started with (--config, "
                                   "the --configs files) nor the simulator \"sim\", got {}",
                                   key, uri),
                       key);
  };
  require(k.stage, "devices.stage", devices.stage);
  require(k.actuators, "devices.actuators", devices.actuators);
  require(k.loadcells, "devices.loadcells", devices.loadcells);
}

}  // namespace palp::console
