#include "palp/devices/sim/device_port.hpp"

namespace palp::devices::sim {

DevicePort::Io DevicePort::collect() {
  Io io;
  io.out = do_take_output();
  io.delay = do_response_delay();
  if (do_take_disconnect_request()) {
    io.drop = true;
    do_disconnect();
    current_ = 0;
  }
  return io;
}

DevicePort::Session DevicePort::open(Io& io) {
  std::lock_guard lock(mutex_);
  if (current_ != 0) do_disconnect();
  current_ = next_id_++;
  do_connect();
  io = collect();
  return current_;
}

void DevicePort::close(Session s) {
  std::lock_guard lock(mutex_);
  if (s != current_ || s == 0) return;
  do_disconnect();
  current_ = 0;
}

DevicePort::Io DevicePort::write(Session s, std::string_view bytes) {
  std::lock_guard lock(mutex_);
  if (s != current_ || s == 0) return Io{{}, {}, true};
  do_receive(bytes);
  return collect();
}

DevicePort::Io DevicePort::poll(Session s) {
  std::lock_guard lock(mutex_);
  if (s != current_ || s == 0) return Io{{}, {}, true};
  do_advance();
  return collect();
}

bool DevicePort::is_current(Session s) const {
  std::lock_guard lock(mutex_);
  return s != 0 && s == current_;
}

bool DevicePort::connected() const {
  std::lock_guard lock(mutex_);
  return current_ != 0;
}

std::optional<Duration> DevicePort::next_event() const {
  std::lock_guard lock(mutex_);
  if (current_ == 0) return std::nullopt;
  return do_next_event();
}

}  // namespace palp::devices::sim
