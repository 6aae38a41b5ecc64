#include "palp/devices/sim/in_process_transport.hpp"

#include <algorithm>

namespace palp::devices::sim {

InProcessTransport::InProcessTransport(DevicePort& port, std::shared_ptr<SimClock> clock,
                                       TransportOptions options)
    : FramedTransport(std::move(options)), port_(port), clock_(std::move(clock)) {
  (void)open_link();
}

InProcessTransport::~InProcessTransport() { close(); }

DeviceError InProcessTransport::disconnected(const std::string& what) const {
  return make_error(DeviceErrorKind::kDisconnected, device(), what + " (" + address() + ")");
}

void InProcessTransport::absorb(DevicePort::Io io) {
  if (io.delay.count() > 0 || !delayed_.empty()) {
    if (!io.out.empty() || io.drop) {
      delayed_.push_back({std::chrono::steady_clock::now() + io.delay, std::move(io.out), io.drop});
    }
    release_due();
    return;
  }
  arrived_ += io.out;
  if (io.drop) dropped_ = true;
}

void InProcessTransport::release_due() {
  const auto now = std::chrono::steady_clock::now();
  while (!delayed_.empty() && delayed_.front().release <= now) {
    arrived_ += delayed_.front().bytes;
    if (delayed_.front().drop) dropped_ = true;
    delayed_.pop_front();
  }
}

Status InProcessTransport::send(std::string_view bytes, TimePoint /*deadline: the port answers at once*/) {
  if (dropped_ || !port_.is_current(session_)) {
    dropped_ = true;
    return disconnected("connection closed by the device");
  }
  absorb(port_.write(session_, bytes));
  return ok();
}

Status InProcessTransport::receive(std::string& out, TimePoint deadline) {
  for (;;) {
    release_due();
    if (!dropped_) {
      if (port_.is_current(session_)) {
        absorb(port_.poll(session_));
      } else {
        dropped_ = true;
      }
    }
    if (!arrived_.empty()) {
      out += arrived_;
      arrived_.clear();
      return ok();
    }
    if (dropped_ && delayed_.empty()) return disconnected("connection closed by the device");
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return ok();
    // Wait for whichever comes first: the deadline, a held-back chunk, the device's next
    // simulated event (or, on an instant clock, someone else moving the clock).
    auto wake = deadline;
    if (!delayed_.empty()) wake = std::min(wake, delayed_.front().release);
    const auto wall_budget =
        std::min<std::chrono::steady_clock::duration>(wake - now, std::chrono::milliseconds(2));
    const auto next = dropped_ ? std::nullopt : port_.next_event();
    if (next && *next > clock_->now()) {
      clock_->wait_until(std::min(*next, clock_->now() + std::chrono::hours(24)), wall_budget);
    } else if (next) {
      continue;  // due already: poll again
    } else {
      clock_->wait_until(clock_->now() + std::chrono::hours(24), wall_budget);
    }
  }
}

void InProcessTransport::close_link() {
  if (!open_) return;
  port_.close(session_);
  open_ = false;
  delayed_.clear();
  arrived_.clear();
}

Status InProcessTransport::open_link() {
  dropped_ = false;
  DevicePort::Io io;
  session_ = port_.open(io);
  open_ = true;
  absorb(std::move(io));
  return ok();
}

}  // namespace palp::devices::sim
