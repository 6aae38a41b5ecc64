#include "palp/devices/sim/clock.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

namespace palp::devices::sim {

const char* to_string(ClockMode mode) {
  switch (mode) {
    case ClockMode::kRealtime: return "realtime";
    case ClockMode::kScaled: return "scaled";
    case ClockMode::kInstant: return "instant";
  }
  return "?";
}

ClockMode parse_clock_mode(std::string_view text) {
  if (text == "realtime") return ClockMode::kRealtime;
  if (text == "scaled") return ClockMode::kScaled;
  if (text == "instant") return ClockMode::kInstant;
  throw std::invalid_argument("unknown clock mode '" + std::string(text) + "' (realtime, scaled, instant)");
}

SimClock::SimClock(ClockMode mode, double factor)
    : mode_(mode),
      factor_(mode == ClockMode::kRealtime ? 1.0 : factor),
      epoch_(std::chrono::steady_clock::now()) {
  if (!(std::isfinite(factor_) && factor_ > 0.0)) {
    throw std::invalid_argument("clock factor must be > 0, got " + std::to_string(factor));
  }
}

Clock::Duration SimClock::now() const {
  if (mode_ == ClockMode::kInstant) {
    std::lock_guard lock(mutex_);
    return instant_now_;
  }
  const auto wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(wall * factor_));
}

void SimClock::sleep_for(Duration d) {
  if (d <= Duration::zero()) return;
  if (mode_ == ClockMode::kInstant) {
    Duration now;
    {
      std::lock_guard lock(mutex_);
      instant_now_ += d;
      now = instant_now_;
    }
    cv_.notify_all();
    notify_listeners(now);
    return;
  }
  std::this_thread::sleep_for(
      std::chrono::duration<double>(std::chrono::duration<double>(d).count() / factor_));
}

bool SimClock::advance_to(Duration t) {
  if (mode_ != ClockMode::kInstant) return false;
  Duration now;
  {
    std::lock_guard lock(mutex_);
    if (t > instant_now_) instant_now_ = t;
    now = instant_now_;
  }
  cv_.notify_all();
  notify_listeners(now);
  return true;
}

std::uint64_t SimClock::add_advance_listener(AdvanceListener listener) {
  std::lock_guard lock(listeners_mutex_);
  const std::uint64_t id = next_listener_id_++;
  listeners_.emplace(id, std::move(listener));
  return id;
}

void SimClock::remove_advance_listener(std::uint64_t id) {
  std::lock_guard lock(listeners_mutex_);
  listeners_.erase(id);
}

void SimClock::notify_listeners(Duration now) {
  std::lock_guard lock(listeners_mutex_);
  for (auto& [id, listener] : listeners_) listener(now);
}

bool SimClock::wait_until(Duration t, std::chrono::steady_clock::duration wall_timeout) {
  const auto wall_deadline = std::chrono::steady_clock::now() + wall_timeout;
  std::unique_lock lock(mutex_);
  const unsigned long generation = interrupt_generation_;
  if (mode_ == ClockMode::kInstant) {
    cv_.wait_until(lock, wall_deadline,
                   [&] { return instant_now_ >= t || interrupt_generation_ != generation; });
    return instant_now_ >= t;
  }
  // Wall-clock driven: wait for the wall instant that maps to t (or the deadline).
  const auto wall_for_t =
      epoch_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                   std::chrono::duration<double>(std::chrono::duration<double>(t).count() / factor_));
  while (interrupt_generation_ == generation) {
    lock.unlock();
    const bool reached = now() >= t;
    lock.lock();
    if (reached || std::chrono::steady_clock::now() >= wall_deadline) break;
    const auto until = std::min(wall_for_t + std::chrono::microseconds(1), wall_deadline);
    cv_.wait_until(lock, until, [&] { return interrupt_generation_ != generation; });
  }
  lock.unlock();
  return now() >= t;
}

void SimClock::interrupt_waiters() {
  {
    std::lock_guard lock(mutex_);
    ++interrupt_generation_;
  }
  cv_.notify_all();
}

}  // namespace palp::devices::sim
