#pragma once
// LineTransport over a serial port (Boost.Asio serial_port): baud, 8N1, flow control.

#include <memory>
#include <string>

#include "palp/devices/transport.hpp"
#include "palp/devices/uri.hpp"

namespace palp::devices {

struct SerialSettings {
  std::string path;  // "/dev/ttyUSB0"
  unsigned baud = 115200;
  FlowControl flow = FlowControl::kNone;
};

class SerialTransport final : public FramedTransport {
 public:
  // Opens the port exclusively: TIOCEXCL (further opens fail with EBUSY, except for root) and
  // an flock(LOCK_EX) on the device, which other careful programs honour too. kInUse when
  // the port is locked or opened exclusively by another program; kConnectFailed naming the
  // port and the OS reason otherwise (no such device, permission).
  static Expected<std::unique_ptr<SerialTransport>> open(const SerialSettings& settings,
                                                         const TransportOptions& options);
  ~SerialTransport() override;
  SerialTransport(const SerialTransport&) = delete;
  SerialTransport& operator=(const SerialTransport&) = delete;

  bool is_open() const override;
  std::string address() const override;

  struct Impl;

 private:
  SerialTransport(std::unique_ptr<Impl> impl, const TransportOptions& options);
  Status send(std::string_view bytes, TimePoint deadline) override;
  Status receive(std::string& out, TimePoint deadline) override;
  Status open_link() override;
  void close_link() override;

  std::unique_ptr<Impl> impl_;
};

}  // namespace palp::devices
