#pragma once
// The stiffness grid of one scan: one value per grid point, with the points that were flagged
// (force limit, failed contact, ...) or never measured masked. Masked points get a fill value so
// that the spline has a complete grid, but the grid remembers them so that images and exports
// can show them as missing rather than as data.

#include <cstdint>
#include <span>
#include <vector>

#include "palp/mapping/field/scalar_field.hpp"

namespace palp::field {

// One probe result, as the scan stores it (grid indices, not positions).
struct GridRecord {
  int ix = 0;
  int iy = 0;
  double stiffness_n_per_mm = 0.0;
  bool flagged = false;
};

enum class PointState : std::uint8_t { measured, flagged, missing };

struct GridPoint {
  int ix = 0;
  int iy = 0;
  PointState state = PointState::missing;
};

class StiffnessGrid {
 public:
  // Throws std::invalid_argument for an invalid geometry, a record outside it, two records for
  // one point, or no usable (unflagged, finite) record at all. A record with a non-finite
  // stiffness is treated as flagged.
  static StiffnessGrid from_records(const FieldGeometry& geometry, std::span<const GridRecord> records);

  [[nodiscard]] const FieldGeometry& geometry() const { return filled_.geometry; }
  // Measured values, masked points replaced by the harmonic fill (see fill_masked_harmonic).
  [[nodiscard]] const ScalarField& filled() const { return filled_; }
  [[nodiscard]] PointState state(int ix, int iy) const { return state_[filled_.index(ix, iy)]; }
  [[nodiscard]] bool masked(int ix, int iy) const { return state(ix, iy) != PointState::measured; }
  [[nodiscard]] std::vector<GridPoint> masked_points() const;
  [[nodiscard]] int measured_count() const { return measured_; }
  [[nodiscard]] int masked_count() const { return static_cast<int>(geometry().size()) - measured_; }

 private:
  ScalarField filled_;
  std::vector<PointState> state_;
  int measured_ = 0;
};

// Replaces the values where known[i] is false by the discrete harmonic interpolant of the known
// ones: each unknown value is the mean of its 4-neighbours inside the grid (a discrete Laplace
// equation with the known points as Dirichlet data and a zero-flux edge). The fill has no
// interior extrema, so it never invents a peak, and it is exact for fields linear in x and y when
// the known points surround the hole. Solved directly (sparse Cholesky). Throws
// std::invalid_argument if no point is known.
void fill_masked_harmonic(ScalarField& field, const std::vector<bool>& known);

}  // namespace palp::field
