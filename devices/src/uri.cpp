#include "palp/devices/uri.hpp"

#include <charconv>
#include <string>

#include "palp/core/config_error.hpp"

namespace palp::devices {
namespace {

[[noreturn]] void fail(std::string_view uri, const std::string& reason) {
  throw core::ConfigError(std::string(uri), reason);
}

bool parse_unsigned(std::string_view s, unsigned long& out) {
  if (s.empty()) return false;
  const auto* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end;
}

void parse_serial_query(std::string_view uri, std::string_view query, DeviceUri& d) {
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view item = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string_view::npos) fail(uri, "query item '" + std::string(item) + "' is not key=value");
    const std::string_view key = item.substr(0, eq);
    const std::string_view value = item.substr(eq + 1);
    if (key == "baud") {
      unsigned long baud = 0;
      if (!parse_unsigned(value, baud) || baud < 50 || baud > 4000000)
        fail(uri, "baud '" + std::string(value) + "' is not a baud rate (50..4000000)");
      d.baud = static_cast<unsigned>(baud);
    } else if (key == "flow") {
      if (value == "none")
        d.flow = FlowControl::kNone;
      else if (value == "hardware")
        d.flow = FlowControl::kHardware;
      else if (value == "software")
        d.flow = FlowControl::kSoftware;
      else
        fail(uri, "flow '" + std::string(value) + "' is not none, hardware or software");
    } else {
      fail(uri, "unknown query key '" + std::string(key) + "' (known: baud, flow)");
    }
  }
}

}  // namespace

const char* to_string(FlowControl flow) {
  switch (flow) {
    case FlowControl::kNone: return "none";
    case FlowControl::kHardware: return "hardware";
    case FlowControl::kSoftware: return "software";
  }
  return "none";
}

DeviceUri parse_device_uri(std::string_view uri) {
  DeviceUri d;
  d.text = std::string(uri);
  if (uri.empty()) fail("<empty>", "empty device URI (expected serial:///dev/..., tcp://host:port or sim)");
  if (uri == "sim") {
    d.scheme = DeviceUri::Scheme::kSim;
    return d;
  }
  if (uri.rfind("sim://", 0) == 0 || uri.rfind("sim:", 0) == 0) {
    d.scheme = DeviceUri::Scheme::kSim;
    d.sim_target = std::string(uri.substr(uri.rfind("sim://", 0) == 0 ? 6 : 4));
    return d;
  }
  if (uri.rfind("tcp://", 0) == 0) {
    d.scheme = DeviceUri::Scheme::kTcp;
    std::string_view rest = uri.substr(6);
    if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
    std::string_view host;
    std::string_view port;
    if (!rest.empty() && rest.front() == '[') {  // [::1]:5023
      const auto close = rest.find(']');
      if (close == std::string_view::npos) fail(uri, "unterminated '[' in IPv6 host");
      host = rest.substr(1, close - 1);
      if (close + 1 >= rest.size() || rest[close + 1] != ':') fail(uri, "missing port (tcp://host:port)");
      port = rest.substr(close + 2);
    } else {
      const auto colon = rest.rfind(':');
      if (colon == std::string_view::npos) fail(uri, "missing port (tcp://host:port)");
      host = rest.substr(0, colon);
      port = rest.substr(colon + 1);
    }
    if (host.empty()) fail(uri, "missing host (tcp://host:port)");
    unsigned long p = 0;
    if (!parse_unsigned(port, p) || p == 0 || p > 65535)
      fail(uri, "port '" + std::string(port) + "' is not in 1..65535");
    d.host = std::string(host);
    d.port = static_cast<std::uint16_t>(p);
    return d;
  }
  if (uri.rfind("serial://", 0) == 0) {
    d.scheme = DeviceUri::Scheme::kSerial;
    std::string_view rest = uri.substr(9);
    const auto q = rest.find('?');
    const std::string_view path = rest.substr(0, q);
    if (path.empty() || path.front() != '/') fail(uri, "missing device path (serial:///dev/ttyUSB0)");
    d.serial_path = std::string(path);
    if (q != std::string_view::npos) parse_serial_query(uri, rest.substr(q + 1), d);
    return d;
  }
  fail(uri, "unknown scheme (expected serial:///dev/..., tcp://host:port or sim)");
}

}  // namespace palp::devices
