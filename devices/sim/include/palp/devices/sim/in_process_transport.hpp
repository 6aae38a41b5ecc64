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

class InProcessTransport final : public LineTransport {
 public:
  // Connects at once (the device prints its greeting). `port` must outlive the transport.
  InProcessTransport(DevicePort& port, std::shared_ptr<SimClock> clock, TransportOptions options = {});
  ~InProcessTransport() override;
  InProcessTransport(const InProcessTransport&) = delete;
  InProcessTransport& operator=(const InProcessTransport&) = delete;

  Status write_line(std::string_view line) override;
  Status write_byte(std::uint8_t byte) override;
  Expected<std::string> read_line(std::chrono::nanoseconds timeout) override;
  std::vector<std::string> drain() override;
  void close() override;
  Status reconnect() override;
  bool is_open() const override { return open_; }
  std::string address() const override { return "sim:" + port_.name(); }
  const std::string& device() const override { return options_.device; }

 private:
  using WallTime = std::chrono::steady_clock::time_point;
  struct Delayed {
    WallTime release;
    std::string bytes;
    bool drop = false;
  };
  Status send(std::string_view bytes);
  void absorb(DevicePort::Io io);
  void release_due();
  DeviceError disconnected(const std::string& what) const;

  DevicePort& port_;
  std::shared_ptr<SimClock> clock_;
  TransportOptions options_;
  LineFramer framer_;
  DevicePort::Session session_ = 0;
  bool open_ = false;
  bool dropped_ = false;  // the device closed the connection (fault or takeover)
  std::deque<Delayed> delayed_;
};

}  // namespace palp::devices::sim
