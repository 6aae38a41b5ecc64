#include "palp/devices/serial_transport.hpp"

#include <boost/asio/serial_port.hpp>

#include "asio_line_io.hpp"

namespace palp::devices {

using boost::asio::serial_port;

struct SerialTransport::Impl : detail::AsioLineIo<serial_port> {
  Impl(SerialSettings s, const TransportOptions& o) : AsioLineIo(o), settings(std::move(s)) {}

  std::string address() const {
    return "serial://" + settings.path + "?baud=" + std::to_string(settings.baud) +
           "&flow=" + to_string(settings.flow);
  }

  Status open() {
    close();
    stream_.emplace(io());
    boost::system::error_code ec;
    stream_->open(settings.path, ec);
    if (ec) {
      close();
      return make_error(DeviceErrorKind::kConnectFailed, device(), settings.path + ": " + ec.message());
    }
    const auto flow = settings.flow == FlowControl::kHardware   ? serial_port::flow_control::hardware
                      : settings.flow == FlowControl::kSoftware ? serial_port::flow_control::software
                                                                : serial_port::flow_control::none;
    // 8N1 at the requested baud.
    stream_->set_option(serial_port::baud_rate(settings.baud), ec);
    if (!ec) stream_->set_option(serial_port::character_size(8), ec);
    if (!ec) stream_->set_option(serial_port::parity(serial_port::parity::none), ec);
    if (!ec) stream_->set_option(serial_port::stop_bits(serial_port::stop_bits::one), ec);
    if (!ec) stream_->set_option(serial_port::flow_control(flow), ec);
    if (ec) {
      close();
      return make_error(DeviceErrorKind::kConnectFailed, device(),
                        address() + ": cannot configure port: " + ec.message());
    }
    return ok();
  }

  SerialSettings settings;
};

Expected<std::unique_ptr<SerialTransport>> SerialTransport::open(const SerialSettings& settings,
                                                                 const TransportOptions& options) {
  auto impl = std::make_unique<Impl>(settings, options);
  if (auto st = impl->open(); !st) return st.error();
  return std::unique_ptr<SerialTransport>(new SerialTransport(std::move(impl), options));
}

SerialTransport::SerialTransport(std::unique_ptr<Impl> impl, const TransportOptions& options)
    : FramedTransport(options), impl_(std::move(impl)) {}
SerialTransport::~SerialTransport() { close(); }

Status SerialTransport::send(std::string_view bytes, TimePoint deadline) {
  auto st = impl_->write_bytes(bytes, deadline);
  if (!st) close();  // a failed link keeps no stale input
  return st;
}
Status SerialTransport::receive(std::string& out, TimePoint deadline) {
  return impl_->read_some(out, deadline);
}
Status SerialTransport::open_link() { return impl_->open(); }
void SerialTransport::close_link() { impl_->close(); }
bool SerialTransport::is_open() const { return impl_->is_open(); }
std::string SerialTransport::address() const { return impl_->address(); }

}  // namespace palp::devices
