#pragma once
// "Nice" axis and colorbar ticks: multiples of 1, 2 or 5 times a power of ten.

#include <string>
#include <vector>

namespace palp::field {

struct Ticks {
  double step = 1.0;
  std::vector<double> values;  // ascending, inside [lo, hi]
  int decimals = 0;            // enough to tell neighbouring ticks apart
};

// About `target` ticks (at least 2 values when hi > lo). Throws std::invalid_argument unless
// lo <= hi are finite and target >= 1.
[[nodiscard]] Ticks nice_ticks(double lo, double hi, int target);
[[nodiscard]] std::string format_tick(double value, int decimals);

}  // namespace palp::field
