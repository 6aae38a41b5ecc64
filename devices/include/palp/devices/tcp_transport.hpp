#pragma once
// LineTransport over TCP (Boost.Asio), e.g. a simulated GRBL server or a serial-to-TCP bridge.

#include <memory>
#include <string>

#include "palp/devices/transport.hpp"

namespace palp::devices {

class TcpTransport final : public LineTransport {
 public:
  // Resolves and connects within options.connect_timeout; kConnectFailed (refused,
  // unreachable, unresolvable) or kTimeout naming host:port.
  static Expected<std::unique_ptr<TcpTransport>> connect(const std::string& host, std::uint16_t port,
                                                         const TransportOptions& options);
  ~TcpTransport() override;
  TcpTransport(const TcpTransport&) = delete;
  TcpTransport& operator=(const TcpTransport&) = delete;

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
  explicit TcpTransport(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace palp::devices
