#pragma once
// LineTransport over TCP (Boost.Asio), e.g. a simulated GRBL server or a serial-to-TCP bridge.

#include <memory>
#include <string>

#include "palp/devices/transport.hpp"

namespace palp::devices {

class TcpTransport final : public FramedTransport {
 public:
  // Resolves and connects within options.connect_timeout; kConnectFailed (refused,
  // unreachable, unresolvable) or kTimeout naming host:port.
  static Expected<std::unique_ptr<TcpTransport>> connect(const std::string& host, std::uint16_t port,
                                                         const TransportOptions& options);
  ~TcpTransport() override;
  TcpTransport(const TcpTransport&) = delete;
  TcpTransport& operator=(const TcpTransport&) = delete;

  bool is_open() const override;
  std::string address() const override;

  struct Impl;

 private:
  TcpTransport(std::unique_ptr<Impl> impl, const TransportOptions& options);
  Status send(std::string_view bytes, TimePoint deadline) override;
  Status receive(std::string& out, TimePoint deadline) override;
  Status open_link() override;
  void close_link() override;

  std::unique_ptr<Impl> impl_;
};

}  // namespace palp::devices
