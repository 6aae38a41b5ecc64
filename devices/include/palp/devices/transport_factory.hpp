#pragma once
// Opening a transport from a device URI. Whoever opens devices passes a TransportOpener
// (open_grbl_stage, open_positioner, open_robot, ... take one), so which URIs resolve is
// the caller's choice, not process state: default_transport_opener() knows serial:// and
// tcp:// and refuses `sim`; a simulator's opener (sim/simulator.hpp) also resolves `sim`
// URIs to its in-process ports, so two simulators in one process each keep their own.

#include <memory>
#include <string_view>

#include "palp/devices/clock.hpp"
#include "palp/devices/transport.hpp"
#include "palp/devices/uri.hpp"

namespace palp::devices {

class TransportOpener {
 public:
  virtual ~TransportOpener() = default;

  // kConnectFailed if the device is unreachable, or for a URI this opener does not serve
  // (`sim` without a simulator). The string form throws core::ConfigError for a malformed URI.
  Expected<std::unique_ptr<LineTransport>> open(const DeviceUri& uri, const TransportOptions& options) const {
    return do_open(uri, options);
  }
  Expected<std::unique_ptr<LineTransport>> open(std::string_view uri, const TransportOptions& options) const;
  // The clock drivers of this device must wait on: the device's own (a simulator's for
  // `sim`), otherwise `fallback` (a SteadyClock when null). Note: a simulator reached over
  // tcp:// runs on its own clock; use a real clock (or the sim's real-time mode) with it.
  std::shared_ptr<Clock> clock_for(const DeviceUri& uri,
                                   const std::shared_ptr<Clock>& fallback = nullptr) const;

 protected:
  TransportOpener() = default;
  TransportOpener(const TransportOpener&) = default;
  TransportOpener& operator=(const TransportOpener&) = default;

 private:
  virtual Expected<std::unique_ptr<LineTransport>> do_open(const DeviceUri& uri,
                                                           const TransportOptions& options) const = 0;
  // The device's own clock, or null when the caller's applies.
  virtual std::shared_ptr<Clock> do_clock(const DeviceUri& uri) const = 0;
};

// serial:// and tcp://, each under its device's rig lock (rig_lock.hpp), held while the
// transport lives: kInUse naming the holder when another process drives the device.
// `sim` is kConnectFailed (no in-process simulator). Stateless.
const TransportOpener& default_transport_opener();

// default_transport_opener().open(uri, options).
Expected<std::unique_ptr<LineTransport>> open_transport(const DeviceUri& uri,
                                                        const TransportOptions& options);
Expected<std::unique_ptr<LineTransport>> open_transport(std::string_view uri,
                                                        const TransportOptions& options);

}  // namespace palp::devices
