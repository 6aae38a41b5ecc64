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

class SerialTransport final : public LineTransport {
 public:
  // kConnectFailed naming the port and the OS reason (no such device, permission, busy).
  static Expected<std::unique_ptr<SerialTransport>> open(const SerialSettings& settings,
                                                         const TransportOptions& options);
  ~SerialTransport() override;
  SerialTransport(const SerialTransport&) = delete;
  SerialTransport& operator=(const SerialTransport&) = delete;

  Status write_line(std::string_view line) override;
  Status write_byte(std::uint8_t byte) override;
  Expected<std::string> read_line(std::chrono::nanoseconds timeout) override;
  std::vector<std::string> drain() override;
  void close() override;
  Status reconnect() override;
  bool is_open() const override;
  std::string address() const override;
  const std::string& device() const override;

  struct Impl;

 private:
  explicit SerialTransport(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace palp::devices
