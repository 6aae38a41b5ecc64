// ReadingBins: sliding readings gathered onto the grid's points.

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "palp/mapping/field/reading_bins.hpp"

namespace palp::field {
namespace {

const FieldGeometry kGrid{5, 3, 10.0, 20.0, 1.0};  // x 10..14, y 20..22

TEST(ReadingBins, EachReadingGoesToThePointWhoseBinHoldsIt) {
  ReadingBins bins(kGrid, 0.5);
  EXPECT_TRUE(bins.add(11.2, 21.1, 4.0));   // point (1, 1): 0.2 mm from it
  EXPECT_TRUE(bins.add(10.8, 20.9, 6.0));   // point (1, 1) too
  EXPECT_FALSE(bins.add(11.4, 21.0, 9.0));  // between the bins of (1, 1) and (2, 1)
  EXPECT_TRUE(bins.add(14.25, 22.0, 1.0));  // the far corner's bin edge counts
  EXPECT_FALSE(bins.add(14.3, 22.0, 1.0));  // beyond the grid
  EXPECT_FALSE(bins.add(12.0, 22.6, 1.0));  // off the last row by more than half a step
  EXPECT_FALSE(bins.add(12.0, NAN, 1.0));
  EXPECT_FALSE(bins.add(12.0, 21.0, INFINITY));
  EXPECT_EQ(bins.count(1, 1), 2);
  EXPECT_DOUBLE_EQ(bins.mean(1, 1), 5.0);
  EXPECT_NEAR(bins.spread(1, 1), std::sqrt(2.0), 1e-12);
  EXPECT_EQ(bins.count(4, 2), 1);
  EXPECT_EQ(bins.spread(4, 2), 0.0);
  EXPECT_EQ(bins.count(2, 1), 0);
}

TEST(ReadingBins, LinesAlongYHaveTheirBinsAlongY) {
  ReadingBins bins(kGrid, 0.5, RowAxis::kY);
  EXPECT_TRUE(bins.add(11.45, 21.2, 1.0));  // within half a step across, a quarter mm along
  EXPECT_FALSE(bins.add(11.0, 21.4, 1.0));  // between two bins along y
  EXPECT_EQ(bins.count(1, 1), 1);
}

TEST(ReadingBins, SpreadKeepsItsPrecisionOverALargeOffset) {
  ReadingBins bins(kGrid, 1.0);
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(bins.add(12.0, 21.0, 1e9 + (i % 2 == 0 ? 0.1 : -0.1)));
  EXPECT_NEAR(bins.mean(2, 1), 1e9, 1e-6);
  EXPECT_NEAR(bins.spread(2, 1), 0.1, 1e-3);
}

TEST(ReadingBins, RecordsAreThePointsWithEnoughReadings) {
  ReadingBins bins(kGrid, 0.5);
  for (int i = 0; i < 3; ++i) bins.add(10.0, 20.0, 2.0);
  bins.add(13.0, 22.0, 7.0);
  const auto all = bins.records();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].ix, 0);
  EXPECT_EQ(all[0].iy, 0);
  EXPECT_DOUBLE_EQ(all[0].stiffness_n_per_mm, 2.0);
  EXPECT_EQ(all[1].ix, 3);
  EXPECT_EQ(all[1].iy, 2);
  EXPECT_EQ(bins.records(2).size(), 1u);
}

TEST(ReadingBins, RefusesABinWiderThanTheStepOrAPointOutsideTheGrid) {
  EXPECT_THROW(ReadingBins(kGrid, 1.5), std::invalid_argument);
  EXPECT_THROW(ReadingBins(kGrid, 0.0), std::invalid_argument);
  EXPECT_THROW(ReadingBins(FieldGeometry{0, 3, 0, 0, 1}, 0.5), std::invalid_argument);
  const ReadingBins bins(kGrid, 0.5);
  EXPECT_THROW((void)bins.count(5, 0), std::out_of_range);
}

}  // namespace
}  // namespace palp::field
