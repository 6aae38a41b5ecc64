#include "palp/mapping/rig/device_uris.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"
#include "palp/devices/uri.hpp"

#include "device_mix.hpp"

namespace palp::rig {

std::vector<std::string> move_devices(DevicesConfig& devices, const DeviceUris& now, DeviceScope scope) {
  if (scope == DeviceScope::kRobot && now.stage)
    throw std::logic_error("move_devices: the robot alone has no stage to move");
  DevicesConfig moved = devices;
  std::vector<std::string> changes;
  const auto apply = [&](const char* name, std::string& uri, const std::optional<std::string>& given) {
    if (!given || *given == uri) return;
    if (given->empty()) throw core::ConfigError(fmt::format("--{}", name), "empty device URI");
    try {
      (void)devices::parse_device_uri(*given);
    } catch (const core::ConfigError& e) {
      throw core::ConfigError(fmt::format("--{} {}", name, *given), e.reason());
    }
    changes.push_back(fmt::format("{} {} -> {}", name, uri, *given));
    uri = *given;
  };
  apply("stage", moved.stage, now.stage);
  apply("actuators", moved.actuators, now.actuators);
  apply("loadcells", moved.loadcells, now.loadcells);

  detail::DeviceMix mix;
  if (scope == DeviceScope::kRig) mix.add(devices::parse_device_uri(moved.stage));
  mix.add(devices::parse_device_uri(moved.actuators));
  mix.add(devices::parse_device_uri(moved.loadcells));
  if (mix.mixed()) {
    throw core::ConfigError(
        scope == DeviceScope::kRig ? "--stage/--actuators/--loadcells" : "--actuators/--loadcells",
        "the simulator ('sim') cannot be mixed with real devices");
  }
  moved.simulated = mix.all_simulated();
  if (!changes.empty()) moved.named = true;
  devices = std::move(moved);
  return changes;
}

}  // namespace palp::rig
