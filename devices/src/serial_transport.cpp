#include "palp/devices/serial_transport.hpp"

#include <boost/asio/serial_port.hpp>

#include "asio_line_io.hpp"

namespace palp::devices {

using boost::asio::serial_port;

struct SerialTransport::Impl : detail::AsioLineIo<serial_port> {
  Impl(SerialSettings s, const TransportOptions& o) : AsioLineIo(o), settings(std::move(s)) {}

  std::string address() const {
    return "serial://" + settings.path + "?baud=" + std::to_string(settings.baud) + "&flow=" + to_string(settings.flow);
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
      return make_error(DeviceErrorKind::kConnectFailed, device(), address() + ": cannot configure port: " + ec.message());
    }
    return ok();
  }

  SerialSettings settings;
};

Expected<std::unique_ptr<SerialTransport>> SerialTransport::open(const SerialSettings& settings,
                                                                 const TransportOptions& options) {
  auto impl = std::make_unique<Impl>(settings, options);
  if (auto st = impl->open(); !st) return st.error();
  return std::unique_ptr<SerialTransport>(new SerialTransport(std::move(impl)));
}

SerialTransport::SerialTransport(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SerialTransport::~SerialTransport() { impl_->close(); }

Status SerialTransport::write_line(std::string_view line) {
  std::string bytes(line);
  bytes += '\n';
  return impl_->write_bytes(bytes, "'" + std::string(line) + "'");
}
Status SerialTransport::write_byte(std::uint8_t byte) {
  return impl_->write_bytes(std::string(1, static_cast<char>(byte)), "real-time byte " + std::to_string(byte));
}
Expected<std::string> SerialTransport::read_line(std::chrono::nanoseconds timeout) { return impl_->read_line(timeout); }
std::vector<std::string> SerialTransport::drain() { return impl_->drain(); }
void SerialTransport::close() { impl_->close(); }
Status SerialTransport::reconnect() { return impl_->open(); }
bool SerialTransport::is_open() const { return impl_->is_open(); }
std::string SerialTransport::address() const { return impl_->address(); }
const std::string& SerialTransport::device() const { return impl_->device(); }

}  // namespace palp::devices
