// The adaptive planner's contract: seeds first, budget, stopping, skipping, determinism.

#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "palp/mapping/adaptive/adaptive_planner.hpp"

namespace palp::adaptive {
namespace {

const CandidateGrid kGrid{31, 16, 1.0};

double field(field::GridIndex p) {
  const double dx = p.ix - 12.3;
  const double dy = p.iy - 7.6;
  return 0.3 + 0.8 * std::exp(-(dx * dx + dy * dy) / (2.0 * 2.5 * 2.5)) +
         0.01 * std::sin(7.0 * p.ix + 3.0 * p.iy);
}

std::vector<field::GridIndex> run(AdaptivePlanner& planner, int max_steps) {
  std::vector<field::GridIndex> chosen;
  for (int i = 0; i < max_steps; ++i) {
    const auto next = planner.next();
    if (!next) break;
    chosen.push_back(*next);
    planner.observe(*next, field(*next));
  }
  return chosen;
}

TEST(AdaptivePlannerApi, SeedsComeFirstAndCoverTheEdges) {
  AdaptivePlannerOptions options;
  options.seed_spacing_mm = 5.0;
  AdaptivePlanner planner(kGrid, options);
  // x: 0, 5, ..., 30 (7); y: 0, 5, 10, 15 (4): the edges are on the lattice.
  ASSERT_EQ(planner.seed_count(), 28);
  const std::vector<field::GridIndex> first = run(planner, 28);
  std::set<std::pair<int, int>> seeds;
  for (const field::GridIndex& p : first) {
    EXPECT_EQ(p.ix % 5, 0);
    EXPECT_EQ(p.iy % 5, 0);
    seeds.insert({p.ix, p.iy});
  }
  EXPECT_EQ(seeds.size(), 28u);
  EXPECT_TRUE(seeds.count({30, 15}) && seeds.count({0, 15}) && seeds.count({30, 0}));
  // Serpentine: the second row starts where the first ended.
  EXPECT_EQ(first[6].ix, 30);
  EXPECT_EQ(first[7].ix, 30);
  EXPECT_EQ(first[7].iy, 5);
}

TEST(AdaptivePlannerApi, FarEdgeIsSeededWhenOffTheLattice) {
  AdaptivePlannerOptions options;
  options.seed_spacing_mm = 6.0;
  AdaptivePlanner planner(CandidateGrid{23, 9, 1.0}, options);
  // x: 0, 6, 12, 18, 22; y: 0, 6, 8.
  EXPECT_EQ(planner.seed_count(), 15);
}

TEST(AdaptivePlannerApi, NextIsStableUntilObservedAndNeverRepeats) {
  AdaptivePlanner planner(kGrid, {});
  std::set<std::pair<int, int>> seen;
  for (int i = 0; i < 60; ++i) {
    const auto a = planner.next();
    const auto b = planner.next();
    ASSERT_TRUE(a && b);
    EXPECT_EQ(*a, *b);
    EXPECT_TRUE(seen.insert({a->ix, a->iy}).second) << "re-picked (" << a->ix << ", " << a->iy << ")";
    planner.observe(*a, field(*a));
    EXPECT_TRUE(planner.probed(*a));
  }
  EXPECT_EQ(planner.probes(), 60);
  EXPECT_EQ(planner.order().size(), 60u);
}

TEST(AdaptivePlannerApi, StopsAtTheBudget) {
  AdaptivePlannerOptions options;
  options.budget_fraction = 0.2;
  AdaptivePlanner planner(kGrid, options);
  EXPECT_EQ(planner.budget(), static_cast<int>(0.2 * 31 * 16));
  const std::vector<field::GridIndex> chosen = run(planner, 1000);
  EXPECT_EQ(static_cast<int>(chosen.size()), planner.budget());
  EXPECT_FALSE(planner.next());
  EXPECT_EQ(planner.stop_reason(), AdaptiveStopReason::budget);
}

TEST(AdaptivePlannerApi, StopsWhenTheUncertaintyIsLowEverywhere) {
  AdaptivePlannerOptions options;
  options.stop_max_std_n_per_mm = 1e3;  // met as soon as there is a model
  AdaptivePlanner planner(kGrid, options);
  const std::vector<field::GridIndex> chosen = run(planner, 1000);
  EXPECT_EQ(static_cast<int>(chosen.size()), planner.seed_count());
  EXPECT_EQ(planner.stop_reason(), AdaptiveStopReason::uncertainty);
}

TEST(AdaptivePlannerApi, SkippedPointsAreNotPickedAgain) {
  AdaptivePlanner planner(kGrid, {});
  const field::GridIndex first = *planner.next();
  planner.skip(first);
  EXPECT_TRUE(planner.probed(first));
  const field::GridIndex second = *planner.next();
  EXPECT_NE(second, first);
  planner.observe(second, field(second));
  EXPECT_EQ(planner.probes(), 2);
  EXPECT_EQ(planner.model().size(), 0);  // still seeding: the model is built after the seeds
}

TEST(AdaptivePlannerApi, ReplayingObservationsReproducesTheChoices) {
  AdaptivePlanner original(kGrid, {});
  const std::vector<field::GridIndex> full = run(original, 90);
  // Resume after 55 probes: replay them, then continue.
  AdaptivePlanner resumed(kGrid, {});
  for (int i = 0; i < 55; ++i) {
    resumed.observe(full[static_cast<std::size_t>(i)], field(full[static_cast<std::size_t>(i)]));
  }
  const std::vector<field::GridIndex> rest = run(resumed, 35);
  ASSERT_EQ(rest.size(), 35u);
  for (std::size_t i = 0; i < rest.size(); ++i) {
    EXPECT_EQ(rest[i], full[55 + i]) << "step " << 55 + i;
  }
}

TEST(AdaptivePlannerApi, LookingAtTheMapsWhileSeedingDoesNotChangeTheChoices) {
  AdaptivePlanner quiet(kGrid, {});
  const std::vector<field::GridIndex> expected = run(quiet, 50);
  AdaptivePlanner watched(kGrid, {});
  std::vector<field::GridIndex> chosen = run(watched, 10);
  EXPECT_EQ(watched.posterior_mean_n_per_mm().rows(), 31);
  EXPECT_GT(watched.posterior_std_n_per_mm().maxCoeff(), 0.0);
  const std::vector<field::GridIndex> rest = run(watched, 40);
  chosen.insert(chosen.end(), rest.begin(), rest.end());
  EXPECT_EQ(chosen, expected);
}

TEST(AdaptivePlannerApi, PosteriorMapsCoverTheGridAndHonourTheData) {
  AdaptivePlanner planner(kGrid, {});
  const std::vector<field::GridIndex> chosen = run(planner, 80);
  const Eigen::MatrixXd mean = planner.posterior_mean_n_per_mm();
  const Eigen::MatrixXd std_dev = planner.posterior_std_n_per_mm();
  ASSERT_EQ(mean.rows(), 31);
  ASSERT_EQ(mean.cols(), 16);
  ASSERT_EQ(std_dev.rows(), 31);
  ASSERT_EQ(std_dev.cols(), 16);
  EXPECT_GE(std_dev.minCoeff(), 0.0);
  for (const field::GridIndex& p : chosen) {
    EXPECT_NEAR(mean(p.ix, p.iy), field(p), 0.05);
  }
  // The bump near (12.3, 7.6) is the map's maximum.
  Eigen::Index ix = 0;
  Eigen::Index iy = 0;
  mean.maxCoeff(&ix, &iy);
  EXPECT_EQ(ix, 12);
  EXPECT_EQ(iy, 8);
}

TEST(AdaptivePlannerApi, BadArgumentsThrow) {
  AdaptivePlannerOptions bad;
  bad.budget_fraction = 0.0;
  EXPECT_THROW(AdaptivePlanner(kGrid, bad), std::invalid_argument);
  bad = {};
  bad.seed_spacing_mm = 0.5;
  EXPECT_THROW(AdaptivePlanner(kGrid, bad), std::invalid_argument);
  EXPECT_THROW(AdaptivePlanner(CandidateGrid{0, 3, 1.0}, {}), std::invalid_argument);
  AdaptivePlanner planner(kGrid, {});
  EXPECT_THROW(planner.observe({31, 0}, 1.0), std::invalid_argument);
  EXPECT_THROW(planner.observe({0, 0}, std::nan("")), std::invalid_argument);
  planner.observe({0, 0}, 1.0);
  EXPECT_THROW(planner.observe({0, 0}, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace palp::adaptive
