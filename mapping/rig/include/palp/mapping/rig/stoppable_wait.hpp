#pragma once
// A wait on the rig's clock that a stop request ends: the procedures' settles (probe cycle,
// calibrations, validation) all wait this way, so a SIGINT is seen within one slice.

#include <algorithm>
#include <atomic>
#include <chrono>

#include "palp/devices/clock.hpp"

namespace palp::rig::detail {

inline constexpr double kStopCheckSliceS = 0.05;

// A procedure's optional stop flag (null: it cannot be stopped).
inline bool stop_requested(const std::atomic<bool>* stop) { return stop && stop->load(); }

// Waits `seconds` on `clock` in slices of kStopCheckSliceS; false as soon as `stopped()` is
// true, before, during or at the end of the wait.
template <typename StopPredicate>
bool wait_unless_stopped(devices::Clock& clock, double seconds, StopPredicate&& stopped) {
  double left = seconds;
  while (left > 0.0) {
    if (stopped()) return false;
    const double slice = std::min(left, kStopCheckSliceS);
    clock.sleep_for(
        std::chrono::duration_cast<devices::Clock::Duration>(std::chrono::duration<double>(slice)));
    left -= slice;
  }
  return !stopped();
}

// The operator's pause, on the rig's clock like every other wait: holds while `pause` is set,
// in slices of kStopCheckSliceS, until it clears (true) or `stopped()` becomes true (false). An
// operator's pause has no deadline; the stop request (or a signal setting it) ends it.
template <typename StopPredicate>
bool wait_while_paused(devices::Clock& clock, const std::atomic<bool>& pause, StopPredicate&& stopped) {
  const auto slice =
      std::chrono::duration_cast<devices::Clock::Duration>(std::chrono::duration<double>(kStopCheckSliceS));
  while (pause.load()) {
    if (stopped()) return false;
    clock.sleep_for(slice);
  }
  return !stopped();
}

}  // namespace palp::rig::detail
