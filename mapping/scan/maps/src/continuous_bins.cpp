#include "palp/mapping/scan/maps/continuous_bins.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace palp::scan {

ContinuousBins bin_readings(std::span<const storage::ReadingRecord> readings,
                            const field::FieldGeometry& grid, double bin_mm, double depth_mm,
                            field::RowAxis axis) {
  if (!(depth_mm > 0.0)) throw std::invalid_argument(fmt::format("bin_readings: depth {} mm", depth_mm));
  ContinuousBins bins{field::ReadingBins(grid, bin_mm, axis), field::ReadingBins(grid, bin_mm, axis)};
  for (const storage::ReadingRecord& r : readings) {
    if (r.flags != 0) continue;
    bins.stiffness.add(r.x_mm, r.y_mm, r.normal_force_n / depth_mm);
    if (r.normal_force_n > 0.0)
      bins.friction_ratio.add(r.x_mm, r.y_mm, r.friction_force_n / r.normal_force_n);
  }
  return bins;
}

}  // namespace palp::scan
