#pragma once
// The simulator's clock. Three modes:
//   realtime  simulated time = wall time since construction; sleep_for sleeps.
//   scaled    simulated time = factor * wall time (factor 10: ten simulated seconds per
//             wall second); sleep_for(d) sleeps d / factor of wall time.
//   instant   nothing sleeps: sleep_for(d) advances simulated time by d at once and wakes
//             every thread waiting in wait_until (the simulated servers). A scan still
//             reports its physical duration.
// Thread-safe. Simulated servers call wait_until(t, wall_timeout) to block until simulated
// time reaches t (for example the next load-cell sample instant), with a wall-clock bound
// so that they can notice a stop request.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "palp/devices/clock.hpp"

namespace palp::devices::sim {

enum class ClockMode { kRealtime, kScaled, kInstant };

// The scaled clock's factor (simulated seconds per wall second), in every config and flag: a
// thousandth of real time is already a slow-motion test; beyond a million, instant is exact.
inline constexpr double kMinClockFactor = 1e-3;
inline constexpr double kMaxClockFactor = 1e6;

// "realtime", "scaled", "instant"; parse throws std::invalid_argument naming the value.
const char* to_string(ClockMode mode);
ClockMode parse_clock_mode(std::string_view text);

class SimClock final : public Clock {
 public:
  // `factor` is simulated seconds per wall second; used by kScaled only (must be > 0,
  // throws std::invalid_argument). kRealtime behaves as kScaled with factor 1.
  explicit SimClock(ClockMode mode = ClockMode::kInstant, double factor = 1.0);

  Duration now() const override;
  // Instant: time := max(time, now() + d), then wakes waiters. Otherwise sleeps d / factor.
  void sleep_for(Duration d) override;

  // Instant mode only: time := max(time, t), wakes waiters, returns true. Other modes do
  // nothing and return false (time there follows the wall clock; use wait_until).
  // The GRBL emulator uses this to finish a move "when asked for completion".
  bool advance_to(Duration t);

  // Blocks until now() >= t, or until `wall_timeout` of wall time has passed, or until
  // interrupt_waiters() is called. Returns true if simulated time reached t.
  bool wait_until(Duration t, std::chrono::steady_clock::duration wall_timeout);

  // Wakes every thread in wait_until (they return now() >= t). For server shutdown.
  void interrupt_waiters();

  // Instant mode: called with the new time on the advancing thread, right after every
  // sleep_for/advance_to, so a simulated server can answer without a thread hand-off
  // through a waiting ticker. Listeners must be quick and must not call back into the
  // clock's listener functions. Returns an id for remove_advance_listener, which waits
  // for a running call to finish.
  using AdvanceListener = std::function<void(Duration now)>;
  std::uint64_t add_advance_listener(AdvanceListener listener);
  void remove_advance_listener(std::uint64_t id);

  ClockMode mode() const { return mode_; }
  double factor() const { return factor_; }

 private:
  ClockMode mode_;
  double factor_;
  std::chrono::steady_clock::time_point epoch_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  Duration instant_now_{0};
  unsigned long interrupt_generation_ = 0;

  void notify_listeners(Duration now);
  std::mutex listeners_mutex_;
  std::map<std::uint64_t, AdvanceListener> listeners_;
  std::uint64_t next_listener_id_ = 1;
};

}  // namespace palp::devices::sim
