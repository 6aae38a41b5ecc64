#include "palp/devices/device_error.hpp"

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
  }
  return "unknown";
}

std::string DeviceError::describe() const {
  std::string s = device.empty() ? std::string("device") : device;
  s += ": ";
  s += to_string(kind);
  if (!message.empty()) {
    s += ": ";
    s += message;
  }
  return s;
}

}  // namespace palp::devices
