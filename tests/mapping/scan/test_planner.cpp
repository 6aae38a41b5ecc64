// The raster planner: point counts, serpentine order, bounding box and duration estimate.

#include <cmath>
#include <set>
#include <utility>

#include <gtest/gtest.h>

#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {
namespace {

ScanConfig small_config(const std::string& extra = "") {
  return parse_scan_config(R"(
[region]
origin_mm = [10, 5]
size_mm = [4, 2]
safe_z_mm = 20
)" + extra);
}

TEST(Planner, PaperPhantomHas81By26Points) {
  const ScanPlan plan = plan_scan(load_scan_config(std::string(PALP_FIXTURES_DIR) + "/paper_phantom.toml"));
  EXPECT_EQ(plan.nx, 81);
  EXPECT_EQ(plan.ny, 26);
  EXPECT_EQ(plan.points.size(), 81u * 26u);
  EXPECT_DOUBLE_EQ(plan.bounds.x_min_mm, 10.0);
  EXPECT_DOUBLE_EQ(plan.bounds.x_max_mm, 90.0);
  EXPECT_DOUBLE_EQ(plan.bounds.y_min_mm, 10.0);
  EXPECT_DOUBLE_EQ(plan.bounds.y_max_mm, 35.0);
  // Serpentine: every move is exactly one step.
  EXPECT_DOUBLE_EQ(plan.lateral_travel_mm, static_cast<double>(plan.points.size() - 1));
  EXPECT_EQ(plan.tares, 26);  // every_row
}

TEST(Planner, SerpentineOrderVisitsEveryPointOnceWithUnitSteps) {
  const auto points = serpentine_grid(small_config().region);
  ASSERT_EQ(points.size(), 15u);  // 5 x 3
  const std::vector<std::pair<int, int>> expected = {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0},
                                                     {4, 1}, {3, 1}, {2, 1}, {1, 1}, {0, 1},
                                                     {0, 2}, {1, 2}, {2, 2}, {3, 2}, {4, 2}};
  std::set<std::pair<int, int>> seen;
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(points[i].ix, expected[i].first) << i;
    EXPECT_EQ(points[i].iy, expected[i].second) << i;
    EXPECT_DOUBLE_EQ(points[i].x_mm, 10.0 + points[i].ix);
    EXPECT_DOUBLE_EQ(points[i].y_mm, 5.0 + points[i].iy);
    seen.insert({points[i].ix, points[i].iy});
    if (i > 0) {
      const double d = std::hypot(points[i].x_mm - points[i - 1].x_mm, points[i].y_mm - points[i - 1].y_mm);
      EXPECT_DOUBLE_EQ(d, 1.0) << i;
    }
  }
  EXPECT_EQ(seen.size(), points.size());
}

TEST(Planner, StepScalesGridAndCoordinates) {
  const ScanConfig c = parse_scan_config(R"(
[region]
origin_mm = [10, 5]
size_mm = [4, 2]
step_mm = 0.5
safe_z_mm = 20
)");
  const ScanPlan plan = plan_scan(c);
  EXPECT_EQ(plan.nx, 9);
  EXPECT_EQ(plan.ny, 5);
  EXPECT_DOUBLE_EQ(plan.points.back().x_mm, 14.0);  // odd number of rows ends at +x
  EXPECT_DOUBLE_EQ(plan.points.back().y_mm, 7.0);
}

