#pragma once
// A LineTransport straight onto a simulated device (no sockets, no threads): what the
// `sim` URI and the default demo use. Bytes go through the same DevicePort (emulator,
// faults) as the TCP servers, so drivers see the same behaviour in-process.
//
// Reads wait in wall time at most their timeout. While waiting, the device is polled so
// that simulated time that passes (real-time/scaled clocks, or another thread sleeping on
// an instant clock) produces its output; slow-response faults hold bytes back in wall time.
// One owner thread, as for every LineTransport.

#include <chrono>
#include <deque>
#include <memory>
#include <string>

#include "palp/devices/sim/clock.hpp"
#include "palp/devices/sim/device_port.hpp"
#include "palp/devices/transport.hpp"

namespace palp::devices::sim {

class InProcessTransport final : public FramedTransport {
 public:
  // Connects at once (the device prints its greeting). `port` must outlive the transport.
  InProcessTransport(DevicePort& port, std::shared_ptr<SimClock> clock, TransportOptions options = {});
  ~InProcessTransport() override;
  InProcessTransport(const InProcessTransport&) = delete;
  InProcessTransport& operator=(const InProcessTransport&) = delete;

  bool is_open() const override { return open_; }
  std::string address() const override { return "sim:" + port_.name(); }

 private:
  struct Delayed {
    TimePoint release;
    std::string bytes;
    bool drop = false;
  };
  Status send(std::string_view bytes, TimePoint deadline) override;
  Status receive(std::string& out, TimePoint deadline) override;
  Status open_link() override;
  void close_link() override;

  void absorb(DevicePort::Io io);
  void release_due();
  DeviceError disconnected(const std::string& what) const;

  DevicePort& port_;
  std::shared_ptr<SimClock> clock_;
  DevicePort::Session session_ = 0;
  bool open_ = false;
  bool dropped_ = false;  // the device closed the connection (fault or takeover)
  std::string arrived_;   // output delivered and not yet received
  std::deque<Delayed> delayed_;
};

}  // namespace palp::devices::sim
