#pragma once
// Time as the devices and the scan session see it. Everything that waits for physical
// time to pass (settling, polling a stage, collecting load-cell readings) calls
// Clock::sleep_for, so a simulated world can run in real time, scaled, or instantly:
// an instant clock does not sleep but still advances, so a scan reports its physical
// duration.

#include <chrono>
#include <memory>

namespace palp::devices {

class Clock {
 public:
  using Duration = std::chrono::nanoseconds;
  virtual ~Clock() = default;
  // Time since the clock's epoch (physical/simulated time).
  virtual Duration now() const = 0;
  // Let `d` of physical time pass.
  virtual void sleep_for(Duration d) = 0;
};

// Wall clock: std::chrono::steady_clock and std::this_thread::sleep_for.
class SteadyClock final : public Clock {
 public:
  SteadyClock();
  Duration now() const override;
  void sleep_for(Duration d) override;

 private:
  std::chrono::steady_clock::time_point epoch_;
};

std::shared_ptr<Clock> make_steady_clock();

// A clock that only moves when told: sleep_for(d) advances now() by d at once. For unit
// tests of drivers (no real waiting); the simulator has its own clocks.
class ManualClock final : public Clock {
 public:
  Duration now() const override { return now_; }
  void sleep_for(Duration d) override {
    if (d > Duration::zero()) now_ += d;
    total_slept_ += d > Duration::zero() ? d : Duration::zero();
    ++sleeps_;
  }
  void advance(Duration d) { now_ += d; }
  Duration total_slept() const { return total_slept_; }
  int sleeps() const { return sleeps_; }

 private:
  Duration now_{0};
  Duration total_slept_{0};
  int sleeps_ = 0;
};

}  // namespace palp::devices
