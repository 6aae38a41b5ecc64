#include "palp/devices/transport_factory.hpp"

#include <optional>

#include "palp/devices/rig_lock.hpp"
#include "palp/devices/serial_transport.hpp"
#include "palp/devices/tcp_transport.hpp"

namespace palp::devices {
namespace {

// A transport that holds its device's rig lock for as long as it lives, reconnects included.
class RigLockedTransport final : public LineTransport {
 public:
  RigLockedTransport(std::unique_ptr<LineTransport> inner, std::optional<RigLock> lock)
      : inner_(std::move(inner)), lock_(std::move(lock)) {}
  ~RigLockedTransport() override { inner_.reset(); }  // the link closes before the lock goes

  Status write_line(std::string_view line) override { return inner_->write_line(line); }
  Status write_byte(std::uint8_t byte) override { return inner_->write_byte(byte); }
  Expected<std::string> read_line(std::chrono::nanoseconds timeout) override {
    return inner_->read_line(timeout);
  }
  std::vector<std::string> drain() override { return inner_->drain(); }
  void close() override { inner_->close(); }
  Status reconnect() override { return inner_->reconnect(); }
  bool is_open() const override { return inner_->is_open(); }
  std::string address() const override { return inner_->address(); }
  const std::string& device() const override { return inner_->device(); }

 private:
  std::unique_ptr<LineTransport> inner_;
  std::optional<RigLock> lock_;
};

// Takes the rig lock `key` (when there is one), then opens the link: a second process is
// refused before it sends a byte.
template <typename Open>
Expected<std::unique_ptr<LineTransport>> open_locked(const std::optional<std::string>& key,
                                                     const std::string& address,
                                                     const TransportOptions& options, Open open) {
  std::optional<RigLock> lock;
  if (key) {
    auto taken = RigLock::acquire(*key, options.device, address);
    if (!taken) return taken.error();
    lock.emplace(std::move(*taken));
  }
  auto t = open();
  if (!t) return t.error();
  return std::unique_ptr<LineTransport>(std::make_unique<RigLockedTransport>(std::move(*t), std::move(lock)));
}

class DefaultTransportOpener final : public TransportOpener {
 private:
  Expected<std::unique_ptr<LineTransport>> do_open(const DeviceUri& uri,
                                                   const TransportOptions& options) const override {
    switch (uri.scheme) {
      case DeviceUri::Scheme::kTcp:
        return open_locked(RigLock::tcp_key(uri.host, uri.port), uri.text, options,
                           [&] { return TcpTransport::connect(uri.host, uri.port, options); });
      case DeviceUri::Scheme::kSerial:
        return open_locked(RigLock::serial_key(uri.serial_path), uri.text, options, [&] {
          return SerialTransport::open(SerialSettings{uri.serial_path, uri.baud, uri.flow}, options);
        });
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
