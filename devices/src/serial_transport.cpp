#include "palp/devices/serial_transport.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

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

  // The port's descriptor, opened exclusively and in raw mode (as serial_port::open would
  // set it), or -1 after filling `error`.
  int open_exclusive(DeviceError& error) const {
    const int fd = ::open(settings.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      const int e = errno;
      error = make_error(e == EBUSY ? DeviceErrorKind::kInUse : DeviceErrorKind::kConnectFailed, device(),
                         settings.path + ": " +
                             (e == EBUSY ? "the port is in use (opened exclusively by another program)"
                                         : std::string(std::strerror(e))));
      return -1;
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      ::close(fd);
      error =
          make_error(e == EWOULDBLOCK ? DeviceErrorKind::kInUse : DeviceErrorKind::kConnectFailed, device(),
                     settings.path + ": " +
                         (e == EWOULDBLOCK ? "the port is in use (locked by another program)"
                                           : "cannot lock the port: " + std::string(std::strerror(e))));
      return -1;
    }
    termios tio{};
    if (::ioctl(fd, TIOCEXCL) != 0 || ::tcgetattr(fd, &tio) != 0) {
      const int e = errno;
      ::close(fd);
      error = make_error(DeviceErrorKind::kConnectFailed, device(),
                         settings.path + ": not a serial port: " + std::strerror(e));
      return -1;
    }
    ::cfmakeraw(&tio);
    tio.c_iflag |= IGNPAR;
    tio.c_cflag |= CREAD | CLOCAL;
    if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
      const int e = errno;
      ::close(fd);
      error = make_error(DeviceErrorKind::kConnectFailed, device(),
                         settings.path + ": cannot set raw mode: " + std::strerror(e));
      return -1;
    }
    return fd;
  }

  Status open() {
    close();
    DeviceError error;
    const int fd = open_exclusive(error);
    if (fd < 0) return error;
    stream_.emplace(io());
    boost::system::error_code ec;
    stream_->assign(fd, ec);
    if (ec) {
      ::close(fd);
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

 protected:
  // The exclusive mode belongs to the tty, not to this descriptor: it would outlive the close
  // (a pty's tty lives on while its master is open) and refuse the next open.
  void before_close() override { ::ioctl(stream_->native_handle(), TIOCNXCL); }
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