TEST(Planner, TrapezoidalMoveMatchesClosedForms) {
  // Triangular: 1 mm at 10 mm/s^2 never reaches 50 mm/s: t = 2 sqrt(d / a).
  EXPECT_NEAR(trapezoidal_move_s(1.0, 3000.0, 10.0), 2.0 * std::sqrt(0.1), 1e-12);
  // Trapezoidal: 100 mm at 10 mm/s (600 mm/min), a = 100: ramps 1 mm, t = 2 v/a + (d - v^2/a)/v.
  EXPECT_NEAR(trapezoidal_move_s(100.0, 600.0, 100.0), 0.2 + 99.0 / 10.0, 1e-12);
  // At the boundary both forms agree.
  EXPECT_NEAR(trapezoidal_move_s(1.0, 600.0, 100.0), 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(trapezoidal_move_s(0.0, 600.0, 100.0), 0.0);
  EXPECT_DOUBLE_EQ(trapezoidal_move_s(-5.0, 600.0, 100.0), trapezoidal_move_s(5.0, 600.0, 100.0));
  EXPECT_THROW(trapezoidal_move_s(1.0, 0.0, 100.0), std::invalid_argument);
  // Longer moves take longer; the average speed never exceeds the max rate.
  double previous = 0.0;
  for (double d = 0.5; d < 200.0; d *= 2.0) {
    const double t = trapezoidal_move_s(d, 600.0, 50.0);
    EXPECT_GT(t, previous);
    EXPECT_GE(t, d / 10.0);
    previous = t;
  }
}

TEST(Planner, StageMoveIsLimitedByTheSlowestAxis) {
  StageLimits s;
  s.max_rate_mm_per_min = {600.0, 600.0, 60.0};
  s.acceleration_mm_per_s2 = {100.0, 100.0, 100.0};
  const double xy = stage_move_s({0, 0, 0}, {10, 10, 0}, s, 1e9);
  EXPECT_NEAR(xy, trapezoidal_move_s(10.0, 600.0, 100.0), 1e-12);
  const double z = stage_move_s({0, 0, 0}, {1, 0, 1}, s, 1e9);
  EXPECT_NEAR(z, trapezoidal_move_s(1.0, 60.0, 100.0), 1e-12);
  // The feed caps every axis.
  EXPECT_NEAR(stage_move_s({0, 0, 0}, {10, 0, 0}, s, 60.0), trapezoidal_move_s(10.0, 60.0, 100.0), 1e-12);
}

TEST(Planner, DurationIsTheSumOfItsPartsAndGrowsWithTheProbeCycle) {
  const ScanPlan base = plan_scan(small_config());
  const DurationEstimate& d = base.duration;
  EXPECT_GT(d.lateral_s, 0.0);
  EXPECT_GT(d.search_s, 0.0);
  EXPECT_GT(d.indent_s, 0.0);
  EXPECT_GT(d.retract_s, 0.0);
  EXPECT_GT(d.tare_s, 0.0);
  EXPECT_NEAR(d.total_s, d.lateral_s + d.search_s + d.indent_s + d.retract_s + d.tare_s, 1e-9);
  EXPECT_NEAR(d.per_point_s * 15.0, d.total_s, 1e-9);
  // Settling alone adds exactly points * settle_s.
  const ScanPlan slower = plan_scan(small_config("[probe]\nsettle_s = 1.2\n"));
  EXPECT_NEAR(slower.duration.total_s - d.total_s, 15.0 * (1.2 - 0.2), 1e-9);
  // More readings cost readings / rate each.
  const ScanConfig c = small_config();
  const ScanPlan more = plan_scan(small_config("[probe]\nreadings = 18\n"));
  EXPECT_NEAR(more.duration.total_s - d.total_s, 15.0 * 10.0 / c.loadcells.rate_hz, 1e-9);
}

TEST(Planner, TarePolicyChangesTheTareCount) {
  EXPECT_EQ(tare_count(TarePolicy::kEveryPoint, 5, 3), 15);
  EXPECT_EQ(tare_count(TarePolicy::kEveryRow, 5, 3), 3);
  EXPECT_EQ(tare_count(TarePolicy::kOnce, 5, 3), 1);
  EXPECT_EQ(tare_count(TarePolicy::kNever, 5, 3), 0);
  const ScanPlan never = plan_scan(small_config("[tare]\npolicy = \"never\"\n"));
  EXPECT_DOUBLE_EQ(never.duration.tare_s, 0.0);
  const ScanPlan every = plan_scan(small_config("[tare]\npolicy = \"every_point\"\nreadings = 8\n"));
  const ScanConfig c = small_config();
  EXPECT_NEAR(every.duration.tare_s, 15.0 * 8.0 / c.loadcells.rate_hz, 1e-12);
}

TEST(Planner, PaperPhantomEstimateIsPlausible) {
  const ScanConfig c = load_scan_config(std::string(PALP_FIXTURES_DIR) + "/paper_phantom.toml");
  const ScanPlan plan = plan_scan(c);
  // A lower bound no estimate may beat: settling plus averaging at every point.
  const double floor_s = plan.points.size() * (c.probe.settle_s + c.probe.readings / c.loadcells.rate_hz);
  EXPECT_GT(plan.duration.total_s, floor_s);
  // And a sane upper bound: under 10 s per point with the fixture's settings.
  EXPECT_LT(plan.duration.per_point_s, 10.0);
}

}  // namespace
}  // namespace palp::scan
