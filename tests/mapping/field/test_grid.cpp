#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "palp/mapping/field/stiffness_grid.hpp"

namespace palp::field {
namespace {

std::vector<GridRecord> all_records(const FieldGeometry& g, double (*f)(double, double)) {
  std::vector<GridRecord> r;
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) r.push_back({ix, iy, f(g.x_mm(ix), g.y_mm(iy)), false});
  }
  return r;
}

double plane(double x, double y) { return 0.3 + 0.01 * x - 0.02 * y; }

TEST(StiffnessGrid, KeepsMeasuredValuesAndStates) {
  const FieldGeometry g{5, 4, 10.0, -2.0, 1.0};
  auto records = all_records(g, plane);
  records.erase(records.begin() + 7);  // (2, 1) never measured
  records[3].flagged = true;           // (3, 0) flagged
  const StiffnessGrid grid = StiffnessGrid::from_records(g, records);
  EXPECT_EQ(grid.measured_count(), 18);
  EXPECT_EQ(grid.masked_count(), 2);
  EXPECT_EQ(grid.state(2, 1), PointState::missing);
  EXPECT_EQ(grid.state(3, 0), PointState::flagged);
  EXPECT_EQ(grid.state(0, 0), PointState::measured);
  EXPECT_DOUBLE_EQ(grid.filled().at(4, 3), plane(14.0, 1.0));
  const auto masked = grid.masked_points();
  ASSERT_EQ(masked.size(), 2u);
  EXPECT_EQ(masked[0].ix, 3);
  EXPECT_EQ(masked[0].iy, 0);
  EXPECT_EQ(masked[1].state, PointState::missing);
}

TEST(StiffnessGrid, HarmonicFillIsExactForAPlaneAroundAnInteriorHole) {
  const FieldGeometry g{12, 9, 0.0, 0.0, 1.0};
  std::vector<GridRecord> records;
  for (const auto& r : all_records(g, plane)) {
    const bool hole = r.ix >= 3 && r.ix <= 7 && r.iy >= 2 && r.iy <= 5;
    if (!hole) records.push_back(r);
  }
  const StiffnessGrid grid = StiffnessGrid::from_records(g, records);
  EXPECT_EQ(grid.masked_count(), 5 * 4);
  for (int iy = 2; iy <= 5; ++iy) {
    for (int ix = 3; ix <= 7; ++ix)
      EXPECT_NEAR(grid.filled().at(ix, iy), plane(ix, iy), 1e-12) << ix << "," << iy;
  }
}

TEST(StiffnessGrid, FillObeysTheMaximumPrincipleAtAFlaggedPeak) {
  // A flagged point at the top of a bump must not be filled with a value above its neighbours.
  const FieldGeometry g{7, 7, 0.0, 0.0, 1.0};
  auto records =
      all_records(g, [](double x, double y) { return 1.0 / (1.0 + (x - 3) * (x - 3) + (y - 3) * (y - 3)); });
  records[3 * 7 + 3].flagged = true;
  const StiffnessGrid grid = StiffnessGrid::from_records(g, records);
  const double fill = grid.filled().at(3, 3);
  EXPECT_DOUBLE_EQ(fill, 0.5);  // the mean of its four neighbours, all 1 / (1 + 1)
  EXPECT_TRUE(grid.masked(3, 3));
}

TEST(StiffnessGrid, EdgeHoleUsesZeroFluxAcrossTheBorder) {
  const FieldGeometry g{4, 3, 0.0, 0.0, 1.0};
  auto records = all_records(g, [](double x, double) { return x; });
  records.erase(records.begin());  // corner (0, 0): neighbours (1, 0) = 1 and (0, 1) = 0
  const StiffnessGrid grid = StiffnessGrid::from_records(g, records);
  EXPECT_NEAR(grid.filled().at(0, 0), 0.5, 1e-12);
}

TEST(StiffnessGrid, NonFiniteStiffnessIsFlagged) {
  const FieldGeometry g{3, 3, 0.0, 0.0, 1.0};
  auto records = all_records(g, plane);
  records[4].stiffness_n_per_mm = std::numeric_limits<double>::quiet_NaN();
  const StiffnessGrid grid = StiffnessGrid::from_records(g, records);
  EXPECT_EQ(grid.state(1, 1), PointState::flagged);
  EXPECT_TRUE(std::isfinite(grid.filled().at(1, 1)));
}

TEST(StiffnessGrid, RejectsBadInput) {
  const FieldGeometry g{3, 2, 0.0, 0.0, 1.0};
  const std::vector<GridRecord> outside = {{3, 0, 1.0, false}};
  EXPECT_THROW((void)StiffnessGrid::from_records(g, outside), std::invalid_argument);
  const std::vector<GridRecord> twice = {{1, 1, 1.0, false}, {1, 1, 2.0, false}};
  EXPECT_THROW((void)StiffnessGrid::from_records(g, twice), std::invalid_argument);
  const std::vector<GridRecord> only_flagged = {{1, 1, 1.0, true}};
  EXPECT_THROW((void)StiffnessGrid::from_records(g, only_flagged), std::invalid_argument);
  EXPECT_THROW((void)StiffnessGrid::from_records(FieldGeometry{0, 2, 0, 0, 1}, twice), std::invalid_argument);
  EXPECT_THROW((void)StiffnessGrid::from_records(FieldGeometry{3, 2, 0, 0, -1}, twice),
               std::invalid_argument);
}

}  // namespace
}  // namespace palp::field
