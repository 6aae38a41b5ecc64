#pragma once
// Stored sliding readings onto the scan's grid: stiffness and the friction ratio, binned along
// each line (ReadingBins).

#include <span>

#include "palp/mapping/field/reading_bins.hpp"
#include "palp/mapping/field/scalar_field.hpp"
#include "palp/storage/records.hpp"

namespace palp::scan {

// The readings on the scan's grid: stiffness = normal force / probe depth (N/mm), and the
// friction ratio (friction / normal, an estimate of mu) where the normal force is positive.
// Flagged readings (a feed hold) are left out.
struct ContinuousBins {
  field::ReadingBins stiffness;
  field::ReadingBins friction_ratio;
};
ContinuousBins bin_readings(std::span<const storage::ReadingRecord> readings,
                            const field::FieldGeometry& grid, double bin_mm, double depth_mm,
                            field::RowAxis axis);
}  // namespace palp::scan
