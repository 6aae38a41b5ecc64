#include "palp/devices/transport_factory.hpp"

#include "palp/devices/serial_transport.hpp"
#include "palp/devices/tcp_transport.hpp"

namespace palp::devices {
namespace {

class DefaultTransportOpener final : public TransportOpener {
 private:
  Expected<std::unique_ptr<LineTransport>> do_open(const DeviceUri& uri,
                                                   const TransportOptions& options) const override {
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
      case DeviceUri::Scheme::kSim:
        return make_error(DeviceErrorKind::kConnectFailed, options.device,
                          "'" + uri.text + "': no in-process simulator is running");
    }
    return make_error(DeviceErrorKind::kConnectFailed, options.device,
                      "'" + uri.text + "': unsupported scheme");
  }

  std::shared_ptr<Clock> do_clock(const DeviceUri& /*uri*/) const override { return nullptr; }
};

}  // namespace

Expected<std::unique_ptr<LineTransport>> TransportOpener::open(std::string_view uri,
                                                               const TransportOptions& options) const {
  return open(parse_device_uri(uri), options);
}

std::shared_ptr<Clock> TransportOpener::clock_for(const DeviceUri& uri,
                                                  const std::shared_ptr<Clock>& fallback) const {
  if (auto own = do_clock(uri)) return own;
  return fallback ? fallback : make_steady_clock();
}

const TransportOpener& default_transport_opener() {
  static const DefaultTransportOpener opener;
  return opener;
}

Expected<std::unique_ptr<LineTransport>> open_transport(const DeviceUri& uri,
                                                        const TransportOptions& options) {
  return default_transport_opener().open(uri, options);
}

Expected<std::unique_ptr<LineTransport>> open_transport(std::string_view uri,
                                                        const TransportOptions& options) {
  return default_transport_opener().open(uri, options);
}

}  // namespace palp::devices
