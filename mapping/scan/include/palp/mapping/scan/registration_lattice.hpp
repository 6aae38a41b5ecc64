#pragma once
// The size of a continuous scan's registration lattice (surface_registration.hpp), known before
// anything runs: the config refuses a lattice too large at load, and the registration builds
// the lattice with the same intervals.

#include <array>
#include <optional>
#include <string>

namespace palp::scan {

// The most points a registration lattice may have. The paper's phantom registers on 36 (10 mm
// over 80 x 25 mm); at 1 mm the same region has 2,106, as many contact searches as its raster
// scan probes points, and a registration finer than the map it serves buys nothing. 2,500 admits
// that and bounds the registration to about an hour of rig time (each search is a slow approach).
inline constexpr int kMaxRegistrationPoints = 2500;

// The number of points registration_lattice gives for a region of `size_mm` at `step_mm`,
// without building it (step_mm > 0).
long long registration_lattice_points(const std::array<double, 2>& size_mm, double step_mm);
// Why a lattice of `step_mm` over `size_mm` is refused (more than kMaxRegistrationPoints
// points: the count, and the smallest step, to 0.1 mm, that fits), or nothing when it is not.
std::optional<std::string> registration_lattice_size_problem(const std::array<double, 2>& size_mm,
                                                             double step_mm);

// ceil(size / step) equal intervals (at least one unless the size is 0), so both edges of the
// region are lattice points.
int registration_intervals(double size_mm, double step_mm);

}  // namespace palp::scan
