#pragma once
// Only one client controls the rig at a time; the others watch. A client (the page's random id
// in the X-Palpate-Client header) holds control from its first control request until it has
// been silent for the lease time; every request it makes renews it.

#include <chrono>
#include <mutex>
#include <string>

namespace palp::console {

class ControlLease {
 public:
  using Clock = std::chrono::steady_clock;
  explicit ControlLease(Clock::duration lease = std::chrono::seconds(15)) : lease_(lease) {}

  // Takes or renews control for `client`; false while another client holds it.
  bool claim(const std::string& client, Clock::time_point now = Clock::now()) {
    std::lock_guard lock(mutex_);
    if (!held_ || holder_ == client || now - last_seen_ > lease_) {
      held_ = true;
      holder_ = client;
      last_seen_ = now;
      return true;
    }
    return false;
  }
  // Renews the lease if `client` holds it (a page polling the rig keeps its control).
  void touch(const std::string& client, Clock::time_point now = Clock::now()) {
    std::lock_guard lock(mutex_);
    if (held_ && holder_ == client) last_seen_ = now;
  }
  bool holds(const std::string& client, Clock::time_point now = Clock::now()) const {
    std::lock_guard lock(mutex_);
    return held_ && holder_ == client && now - last_seen_ <= lease_;
  }
  void release(const std::string& client) {
    std::lock_guard lock(mutex_);
    if (holder_ == client) held_ = false;
  }

 private:
  mutable std::mutex mutex_;
  Clock::duration lease_;
  bool held_ = false;
  std::string holder_;
  Clock::time_point last_seen_{};
};

}  // namespace palp::console
