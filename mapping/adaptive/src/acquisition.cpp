#include "palp/mapping/adaptive/acquisition.hpp"

#include "palp/mapping/field/median.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace palp::adaptive {

namespace {

void check_size(const CandidateGrid& grid, Eigen::Index size, const char* what) {
  if (size != grid.size()) {
    throw std::invalid_argument(std::string("acquisition: ") + what + " has " + std::to_string(size) +
                                " entries, the grid " + std::to_string(grid.size()));
  }
}

}  // namespace

void CandidateGrid::validate() const {
  if (nx < 1 || ny < 1 || !std::isfinite(step_mm) || step_mm <= 0.0) {
    throw std::invalid_argument("candidate grid must have nx, ny >= 1 and step_mm > 0, got " +
                                std::to_string(nx) + " x " + std::to_string(ny) + " at " +
                                std::to_string(step_mm) + " mm");
  }
}

LevelThreshold robust_level_threshold(const Eigen::Ref<const Eigen::VectorXd>& observations,
                                      const AcquisitionOptions& options) {
  if (observations.size() == 0) {
    throw std::invalid_argument("robust_level_threshold: no observations");
  }
  std::vector<double> v(observations.data(), observations.data() + observations.size());
  LevelThreshold out;
  out.background = field::median(v);
  for (double& x : v) {
    x = std::abs(x - out.background);
  }
  const double robust_sigma = 1.4826 * field::median(v);  // MAD scaled to a normal's sigma
  const double range = observations.maxCoeff() - out.background;
  out.threshold = out.background + std::max(options.threshold_mad_multiple * robust_sigma,
                                            options.threshold_range_fraction * range);
  return out;
}

Eigen::VectorXd window_max(const CandidateGrid& grid, const Eigen::Ref<const Eigen::VectorXd>& values,
                           int radius_cells) {
  check_size(grid, values.size(), "values");
  const int r = std::max(0, radius_cells);
  Eigen::VectorXd along_x(values.size());
  for (int iy = 0; iy < grid.ny; ++iy) {
    for (int ix = 0; ix < grid.nx; ++ix) {
      const int lo = std::max(0, ix - r);
      const int hi = std::min(grid.nx - 1, ix + r);
      along_x(grid.index(ix, iy)) = values.segment(grid.index(lo, iy), hi - lo + 1).maxCoeff();
    }
  }
  Eigen::VectorXd out(values.size());
  for (int iy = 0; iy < grid.ny; ++iy) {
    const int lo = std::max(0, iy - r);
    const int hi = std::min(grid.ny - 1, iy + r);
    for (int ix = 0; ix < grid.nx; ++ix) {
      double m = -std::numeric_limits<double>::infinity();
      for (int j = lo; j <= hi; ++j) {
        m = std::max(m, along_x(grid.index(ix, j)));
      }
      out(grid.index(ix, iy)) = m;
    }
  }
  return out;
}

Eigen::VectorXd acquisition_scores(const CandidateGrid& grid, const Eigen::Ref<const Eigen::VectorXd>& mean,
                                   const Eigen::Ref<const Eigen::VectorXd>& std_dev, double threshold,
                                   const AcquisitionOptions& options) {
  check_size(grid, mean.size(), "mean");
  check_size(grid, std_dev.size(), "std");
  const int radius = static_cast<int>(std::lround(options.peak_window_mm / grid.step_mm));
  const Eigen::VectorXd local_max = window_max(grid, mean, radius);
  const Eigen::ArrayXd level = options.straddle_z * std_dev.array() - (mean.array() - threshold).abs();
  const Eigen::ArrayXd peak =
      (mean.array() > threshold)
          .select(mean.array() + options.peak_kappa * std_dev.array() - local_max.array(),
                  -std::numeric_limits<double>::infinity());
  return level.max(peak).matrix();
}

std::optional<Eigen::Index> select_candidate(const CandidateGrid& grid,
                                             const Eigen::Ref<const Eigen::VectorXd>& scores,
                                             const Eigen::Ref<const Eigen::VectorXd>& std_dev,
                                             const std::vector<bool>& probed,
                                             std::optional<Eigen::Index> current,
                                             const AcquisitionOptions& options) {
  check_size(grid, scores.size(), "scores");
  check_size(grid, std_dev.size(), "std");
  check_size(grid, static_cast<Eigen::Index>(probed.size()), "probed mask");
  const double diagonal_mm = std::hypot(grid.nx - 1, grid.ny - 1) * grid.step_mm;
  const double per_mm = diagonal_mm > 0.0 ? options.travel_penalty * std_dev.maxCoeff() / diagonal_mm : 0.0;
  std::optional<Eigen::Index> best;
  double best_value = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < grid.size(); ++i) {
    if (probed[static_cast<std::size_t>(i)]) {
      continue;
    }
    double value = scores(i);
    if (current) {
      const double dx_mm = (grid.ix(i) - grid.ix(*current)) * grid.step_mm;
      const double dy_mm = (grid.iy(i) - grid.iy(*current)) * grid.step_mm;
      // Grid distances are small and never overflow, so the plain root serves; std::hypot's
      // overflow guard costs about as much as the rest of this loop.
      value -= per_mm * std::sqrt(dx_mm * dx_mm + dy_mm * dy_mm);
    }
    if (!best || value > best_value) {
      best = i;
      best_value = value;
    }
  }
  return best;
}

}  // namespace palp::adaptive
