#pragma once
// Device addresses: `serial:///dev/ttyUSB0?baud=115200&flow=none`, `tcp://127.0.0.1:5023`,
// `sim` (the in-process simulator; `sim:NAME` / `sim://NAME` name a simulated device).

#include <cstdint>
#include <string>
#include <string_view>

namespace palp::devices {

enum class FlowControl { kNone, kHardware, kSoftware };

struct DeviceUri {
  enum class Scheme { kSerial, kTcp, kSim };
  Scheme scheme = Scheme::kSim;
  std::string text;  // the URI as given
  // tcp
  std::string host;
  std::uint16_t port = 0;
  // serial: 8 data bits, no parity, 1 stop bit (8N1)
  std::string serial_path;  // "/dev/ttyUSB0"
  unsigned baud = 115200;
  FlowControl flow = FlowControl::kNone;
  // sim: the part after "sim:" / "sim://" (empty for plain "sim")
  std::string sim_target;
};

// Throws palp::core::ConfigError (key = the URI text) naming what is wrong: unknown
// scheme, missing host or port, port out of range, bad baud, unknown flow or query key.
DeviceUri parse_device_uri(std::string_view uri);

const char* to_string(FlowControl flow);

}  // namespace palp::devices
