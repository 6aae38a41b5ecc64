#pragma once
// Waiting on what a test can observe (a state, a row, a count), never on a fixed stretch of
// wall time: `condition` is polled until it holds or a generous deadline passes, so a loaded
// machine only makes the wait longer. The caller says what was awaited when it fails:
//
//   ASSERT_TRUE(wait_until([&] { return world.stage_x_mm() > 51.0; })) << "the stage never moved";

#include <chrono>
#include <thread>

namespace palp::testing {

// The deadline of every wait on an observable condition: long enough for a loaded 2-core CI
// machine, reached only when what was awaited never happens.
inline constexpr std::chrono::seconds kObservableDeadline{60};

// True once `condition()` returned true; false if it still did not at `deadline` from now.
// Polls every `period`.
template <typename Condition>
bool wait_until(Condition condition, std::chrono::milliseconds deadline = kObservableDeadline,
                std::chrono::milliseconds period = std::chrono::milliseconds(5)) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (true) {
    if (condition()) return true;
    if (std::chrono::steady_clock::now() >= end) return condition();
    std::this_thread::sleep_for(period);  // polls the condition
  }
}

}  // namespace palp::testing
