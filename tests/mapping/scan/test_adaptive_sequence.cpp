// AdaptiveSequence: the ProbeSequence contract of the adaptive strategy (budget, flagged points,
// tare rows) and deterministic resume (replaying a prefix continues exactly as the full run).

#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "palp/mapping/scan/adaptive_config.hpp"
#include "palp/mapping/scan/plan/adaptive_sequence.hpp"

namespace palp::scan {
namespace {

const adaptive::CandidateGrid kGrid{31, 11, 1.0};

// A bump on a background with deterministic pseudo-noise (the same value every time a point is
// asked for, as a stored sample would be).
double field(const field::GridIndex& p) {
  const double dx = p.ix - 20.0, dy = p.iy - 5.0;
  const double noise = 0.01 * std::sin(12.9898 * p.ix + 78.233 * p.iy);
  return 0.15 + 0.5 * std::exp(-(dx * dx + dy * dy) / (2.0 * 1.5 * 1.5)) + noise;
}

adaptive::AdaptivePlannerOptions options() {
  adaptive::AdaptivePlannerOptions o = default_adaptive_options();
  o.budget_fraction = 0.3;
  o.refit_every = 10;
  return o;
}

// Runs a sequence to its end, feeding `value(point)`; returns the points in probe order.
template <class Value>
std::vector<field::GridIndex> run_to_end(AdaptiveSequence& s, Value value) {
  std::vector<field::GridIndex> order;
  for (int guard = 0; guard < static_cast<int>(kGrid.size()); ++guard) {
    const auto p = s.next();
    if (!p) break;
    order.push_back(*p);
    s.observe(*p, value(*p));
  }
  return order;
}

TEST(AdaptiveSequence, ProbesItsBudgetOfDistinctPoints) {
  AdaptiveSequence s(kGrid, options());
  EXPECT_STREQ(s.strategy_name(), "adaptive");
  EXPECT_EQ(s.planned_points(), static_cast<int>(std::floor(0.3 * 31 * 11)));
  const std::vector<field::GridIndex> order = run_to_end(s, field);
  EXPECT_EQ(static_cast<int>(order.size()), s.planned_points());
  EXPECT_EQ(std::set<field::GridIndex>(order.begin(), order.end()).size(), order.size());
  EXPECT_EQ(s.planner().stop_reason(), adaptive::AdaptiveStopReason::budget);
  EXPECT_FALSE(s.next().has_value());
}

TEST(AdaptiveSequence, NextIsStableUntilObserved) {
  AdaptiveSequence s(kGrid, options());
  for (int i = 0; i < 60; ++i) {  // through the seeds into the model-driven part
    const auto a = s.next();
    ASSERT_TRUE(a.has_value());
    EXPECT_EQ(*s.next(), *a);
    s.observe(*a, field(*a));
  }
}

TEST(AdaptiveSequence, FlaggedPointIsSkippedNotModelled) {
  AdaptiveSequence s(kGrid, options());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Flag a seed and, later, a model-chosen point.
  const field::GridIndex first = *s.next();
  s.observe(first, nan);
  EXPECT_EQ(s.planner().probes(), 1);
  EXPECT_EQ(s.planner().model().size(), 0);
  EXPECT_TRUE(s.planner().probed(first));
  std::optional<field::GridIndex> flagged_later;
  std::vector<field::GridIndex> order{first};
  for (int guard = 0; guard < 400; ++guard) {
    const auto p = s.next();
    if (!p) break;
    order.push_back(*p);
    if (!flagged_later && s.planner().probes() > s.planner().seed_count() + 5) {
      flagged_later = *p;
      s.observe(*p, nan);
    } else {
      s.observe(*p, field(*p));
    }
  }
  ASSERT_TRUE(flagged_later.has_value());
  EXPECT_EQ(static_cast<int>(order.size()), s.planned_points());  // skipped points count against the budget
  EXPECT_EQ(std::set<field::GridIndex>(order.begin(), order.end()).size(),
            order.size());                                        // never chosen again
  EXPECT_EQ(s.planner().model().size(), s.planned_points() - 2);  // the two flagged ones are not modelled
  EXPECT_THROW(s.observe(first, 0.2), std::invalid_argument);     // already probed
  EXPECT_THROW(s.observe({31, 0}, 0.2), std::invalid_argument);   // outside the grid
}

TEST(AdaptiveSequence, StartsARowEveryNxProbes) {
  AdaptiveSequence s(kGrid, options());
  for (int i = 0; i < 3 * kGrid.nx + 2; ++i) {
    const field::GridIndex p = *s.next();
    EXPECT_EQ(s.starts_row(p), i % kGrid.nx == 0) << "probe " << i;
    s.observe(p, field(p));
  }
}

// What a resumed scan does: a fresh sequence gets the stored samples in probe order (some
// flagged), then carries on; the whole order must equal the uninterrupted one.
TEST(AdaptiveSequence, ReplayingAPrefixContinuesIdentically) {
  const auto value = [](const field::GridIndex& p) {
    return (p.ix * 7 + p.iy * 3) % 41 == 0 ? std::numeric_limits<double>::quiet_NaN() : field(p);
  };
  AdaptiveSequence full(kGrid, options());
  const std::vector<field::GridIndex> order = run_to_end(full, value);
  ASSERT_GT(order.size(), 40u);
  const int seeds = full.planner().seed_count();
  for (const int k : {1, seeds - 1, seeds, seeds + 1, seeds + 13, static_cast<int>(order.size()) - 1}) {
    AdaptiveSequence resumed(kGrid, options());
    for (int i = 0; i < k; ++i)
      resumed.observe(order[static_cast<std::size_t>(i)], value(order[static_cast<std::size_t>(i)]));
    std::vector<field::GridIndex> rest = run_to_end(resumed, value);
    std::vector<field::GridIndex> whole(order.begin(), order.begin() + k);
    whole.insert(whole.end(), rest.begin(), rest.end());
    EXPECT_EQ(whole, order) << "resumed after " << k << " probes";
    EXPECT_LT((resumed.planner().posterior_mean_n_per_mm() - full.planner().posterior_mean_n_per_mm())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-9);
  }
}

TEST(AdaptiveSequence, CandidateGridFollowsTheRegion) {
  RegionConfig region;
  region.size_mm = {30.0, 10.0};
  region.step_mm = 0.5;
  const adaptive::CandidateGrid g = candidate_grid(region);
  EXPECT_EQ(g.nx, 61);
  EXPECT_EQ(g.ny, 21);
  EXPECT_DOUBLE_EQ(g.step_mm, 0.5);
}

}  // namespace
}  // namespace palp::scan
