#pragma once
// Readings taken while sliding, gathered onto a scan's grid: the sliding lines run along x (one
// every step in y) or along y (one every step in x); each grid point collects the readings of
// its line that lie within half an along-line bin of it (the bin is narrower than the step by default, so that a value
// is a local mean and not blurred over the whole step). Per point: count, mean and spread
// (sample standard deviation), Welford's update so a large offset loses nothing.
//
//   ReadingBins bins(geometry, 0.5);
//   for (const auto& r : row) bins.add(r.x_mm, r.y_mm, r.stiffness_n_per_mm);
//   StiffnessGrid grid = StiffnessGrid::from_records(geometry, bins.records());

#include <cstdint>
#include <vector>

#include "palp/mapping/field/scalar_field.hpp"
#include "palp/mapping/field/stiffness_grid.hpp"

namespace palp::field {

// The stage axis the sliding lines run along.
enum class RowAxis { kX, kY };
const char* to_string(RowAxis axis);  // "x", "y"

class ReadingBins {
 public:
  // Throws std::invalid_argument for an invalid geometry or an along-row bin that is not in
  // (0, step].
  ReadingBins(const FieldGeometry& grid, double along_bin_mm, RowAxis along = RowAxis::kX);

  // Adds one reading at (x_mm, y_mm) to the point whose bin holds it; false (nothing added)
  // when it lies in no bin: between two bins, off the rows' half step, outside the grid, or
  // not finite.
  bool add(double x_mm, double y_mm, double value);

  [[nodiscard]] const FieldGeometry& geometry() const { return grid_; }
  [[nodiscard]] double along_bin_mm() const { return along_bin_mm_; }
  [[nodiscard]] int count(int ix, int iy) const { return bins_[index(ix, iy)].count; }
  [[nodiscard]] double mean(int ix, int iy) const { return bins_[index(ix, iy)].mean; }
  // Sample standard deviation (n - 1); 0 for fewer than two readings.
  [[nodiscard]] double spread(int ix, int iy) const;
  // Every point with at least `min_count` readings, its mean as the value.
  [[nodiscard]] std::vector<GridRecord> records(int min_count = 1) const;

 private:
  struct Bin {
    int count = 0;
    double mean = 0.0;
    double m2 = 0.0;
  };
  [[nodiscard]] std::size_t index(int ix, int iy) const;

  FieldGeometry grid_;
  double along_bin_mm_;
  RowAxis along_;
  std::vector<Bin> bins_;
};

}  // namespace palp::field
