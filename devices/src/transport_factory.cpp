#include "palp/devices/transport_factory.hpp"

#include <mutex>

#include "palp/devices/serial_transport.hpp"
#include "palp/devices/tcp_transport.hpp"

namespace palp::devices {
namespace {

std::mutex& backend_mutex() {
  static std::mutex m;
  return m;
}
SimBackend& backend() {
  static SimBackend b;
  return b;
}

}  // namespace

void install_sim_backend(SimBackend b) {
  std::lock_guard lock(backend_mutex());
  backend() = std::move(b);
}

bool has_sim_backend() {
  std::lock_guard lock(backend_mutex());
  return static_cast<bool>(backend().open);
}

Expected<std::unique_ptr<LineTransport>> open_transport(const DeviceUri& uri, const TransportOptions& options) {
  switch (uri.scheme) {
    case DeviceUri::Scheme::kTcp: {
      auto t = TcpTransport::connect(uri.host, uri.port, options);
      if (!t) return t.error();
      return std::unique_ptr<LineTransport>(std::move(*t));
    }
    case DeviceUri::Scheme::kSerial: {
      auto t = SerialTransport::open(SerialSettings{uri.serial_path, uri.baud, uri.flow}, options);
      if (!t) return t.error();
      return std::unique_ptr<LineTransport>(std::move(*t));
    }
    case DeviceUri::Scheme::kSim: {
      SimBackend b;
      {
        std::lock_guard lock(backend_mutex());
        b = backend();
      }
      if (!b.open)
        return make_error(DeviceErrorKind::kConnectFailed, options.device,
                          "'" + uri.text + "': no in-process simulator is running");
      return b.open(uri, options);
    }
  }
  return make_error(DeviceErrorKind::kConnectFailed, options.device, "'" + uri.text + "': unsupported scheme");
}

Expected<std::unique_ptr<LineTransport>> open_transport(std::string_view uri, const TransportOptions& options) {
  return open_transport(parse_device_uri(uri), options);
}

std::shared_ptr<Clock> clock_for(const DeviceUri& uri, std::shared_ptr<Clock> fallback) {
  if (uri.scheme == DeviceUri::Scheme::kSim) {
    std::lock_guard lock(backend_mutex());
    if (backend().clock) {
      if (auto c = backend().clock()) return c;
    }
  }
  return fallback ? fallback : make_steady_clock();
}

}  // namespace palp::devices
