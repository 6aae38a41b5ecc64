#pragma once
// Where to probe next: an acquisition score on the 1 mm candidate grid from the GP posterior,
// aimed at what a stiffness map needs, the inclusions' boundaries and their peaks.
//
//   level set (straddle, Bryan et al., NIPS 2005):  a_level = z sigma - |mu - threshold|
//     high where the field is uncertain *and* could be on either side of the inclusion
//     threshold, i.e. along the unknown boundaries and in unexplored gaps;
//   peak (a local upper confidence bound):          a_peak = mu + kappa sigma - max_window(mu)
//     for points above the threshold: high where a point could still beat the highest mean
//     of its neighbourhood, so that every inclusion's top is refined, not only the global one.
//   score = max(a_level, a_peak), minus a small stage-travel penalty when picking.
//
// The grid is flat with x fastest: index = ix + nx * iy (the layout of an nx x ny column-major
// Eigen matrix and of ScalarField::values). Values are in the GP's units (N/mm for stiffness).

#include <optional>
#include <vector>

#include <Eigen/Core>

namespace palp::adaptive {

struct CandidateGrid {
  int nx = 0;
  int ny = 0;
  double step_mm = 1.0;

  [[nodiscard]] Eigen::Index size() const { return static_cast<Eigen::Index>(nx) * ny; }
  [[nodiscard]] Eigen::Index index(int ix, int iy) const { return static_cast<Eigen::Index>(iy) * nx + ix; }
  [[nodiscard]] int ix(Eigen::Index i) const { return static_cast<int>(i % nx); }
  [[nodiscard]] int iy(Eigen::Index i) const { return static_cast<int>(i / nx); }
  // Throws std::invalid_argument unless nx, ny >= 1 and step_mm is finite and > 0.
  void validate() const;
};

struct AcquisitionOptions {
  double straddle_z = 1.96;
  double peak_kappa = 1.96;
  double peak_window_mm = 3.0;  // half-width of the square neighbourhood of the local maximum
  // threshold = median + max(mad_multiple * 1.4826 MAD, range_fraction * (max - median))
  double threshold_mad_multiple = 4.0;
  double threshold_range_fraction = 0.1;
  // Penalty for travel: this fraction of the largest posterior std per grid diagonal travelled.
  double travel_penalty = 0.05;
};

struct LevelThreshold {
  double background = 0.0;  // median of the observations
  double threshold = 0.0;   // background plus a robust margin
};

// Throws std::invalid_argument for an empty vector.
[[nodiscard]] LevelThreshold robust_level_threshold(const Eigen::Ref<const Eigen::VectorXd>& observations,
                                                    const AcquisitionOptions& options);

// Max of values over the square window of half-width radius_cells around each point (clipped
// at the grid's edges), separably: O(size * radius).
[[nodiscard]] Eigen::VectorXd window_max(const CandidateGrid& grid,
                                         const Eigen::Ref<const Eigen::VectorXd>& values, int radius_cells);

// The score of every candidate (no travel penalty, no mask). Throws std::invalid_argument if
// mean or std do not have grid.size() entries.
[[nodiscard]] Eigen::VectorXd acquisition_scores(const CandidateGrid& grid,
                                                 const Eigen::Ref<const Eigen::VectorXd>& mean,
                                                 const Eigen::Ref<const Eigen::VectorXd>& std_dev,
                                                 double threshold, const AcquisitionOptions& options);

// The best candidate that is not probed: highest score minus the travel penalty from the
// current position (if known). std::nullopt when every candidate is probed.
[[nodiscard]] std::optional<Eigen::Index> select_candidate(const CandidateGrid& grid,
                                                           const Eigen::Ref<const Eigen::VectorXd>& scores,
                                                           const Eigen::Ref<const Eigen::VectorXd>& std_dev,
                                                           const std::vector<bool>& probed,
                                                           std::optional<Eigen::Index> current,
                                                           const AcquisitionOptions& options);

}  // namespace palp::adaptive
