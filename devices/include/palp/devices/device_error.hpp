#pragma once
// Typed failures of device I/O. Device calls return Expected<T>: a value or a
// DeviceError that the caller must look at (there is no implicit conversion to T).

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace palp::devices {

enum class DeviceErrorKind {
  kTimeout,        // no (complete) answer before the deadline
  kDisconnected,   // connection closed or lost
  kConnectFailed,  // refused, unreachable, no such port
  kProtocol,       // a reply that does not fit the protocol (garbage, wrong firmware)
  kDeviceError,    // the device answered error:N (code holds N)
  kAlarm,          // the device raised ALARM:N (code holds N)
  kLimit,          // a request outside the device's limits (travel, force), refused before sending
  kSaturated,      // a sensor at the end of its range
  kStale,          // a streaming sensor stopped sending or repeats itself
  kPositionLost,   // stage position unknown (after a reset while moving, until homed)
  kInterrupted,    // stopped by the operator (SIGINT) or by stop()
  kInUse,          // another process drives the device (its rig lock, an exclusive serial port)
};

const char* to_string(DeviceErrorKind kind);

struct DeviceError {
  DeviceErrorKind kind = DeviceErrorKind::kProtocol;
  int code = 0;         // GRBL error/alarm number where it applies
  std::string device;   // "stage", "actuators", "loadcells", ...
  std::string message;  // what happened, with the offending bytes or values

  // One line for an operator: "stage: timeout: no reply to 'G4 P0' within 2.0 s".
  std::string describe() const;
};

template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}            // NOLINT(implicit)
  Expected(DeviceError error) : v_(std::move(error)) {}  // NOLINT(implicit)

  bool has_value() const { return v_.index() == 0; }
  explicit operator bool() const { return has_value(); }
  T& value() & {
    assert(has_value());
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(has_value());
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(has_value());
    return std::get<0>(std::move(v_));
  }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  const DeviceError& error() const {
    assert(!has_value());
    return std::get<1>(v_);
  }

 private:
  std::variant<T, DeviceError> v_;
};

// For calls that return nothing on success.
struct Done {};
using Status = Expected<Done>;
inline Status ok() { return Done{}; }

inline DeviceError make_error(DeviceErrorKind kind, std::string device, std::string message, int code = 0) {
  return DeviceError{kind, code, std::move(device), std::move(message)};
}

}  // namespace palp::devices
