#include "palp/devices/sim/in_process_transport.hpp"

#include <algorithm>

namespace palp::devices::sim {

InProcessTransport::InProcessTransport(DevicePort& port, std::shared_ptr<SimClock> clock, TransportOptions options)
    : port_(port), clock_(std::move(clock)), options_(std::move(options)), framer_(options_.max_line_length) {
  DevicePort::Io io;
  session_ = port_.open(io);
  open_ = true;
  absorb(std::move(io));
}

InProcessTransport::~InProcessTransport() { close(); }

DeviceError InProcessTransport::disconnected(const std::string& what) const {
  return make_error(DeviceErrorKind::kDisconnected, options_.device, what + " (" + address() + ")");
}

void InProcessTransport::absorb(DevicePort::Io io) {
  if (io.delay.count() > 0 || !delayed_.empty()) {
    if (!io.out.empty() || io.drop) {
      delayed_.push_back({std::chrono::steady_clock::now() + io.delay, std::move(io.out), io.drop});
    }
    release_due();
    return;
  }
  if (!io.out.empty()) framer_.feed(io.out);
  if (io.drop) dropped_ = true;
}

void InProcessTransport::release_due() {
  const auto now = std::chrono::steady_clock::now();
  while (!delayed_.empty() && delayed_.front().release <= now) {
    framer_.feed(delayed_.front().bytes);
    if (delayed_.front().drop) dropped_ = true;
    delayed_.pop_front();
  }
}

Status InProcessTransport::send(std::string_view bytes) {
  if (!open_) return disconnected("transport is closed");
  if (dropped_ || !port_.is_current(session_)) {
    dropped_ = true;
    return disconnected("connection closed by the device");
  }
  absorb(port_.write(session_, bytes));
  return ok();
}

Status InProcessTransport::write_line(std::string_view line) {
  std::string bytes;
  bytes.reserve(line.size() + 1);
  bytes.append(line);
  bytes.push_back('\n');
  return send(bytes);
}

Status InProcessTransport::write_byte(std::uint8_t byte) {
  const char c = static_cast<char>(byte);
  return send(std::string_view(&c, 1));
}

Expected<std::string> InProcessTransport::read_line(std::chrono::nanoseconds timeout) {
  if (!open_) return disconnected("transport is closed");
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    release_due();
    if (framer_.has_line()) return framer_.pop();
    if (!dropped_) {
      if (port_.is_current(session_)) {
        absorb(port_.poll(session_));
      } else {
        dropped_ = true;
      }
      if (framer_.has_line()) return framer_.pop();
    }
    if (dropped_ && delayed_.empty()) return disconnected("connection closed by the device");
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      return make_error(DeviceErrorKind::kTimeout, options_.device,
                        "no complete line within " +
                            std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) +
                            " ms (" + address() + ")");
    }
    // Wait for whichever comes first: the deadline, a held-back chunk, the device's next
    // simulated event (or, on an instant clock, someone else moving the clock).
    auto wake = deadline;
    if (!delayed_.empty()) wake = std::min(wake, delayed_.front().release);
    const auto wall_budget = std::min<std::chrono::steady_clock::duration>(wake - now, std::chrono::milliseconds(2));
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

std::vector<std::string> InProcessTransport::drain() {
  std::vector<std::string> lines;
  if (!open_) return lines;
  release_due();
  if (!dropped_ && port_.is_current(session_)) absorb(port_.poll(session_));
  while (framer_.has_line()) lines.push_back(framer_.pop());
  framer_.clear();
  return lines;
}

void InProcessTransport::close() {
  if (!open_) return;
  port_.close(session_);
  open_ = false;
  delayed_.clear();
  framer_.clear();
}

Status InProcessTransport::reconnect() {
  close();
  dropped_ = false;
  DevicePort::Io io;
  session_ = port_.open(io);
  open_ = true;
  absorb(std::move(io));
  return ok();
}

}  // namespace palp::devices::sim
