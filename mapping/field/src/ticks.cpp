#include "palp/mapping/field/ticks.hpp"

#include <fmt/format.h>
#include <cmath>
#include <stdexcept>

namespace palp::field {

Ticks nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
    throw std::invalid_argument(fmt::format("tick range [{}, {}] is not an ascending finite range", lo, hi));
  }
  if (target < 1) throw std::invalid_argument(fmt::format("tick target must be >= 1, got {}", target));
  Ticks t;
  const double span = hi - lo;
  if (span <= 0.0) {
    t.values = {lo};
    t.step = 1.0;
    t.decimals = 2;
    return t;
  }
  const double raw = span / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double residual = raw / magnitude;
  const double nice = residual < 1.5 ? 1.0 : residual < 3.0 ? 2.0 : residual < 7.0 ? 5.0 : 10.0;
  t.step = nice * magnitude;
  const double eps = 1e-9 * t.step;
  for (double k = std::ceil((lo - eps) / t.step); k * t.step <= hi + eps; k += 1.0) {
    const double v = k * t.step;
    t.values.push_back(std::abs(v) < eps ? 0.0 : v);
  }
  t.decimals = std::max(0, static_cast<int>(-std::floor(std::log10(t.step) + 1e-9)));
  return t;
}

std::string format_tick(double value, int decimals) { return fmt::format("{:.{}f}", value, decimals); }

}  // namespace palp::field
