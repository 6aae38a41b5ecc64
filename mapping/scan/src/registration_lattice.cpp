#include "palp/mapping/scan/registration_lattice.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace palp::scan {

int registration_intervals(double size_mm, double step_mm) {
  if (size_mm <= 0.0) return 0;
  // A size that is a multiple of the step up to rounding gets no extra interval.
  return std::max(1, static_cast<int>(std::ceil(size_mm / step_mm - 1e-9)));
}

long long registration_lattice_points(const std::array<double, 2>& size_mm, double step_mm) {
  return (static_cast<long long>(registration_intervals(size_mm[0], step_mm)) + 1) *
         (static_cast<long long>(registration_intervals(size_mm[1], step_mm)) + 1);
}

std::optional<std::string> registration_lattice_size_problem(const std::array<double, 2>& size_mm,
                                                             double step_mm) {
  const long long points = registration_lattice_points(size_mm, step_mm);
  if (points <= kMaxRegistrationPoints) return std::nullopt;
  // The steps at which an axis loses an interval are its size over a whole number: the
  // smallest of those that fits is the smallest step that does.
  double fits_mm = std::max(size_mm[0], size_mm[1]);
  for (const double size : size_mm) {
    for (int k = 1; k <= kMaxRegistrationPoints; ++k) {
      const double step = size / k;
      if (step >= step_mm && step < fits_mm &&
          registration_lattice_points(size_mm, step) <= kMaxRegistrationPoints)
        fits_mm = step;
    }
  }
  const double suggested_mm = std::ceil(fits_mm * 10.0 - 1e-9) / 10.0;
  return fmt::format(
      "the registration lattice over region.size_mm = [{:g}, {:g}] would have {} points ({} x {}), more than "
      "the {} allowed; use a step of at least {:g} mm, got {:g}",
      size_mm[0], size_mm[1], points, registration_intervals(size_mm[0], step_mm) + 1,
      registration_intervals(size_mm[1], step_mm) + 1, kMaxRegistrationPoints, suggested_mm, step_mm);
}

}  // namespace palp::scan
