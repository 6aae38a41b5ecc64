// The acquisition picks the expected candidate on synthetic posteriors.

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "eigen_testing.hpp"
#include "palp/mapping/adaptive/acquisition.hpp"

namespace palp::adaptive {
namespace {

Eigen::VectorXd field(const CandidateGrid& g, const auto& f) {
  Eigen::VectorXd v(g.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    v(i) = f(g.ix(i), g.iy(i));
  }
  return v;
}

TEST(Acquisition, LevelSetTermPicksTheThresholdCrossingNearestTheStage) {
  const CandidateGrid g{41, 15, 1.0};
  // A ramp in x: the level 0.5 is crossed exactly at ix = 20, on every row.
  const Eigen::VectorXd mean = field(g, [](int ix, int) { return ix / 40.0; });
  const Eigen::VectorXd std_dev = Eigen::VectorXd::Constant(g.size(), 0.1);
  AcquisitionOptions options;
  options.peak_kappa = 0.0;
  const Eigen::VectorXd scores = acquisition_scores(g, mean, std_dev, 0.5, options);
  EXPECT_NEAR(scores(g.index(20, 3)), 1.96 * 0.1, 1e-12);
  const std::vector<bool> probed(static_cast<std::size_t>(g.size()), false);
  const auto best = select_candidate(g, scores, std_dev, probed, g.index(5, 7), options);
  ASSERT_TRUE(best);
  EXPECT_EQ(g.ix(*best), 20);
  EXPECT_EQ(g.iy(*best), 7);  // every row ties on the score: the travel penalty decides
}

TEST(Acquisition, PeakTermRefinesTheLowerInclusionTooNotOnlyTheGlobalMaximum) {
  const CandidateGrid g{41, 21, 1.0};
  const auto bump = [](int ix, int iy, double cx, double cy, double a) {
    return a * std::exp(-((ix - cx) * (ix - cx) + (iy - cy) * (iy - cy)) / (2.0 * 3.0 * 3.0));
  };
  const Eigen::VectorXd mean =
      field(g, [&](int ix, int iy) { return bump(ix, iy, 10, 10, 1.0) + bump(ix, iy, 30, 10, 0.6); });
  // Well known everywhere, except around the two tops, the higher one known better.
  const Eigen::VectorXd std_dev = field(g, [](int ix, int iy) {
    if (std::abs(iy - 10) <= 1 && std::abs(ix - 10) <= 1) return 0.05;
    if (std::abs(iy - 10) <= 1 && std::abs(ix - 30) <= 1) return 0.1;
    return 0.01;
  });
  const AcquisitionOptions options;
  const Eigen::VectorXd scores = acquisition_scores(g, mean, std_dev, 0.3, options);
  const std::vector<bool> probed(static_cast<std::size_t>(g.size()), false);
  const auto best = select_candidate(g, scores, std_dev, probed, std::nullopt, options);
  ASSERT_TRUE(best);
  EXPECT_EQ(g.ix(*best), 30);
  EXPECT_EQ(g.iy(*best), 10);
  // A plain global UCB would have gone to the higher top instead.
  const Eigen::Index ucb = [&] {
    Eigen::Index i = 0;
    (mean + 1.96 * std_dev).maxCoeff(&i);
    return i;
  }();
  EXPECT_EQ(g.ix(ucb), 10);
}

TEST(Acquisition, NeverRepicksAProbedPoint) {
  const CandidateGrid g{5, 4, 1.0};
  const Eigen::VectorXd scores = Eigen::VectorXd::LinSpaced(g.size(), 0.0, 1.0);
  const Eigen::VectorXd std_dev = Eigen::VectorXd::Ones(g.size());
  std::vector<bool> probed(static_cast<std::size_t>(g.size()), false);
  const AcquisitionOptions options;
  for (Eigen::Index expected = g.size() - 1; expected >= 0; --expected) {
    const auto best = select_candidate(g, scores, std_dev, probed, std::nullopt, options);
    ASSERT_TRUE(best);
    EXPECT_EQ(*best, expected);
    probed[static_cast<std::size_t>(*best)] = true;
  }
  EXPECT_FALSE(select_candidate(g, scores, std_dev, probed, std::nullopt, options));
}

TEST(Acquisition, TravelBreaksTies) {
  const CandidateGrid g{11, 11, 1.0};
  Eigen::VectorXd scores = Eigen::VectorXd::Constant(g.size(), -1.0);
  scores(g.index(0, 0)) = 1.0;
  scores(g.index(10, 10)) = 1.0;
  const Eigen::VectorXd std_dev = Eigen::VectorXd::Ones(g.size());
  const std::vector<bool> probed(static_cast<std::size_t>(g.size()), false);
  const AcquisitionOptions options;
  EXPECT_EQ(*select_candidate(g, scores, std_dev, probed, g.index(9, 8), options), g.index(10, 10));
  EXPECT_EQ(*select_candidate(g, scores, std_dev, probed, g.index(1, 3), options), g.index(0, 0));
}

TEST(Acquisition, WindowMaxMatchesBruteForce) {
  const CandidateGrid g{9, 7, 1.0};
  const Eigen::VectorXd v =
      field(g, [](int ix, int iy) { return std::sin(1.7 * ix) * std::cos(0.9 * iy + ix); });
  const int r = 2;
  const Eigen::VectorXd fast = window_max(g, v, r);
  Eigen::VectorXd brute(g.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    double m = -std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < g.size(); ++j) {
      if (std::abs(g.ix(i) - g.ix(j)) <= r && std::abs(g.iy(i) - g.iy(j)) <= r) {
        m = std::max(m, v(j));
      }
    }
    brute(i) = m;
  }
  EXPECT_MATRIX_NEAR(fast, brute, 0.0);
}

TEST(Acquisition, RobustThresholdIgnoresTheInclusions) {
  Eigen::VectorXd y(9);
  y << 1.0, 1.1, 0.9, 1.0, 1.0, 1.05, 0.95, 10.0, 12.0;
  AcquisitionOptions options;
  options.threshold_mad_multiple = 4.0;
  options.threshold_range_fraction = 0.1;
  const LevelThreshold t = robust_level_threshold(y, options);
  EXPECT_DOUBLE_EQ(t.background, 1.0);
  // MAD = 0.05 -> 4 * 1.4826 * 0.05 = 0.2965 < 0.1 * (12 - 1) = 1.1
  EXPECT_NEAR(t.threshold, 2.1, 1e-12);
  EXPECT_THROW((void)robust_level_threshold(Eigen::VectorXd(), options), std::invalid_argument);
  EXPECT_THROW((void)acquisition_scores(CandidateGrid{4, 3, 1.0}, y, y, 0.0, options), std::invalid_argument);
}

}  // namespace
}  // namespace palp::adaptive
