// ContactSlope: the surface's local normal from the contacts fitted around a stroke.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "palp/mapping/scan/probe/contact_slope.hpp"

namespace palp::scan {
namespace {

// A raster's contacts on z = z0 + gx x + gy y (mm), rows of `nx` points 1 mm apart, with
// Gaussian scatter `sigma_mm` (a fitted contact's).
ContactSlope raster_on_plane(double gx, double gy, int nx, int rows, double sigma_mm, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_mm);
  ContactSlope slope;
  for (int iy = 0; iy < rows; ++iy)
    for (int ix = 0; ix < nx; ++ix)
      slope.add(ix, iy, 10.0 + gx * ix + gy * iy + (sigma_mm > 0 ? noise(rng) : 0.0));
  return slope;
}

TEST(ContactSlope, RecoversATiltedPlane) {
  const double g = std::tan(5.0 * M_PI / 180.0);
  const ContactSlope slope = raster_on_plane(g, -0.5 * g, 9, 3, 0.0);
  const auto n = slope.normal_S(4.0, 3.0);
  ASSERT_TRUE(n);
  const core::Vector3 expected = core::Vector3(-g, 0.5 * g, 1.0).normalized();
  EXPECT_NEAR((*n - expected).norm(), 0.0, 1e-12);
}

TEST(ContactSlope, ScatteredContactsOnATiltGiveItsNormalWithinADegree) {
  const double g = std::tan(5.0 * M_PI / 180.0);
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const ContactSlope slope = raster_on_plane(g, 0.0, 9, 3, 0.02, seed);
    const auto n = slope.normal_S(4.0, 3.0);
    ASSERT_TRUE(n) << "seed " << seed;
    const double angle_deg = std::acos(n->dot(core::Vector3(-g, 0.0, 1.0).normalized())) * 180.0 / M_PI;
    EXPECT_LT(angle_deg, 1.0) << "seed " << seed;
  }
}

// On a level sample the scatter alone must not tilt the prior: with 30 kPa's 0.06 mm almost
// never (F(2, 9)'s 1 % point: 2 of 200 patches expected).
TEST(ContactSlope, ALevelSampleStaysLevel) {
  int tilted = 0;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    const ContactSlope slope = raster_on_plane(0.0, 0.0, 9, 3, 0.06, seed);
    if (slope.normal_S(4.0, 3.0)) ++tilted;
  }
  EXPECT_LE(tilted, 6) << "of 200 level patches";
}

TEST(ContactSlope, OneLineGivesItsSlopeAlongItAndLevelAcross) {
  const auto n = raster_on_plane(0.1, 0.0, 30, 1, 0.0).normal_S(15.0, 1.0);
  ASSERT_TRUE(n) << "the first row is a line";
  EXPECT_NEAR((*n - core::Vector3(-0.1, 0.0, 1.0).normalized()).norm(), 0.0, 1e-12);
  EXPECT_FALSE(raster_on_plane(0.0, 0.0, 30, 1, 0.02).normal_S(15.0, 1.0)) << "a level line";
}

TEST(ContactSlope, TooFewOrBunchedContactsGiveNoNormal) {
  const double g = 0.1;
  EXPECT_FALSE(raster_on_plane(g, g, 4, 1, 0.0).normal_S(1.0, 1.0))
      << "4 contacts, fewer than kMinNeighbours";
  EXPECT_TRUE(raster_on_plane(g, g, 5, 1, 0.0).normal_S(2.0, 1.0)) << "5 on a line";
  ContactSlope bunched;
  for (int iy = 0; iy < 4; ++iy)  // a 5 x 4 patch 0.01 mm apart
    for (int ix = 0; ix < 5; ++ix) bunched.add(0.01 * ix, 0.01 * iy, 10.0 + 0.001 * (5 * iy + ix));
  EXPECT_FALSE(bunched.normal_S(0.0, 0.0)) << "20 contacts within 0.05 mm";
  EXPECT_TRUE(raster_on_plane(g, g, 4, 3, 0.0).normal_S(2.0, 3.0)) << "three rows of 4 span a plane";
  ContactSlope lattice;  // a registration's, 10 mm apart
  for (int iy = 0; iy < 3; ++iy)
    for (int ix = 0; ix < 5; ++ix) lattice.add(10.0 * ix, 10.0 * iy, 10.0 + g * 10.0 * ix);
  EXPECT_FALSE(lattice.normal_S(20.0, 10.0)) << "no contact within kRadiusMm but the point's own";
}

TEST(ContactSlope, AStepIsNoPlane) {
  EXPECT_FALSE(raster_on_plane(0.8, 0.0, 9, 3, 0.0).normal_S(4.0, 3.0)) << "a slope of 39 degrees";
}

TEST(ContactSlope, NonFiniteContactsAreLeftOut) {
  ContactSlope slope = raster_on_plane(0.1, 0.1, 9, 3, 0.0);
  const std::size_t before = slope.size();
  slope.add(1.0, 1.0, std::nan(""));
  EXPECT_EQ(slope.size(), before);
}

}  // namespace
}  // namespace palp::scan
