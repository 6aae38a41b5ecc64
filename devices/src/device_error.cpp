#include "palp/devices/device_error.hpp"

#include <string_view>

#include <fmt/format.h>

namespace palp::devices {

const char* to_string(DeviceErrorKind kind) {
  switch (kind) {
    case DeviceErrorKind::kTimeout: return "timeout";
    case DeviceErrorKind::kDisconnected: return "disconnected";
    case DeviceErrorKind::kConnectFailed: return "connection failed";
    case DeviceErrorKind::kProtocol: return "protocol error";
    case DeviceErrorKind::kDeviceError: return "device error";
    case DeviceErrorKind::kAlarm: return "alarm";
    case DeviceErrorKind::kLimit: return "limit";
    case DeviceErrorKind::kSaturated: return "saturated";
    case DeviceErrorKind::kStale: return "stale";
    case DeviceErrorKind::kPositionLost: return "position lost";
    case DeviceErrorKind::kInterrupted: return "interrupted";
    case DeviceErrorKind::kInUse: return "in use";
  }
  return "unknown";
}

std::string DeviceError::describe() const {
  const std::string_view name = device.empty() ? std::string_view("device") : std::string_view(device);
  if (message.empty()) return fmt::format("{}: {}", name, to_string(kind));
  return fmt::format("{}: {}: {}", name, to_string(kind), message);
}

}  // namespace palp::devices
