#include "palp/mapping/field/reading_bins.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace palp::field {

const char* to_string(RowAxis axis) { return axis == RowAxis::kX ? "x" : "y"; }

ReadingBins::ReadingBins(const FieldGeometry& grid, double along_bin_mm, RowAxis along)
    : grid_(grid), along_bin_mm_(along_bin_mm), along_(along) {
  grid_.validate();
  if (!std::isfinite(along_bin_mm) || along_bin_mm <= 0.0 || along_bin_mm > grid.step_mm)
    throw std::invalid_argument("along-row bin must be in (0, step " + std::to_string(grid.step_mm) +
                                "] mm, got " + std::to_string(along_bin_mm));
  bins_.resize(grid_.size());
}

std::size_t ReadingBins::index(int ix, int iy) const {
  if (!grid_.contains(ix, iy))
    throw std::out_of_range("reading bins: point (" + std::to_string(ix) + ", " + std::to_string(iy) +
                            ") is outside the grid");
  return static_cast<std::size_t>(iy) * static_cast<std::size_t>(grid_.nx) + static_cast<std::size_t>(ix);
}

bool ReadingBins::add(double x_mm, double y_mm, double value) {
  if (!std::isfinite(x_mm) || !std::isfinite(y_mm) || !std::isfinite(value)) return false;
  const double u = (x_mm - grid_.x0_mm) / grid_.step_mm;
  const double v = (y_mm - grid_.y0_mm) / grid_.step_mm;
  const double ix = std::round(u);
  const double iy = std::round(v);
  if (ix < 0 || iy < 0 || ix >= grid_.nx || iy >= grid_.ny) return false;
  // Inclusive edges, with a little slack for positions that land on them in floating point.
  constexpr double kSlack = 1e-9;
  const double along = along_ == RowAxis::kX ? u - ix : v - iy;
  const double across = along_ == RowAxis::kX ? v - iy : u - ix;
  if (std::abs(along) * grid_.step_mm > 0.5 * along_bin_mm_ + kSlack) return false;
  if (std::abs(across) > 0.5 + kSlack) return false;
  Bin& b =
      bins_[static_cast<std::size_t>(iy) * static_cast<std::size_t>(grid_.nx) + static_cast<std::size_t>(ix)];
  ++b.count;
  const double d = value - b.mean;
  b.mean += d / b.count;
  b.m2 += d * (value - b.mean);
  return true;
}

double ReadingBins::spread(int ix, int iy) const {
  const Bin& b = bins_[index(ix, iy)];
  return b.count > 1 ? std::sqrt(b.m2 / (b.count - 1)) : 0.0;
}

std::vector<GridRecord> ReadingBins::records(int min_count) const {
  std::vector<GridRecord> out;
  out.reserve(bins_.size());
  for (int iy = 0; iy < grid_.ny; ++iy) {
    for (int ix = 0; ix < grid_.nx; ++ix) {
      const Bin& b = bins_[index(ix, iy)];
      if (b.count >= min_count && b.count > 0) out.push_back({ix, iy, b.mean, false});
    }
  }
  return out;
}

}  // namespace palp::field
