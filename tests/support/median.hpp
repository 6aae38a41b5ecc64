#pragma once
// The median of a test's measured ratios (NaN for none; the mean of the middle two for an even
// count).

#include <algorithm>
#include <cmath>
#include <vector>

namespace palp::testing {

inline double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t mid = v.size() / 2;
  return v.size() % 2 == 1 ? v[mid] : 0.5 * (v[mid - 1] + v[mid]);
}

}  // namespace palp::testing
