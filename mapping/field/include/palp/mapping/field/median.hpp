#pragma once
// The median of a set of values (the mean of the middle two for an even count; NaN for none),
// for the robust statistics of maps, peaks and fitted surfaces.

#include <vector>

namespace palp::field {

[[nodiscard]] double median(std::vector<double> values);

}  // namespace palp::field
