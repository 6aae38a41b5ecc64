#include "palp/devices/tcp_transport.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "asio_line_io.hpp"

namespace palp::devices {

using boost::asio::ip::tcp;

struct TcpTransport::Impl : detail::AsioLineIo<tcp::socket> {
  Impl(std::string h, std::uint16_t p, const TransportOptions& o)
      : AsioLineIo(o), host(std::move(h)), port(p) {}

  std::string address() const { return "tcp://" + host + ":" + std::to_string(port); }

  void cancel_pending() override {
    resolver.cancel();
    AsioLineIo::cancel_pending();
  }

  Status open() {
    close();
    bool done = false;
    boost::system::error_code result;
    tcp::resolver::results_type endpoints;
    resolver.async_resolve(host, std::to_string(port),
                           [&](const boost::system::error_code& ec, tcp::resolver::results_type r) {
                             result = ec;
                             endpoints = std::move(r);
                             done = true;
                           });
    if (!run_until(done, options().connect_timeout))
      return make_error(DeviceErrorKind::kTimeout, device(), "resolving " + host + " timed out");
    if (result)
      return make_error(DeviceErrorKind::kConnectFailed, device(), address() + ": " + result.message());

    stream_.emplace(io());
    done = false;
    boost::asio::async_connect(*stream_, endpoints,
                               [&](const boost::system::error_code& ec, const tcp::endpoint&) {
                                 result = ec;
                                 done = true;
                               });
    if (!run_until(done, options().connect_timeout)) {
      close();
      return make_error(DeviceErrorKind::kTimeout, device(),
                        address() + ": connect timed out after " +
                            std::to_string(options().connect_timeout.count()) + " ms");
    }
    if (result) {
      close();
      return make_error(DeviceErrorKind::kConnectFailed, device(), address() + ": " + result.message());
    }
    boost::system::error_code ec;
    stream_->set_option(tcp::no_delay(true), ec);  // one short line per round trip: no Nagle delay
    return ok();
  }

  std::string host;
  std::uint16_t port;
  tcp::resolver resolver{io()};
};

Expected<std::unique_ptr<TcpTransport>> TcpTransport::connect(const std::string& host, std::uint16_t port,
                                                              const TransportOptions& options) {
  auto impl = std::make_unique<Impl>(host, port, options);
  if (auto st = impl->open(); !st) return st.error();
  return std::unique_ptr<TcpTransport>(new TcpTransport(std::move(impl), options));
}

TcpTransport::TcpTransport(std::unique_ptr<Impl> impl, const TransportOptions& options)
    : FramedTransport(options), impl_(std::move(impl)) {}
TcpTransport::~TcpTransport() { close(); }

Status TcpTransport::send(std::string_view bytes, TimePoint deadline) {
  auto st = impl_->write_bytes(bytes, deadline);
  if (!st) close();  // a failed link keeps no stale input
  return st;
}
Status TcpTransport::receive(std::string& out, TimePoint deadline) { return impl_->read_some(out, deadline); }
Status TcpTransport::open_link() { return impl_->open(); }
void TcpTransport::close_link() { impl_->close(); }
bool TcpTransport::is_open() const { return impl_->is_open(); }
std::string TcpTransport::address() const { return impl_->address(); }

}  // namespace palp::devices
