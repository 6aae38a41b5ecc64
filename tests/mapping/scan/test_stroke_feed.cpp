// The curve stroke's feed against its contact target (stroke_feed.hpp), on contacts whose
// stated uncertainty follows sigma = k sqrt(feed) as a stroke of fixed length gives it.

#include "palp/mapping/scan/probe/stroke_feed.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace palp::scan {
namespace {

// What a curve stroked at `feed` states on a sample whose contact is known to `k` sqrt(feed).
double stated_sigma_mm(double k, double feed_mm_per_min) { return k * std::sqrt(feed_mm_per_min); }

TEST(StrokeFeed, WithoutATargetEveryStrokeRunsAtTheConfiguredFeed) {
  StrokeFeed feed(70.0, 3.0, 0.0);
  EXPECT_EQ(feed.feed_mm_per_min(), 70.0);
  for (int i = 0; i < 10; ++i) feed.add(feed.feed_mm_per_min(), 0.06);
  EXPECT_EQ(feed.feed_mm_per_min(), 70.0);
}

TEST(StrokeFeed, TheFirstStrokeRunsAtTheConfiguredFeedAndTheNextAtTheFeedTheTargetNeeds) {
  StrokeFeed feed(70.0, 3.0, 0.015);
  EXPECT_EQ(feed.feed_mm_per_min(), 70.0);
  // 30 kPa silicone: 0.058 mm at 70 mm/min, so (0.015 / 0.058)^2 x 70 = 4.7 mm/min.
  const double k = 0.058 / std::sqrt(70.0);
  feed.add(70.0, stated_sigma_mm(k, 70.0));
  EXPECT_NEAR(feed.feed_mm_per_min(), 70.0 * std::pow(0.015 / 0.058, 2), 1e-9);
  for (int i = 0; i < 6; ++i) feed.add(feed.feed_mm_per_min(), stated_sigma_mm(k, feed.feed_mm_per_min()));
  EXPECT_NEAR(stated_sigma_mm(k, feed.feed_mm_per_min()), 0.015, 1e-9);
}

TEST(StrokeFeed, ASampleKnownBetterThanTheTargetStrokesAtTheConfiguredFeed) {
  StrokeFeed feed(70.0, 3.0, 0.015);
  for (int i = 0; i < 5; ++i) feed.add(70.0, 0.011);  // 200 kPa
  EXPECT_EQ(feed.feed_mm_per_min(), 70.0);
}

TEST(StrokeFeed, TheFeedStaysAboveItsMinimum) {
  StrokeFeed feed(70.0, 3.0, 0.005);
  feed.add(70.0, 0.06);
  EXPECT_EQ(feed.feed_mm_per_min(), 3.0);
}

// Where the uncertainty falls slower than sqrt(feed) (30 kPa: an exponent of 0.4), the feed the
// law predicts leaves the next contacts short of the target, and the next k, measured at that
// feed, takes the feed further down until they meet it.
TEST(StrokeFeed, AnUncertaintyThatFallsSlowerThanTheLawStillSettlesOnTheTarget) {
  StrokeFeed feed(70.0, 1.0, 0.02);
  const auto sigma = [](double f) { return 0.058 * std::pow(f / 70.0, 0.4); };
  for (int i = 0; i < 60; ++i) feed.add(feed.feed_mm_per_min(), sigma(feed.feed_mm_per_min()));
  EXPECT_NEAR(sigma(feed.feed_mm_per_min()), 0.02, 0.0005);
}

TEST(StrokeFeed, OneUnluckyCurveDoesNotMoveTheFeed) {
  StrokeFeed feed(70.0, 3.0, 0.015);
  const double k = 0.023 / std::sqrt(70.0);  // 90 kPa
  for (int i = 0; i < 5; ++i) feed.add(feed.feed_mm_per_min(), stated_sigma_mm(k, feed.feed_mm_per_min()));
  const double settled = feed.feed_mm_per_min();
  feed.add(settled, 0.05);  // a curve with a knock in it
  EXPECT_NEAR(feed.feed_mm_per_min(), settled, 1e-9);
  // Not a number, or none stated: ignored.
  feed.add(settled, std::nan(""));
  feed.add(settled, 0.0);
  EXPECT_NEAR(feed.feed_mm_per_min(), settled, 1e-9);
}

TEST(StrokeFeed, BadFeedsAndTargetsAreRefusedWithTheirValue) {
  EXPECT_THROW(StrokeFeed(0.0, 3.0, 0.0), std::invalid_argument);
  EXPECT_THROW(StrokeFeed(70.0, 80.0, 0.0), std::invalid_argument);
  EXPECT_THROW(StrokeFeed(70.0, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(StrokeFeed(70.0, 3.0, -0.01), std::invalid_argument);
  try {
    StrokeFeed(70.0, 80.0, 0.0);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("80"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace palp::scan
