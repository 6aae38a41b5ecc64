#pragma once
// Rig-clock times in seconds: the session clock the procedures stamp samples, lines, readings and
// durations with (simulated time on the simulator).

#include <chrono>

#include "palp/devices/clock.hpp"

namespace palp::rig::detail {

inline double seconds(std::chrono::nanoseconds t) { return std::chrono::duration<double>(t).count(); }
inline double elapsed_s(const devices::Clock& clock) { return seconds(clock.now()); }

}  // namespace palp::rig::detail
