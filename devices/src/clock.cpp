#include "palp/devices/clock.hpp"

#include <thread>

namespace palp::devices {

SteadyClock::SteadyClock() : epoch_(std::chrono::steady_clock::now()) {}

Clock::Duration SteadyClock::now() const {
  return std::chrono::duration_cast<Duration>(std::chrono::steady_clock::now() - epoch_);
}

void SteadyClock::sleep_for(Duration d) {
  if (d > Duration::zero()) std::this_thread::sleep_for(d);
}

std::shared_ptr<Clock> make_steady_clock() { return std::make_shared<SteadyClock>(); }

}  // namespace palp::devices
