#pragma once
// The simulated devices on loopback TCP: one Boost.Asio acceptor per device on
// 127.0.0.1, port chosen by the OS (or given), all served by one background io thread;
// a second thread sleeps on the simulated clock and wakes the io thread when a device has
// something to do at a simulated time (a load-cell sample, a move ending in real time).
// One host per device at a time, as on a serial port: a connection that comes while a live
// host holds the device is closed at once (the running host is not disturbed). TCP_NODELAY.
//
// stop() (and the destructor) closes every socket and joins both threads.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "palp/devices/sim/clock.hpp"
#include "palp/devices/sim/device_port.hpp"

namespace palp::devices::sim {

struct SimServerOptions {
  std::string host = "127.0.0.1";  // loopback only
  // A connection whose host does not read has its output dropped beyond this.
  std::size_t max_pending_output = std::size_t{256} * 1024;
};

class SimTcpServers {
 public:
  struct Endpoint {
    DevicePort* port = nullptr;
    std::uint16_t requested_port = 0;  // 0: OS-chosen
  };

  // Binds and starts serving; throws std::runtime_error naming the device if a port
  // cannot be bound. The ports and the clock must outlive the servers.
  SimTcpServers(const std::vector<Endpoint>& endpoints, std::shared_ptr<SimClock> clock,
                SimServerOptions options = {});
  ~SimTcpServers();
  SimTcpServers(const SimTcpServers&) = delete;
  SimTcpServers& operator=(const SimTcpServers&) = delete;

  // Bound port of a device ("stage", ...); throws std::invalid_argument for unknown names.
  std::uint16_t port(const std::string& device) const;
  // "tcp://127.0.0.1:PORT".
  std::string uri(const std::string& device) const;
  std::vector<std::string> devices() const;
  // Open connections right now (sockets accepted and not yet closed).
  std::size_t open_connections() const;
  // Connections to `device` closed on arrival because another host held it.
  std::size_t refused_connections(const std::string& device) const;
  void stop();
  bool running() const { return running_; }

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> running_{false};
};

}  // namespace palp::devices::sim
