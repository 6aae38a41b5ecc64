// The surface through a scan's fitted contacts (contact_surface.hpp): the lowest degree its
// points do not refute, robust to contacts that lie off it.
#include "palp/mapping/field/contact_surface.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace palp::field {
namespace {

// A raster of nx x ny points 1 mm apart from (x0, y0), heights z(x, y) plus Gaussian noise.
template <typename Z>
std::vector<SurfacePoint> raster(int nx, int ny, double x0, double y0, const Z& z, double noise_mm,
                                 unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise_mm);
  std::vector<SurfacePoint> out;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = x0 + i;
      const double y = y0 + j;
      out.push_back({x, y, z(x, y) + (noise_mm > 0.0 ? n(rng) : 0.0)});
    }
  return out;
}

double rms_against(const ContactSurface& s, const std::vector<SurfacePoint>& truth) {
  double sum = 0.0;
  for (const SurfacePoint& p : truth) sum += std::pow(s.height_mm(p.x_mm, p.y_mm) - p.z_mm, 2);
  return std::sqrt(sum / static_cast<double>(truth.size()));
}

const auto tilted = [](double x, double y) { return 12.0 + 0.0875 * (x - 14.0) - 0.02 * (y - 12.0); };
const auto dome = [](double x, double y) {  // a sphere of 60 mm radius, its top at (50, 20)
  const double r2 = (x - 50.0) * (x - 50.0) + (y - 20.0) * (y - 20.0);
  return 10.0 + 60.0 - std::sqrt(60.0 * 60.0 - r2);
};

// A plane with 30 kPa's scatter a contact (0.058 mm) over the 45 points of an 8 x 4 mm raster:
// the plane, and a quarter of one contact's scatter at the points (sqrt(3 / 45)).
TEST(ContactSurface, ANoisyPlaneKeepsItsThreeTermsAndAQuarterOfOneContactsScatter) {
  std::vector<double> rms;
  int planes = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const auto points = raster(9, 5, 10.0, 10.0, tilted, 0.058, seed);
    const ContactSurface s = ContactSurface::fit(points);
    planes += s.degree() == 1 ? 1 : 0;
    rms.push_back(rms_against(s, raster(9, 5, 10.0, 10.0, tilted, 0.0, 0)));
    EXPECT_NEAR(s.residual_scale_mm(), 0.058, 0.025) << "seed " << seed;
  }
  EXPECT_GE(planes, 18) << "an F test at 1 % keeps the plane but for about 1 draw in 100 per degree";
  std::sort(rms.begin(), rms.end());
  EXPECT_LT(rms[rms.size() / 2], 0.02);
  EXPECT_GT(rms[rms.size() / 2], 0.005) << "no better than the points can say";
}

// A 60 mm dome over 25 x 25 mm: not a plane, and not a quadric to 0.01 mm at the corners. The
// degree follows the points until what is left is their noise.
TEST(ContactSurface, ADomeGetsTheDegreeItNeeds) {
  const auto points = raster(26, 26, 37.5, 7.5, dome, 0.01, 3);
  const ContactSurface s = ContactSurface::fit(points);
  EXPECT_GE(s.degree(), 3);
  EXPECT_LT(rms_against(s, raster(26, 26, 37.5, 7.5, dome, 0.0, 0)), 0.004);
  EXPECT_NEAR(s.residual_scale_mm(), 0.01, 0.002);
  // Without noise a quadric comes out exactly.
  const auto quadric = [](double x, double y) { return 3.0 + 0.01 * x * x - 0.004 * x * y + 0.02 * y; };
  const ContactSurface q = ContactSurface::fit(raster(9, 5, 0.0, 0.0, quadric, 0.0, 0));
  for (const SurfacePoint& p : raster(9, 5, 0.0, 0.0, quadric, 0.0, 0))
    EXPECT_NEAR(q.height_mm(p.x_mm, p.y_mm), p.z_mm, 1e-9);
}

// Contacts over a hard inclusion lie deep by several times their scatter: left out, and the
// surface stays where the others say it is.
TEST(ContactSurface, ContactsFarOffTheSurfaceAreLeftOut) {
  auto points = raster(21, 11, 0.0, 0.0, tilted, 0.02, 5);
  const auto truth = raster(21, 11, 0.0, 0.0, tilted, 0.0, 0);
  int biased = 0;
  for (SurfacePoint& p : points) {
    if (std::hypot(p.x_mm - 10.0, p.y_mm - 5.0) <= 2.5) {
      p.z_mm += 0.15;
      ++biased;
    }
  }
  const ContactSurface s = ContactSurface::fit(points);
  EXPECT_GE(s.outliers(), biased - 1);
  EXPECT_LT(s.outliers(), biased + 5);
  EXPECT_LT(std::abs(s.height_mm(10.0, 5.0) - tilted(10.0, 5.0)), 0.01);
  EXPECT_LT(rms_against(s, truth), 0.01);
  ASSERT_EQ(s.weights().size(), points.size());
}

// The gradient is the height's: central differences agree.
TEST(ContactSurface, GradientMatchesFiniteDifferences) {
  const ContactSurface s = ContactSurface::fit(raster(26, 26, 37.5, 7.5, dome, 0.003, 9));
  ASSERT_GE(s.degree(), 2);
  const double h = 1e-5;
  for (const auto& [x, y] : {std::pair{40.0, 10.0}, std::pair{50.0, 20.0}, std::pair{61.0, 31.0}}) {
    const Eigen::Vector2d g = s.gradient(x, y);
    EXPECT_NEAR(g.x(), (s.height_mm(x + h, y) - s.height_mm(x - h, y)) / (2 * h), 1e-7);
    EXPECT_NEAR(g.y(), (s.height_mm(x, y + h) - s.height_mm(x, y - h)) / (2 * h), 1e-7);
  }
  EXPECT_NEAR(s.gradient(50.0, 20.0).norm(), 0.0, 0.01) << "level at the dome's top";
}

// Points along one line say nothing across it: the surface is level across, and the stated
// uncertainty grows away from the points.
TEST(ContactSurface, OneRowFitsAlongItAndIsUncertainAwayFromIt) {
  const ContactSurface s = ContactSurface::fit(raster(12, 1, 0.0, 3.0, tilted, 0.01, 2));
  EXPECT_EQ(s.terms(), 2);
  EXPECT_NEAR(s.gradient(5.0, 3.0).x(), 0.0875, 0.005);
  EXPECT_DOUBLE_EQ(s.gradient(5.0, 3.0).y(), 0.0);
  EXPECT_GT(s.height_sigma_mm(30.0, 3.0), 2.0 * s.height_sigma_mm(5.0, 3.0));
}

TEST(ContactSurface, RefusesTooFewPointsNonFiniteOnesAndBadOptions) {
  std::vector<SurfacePoint> two = {{0, 0, 1}, {1, 0, 1}};
  EXPECT_THROW((void)ContactSurface::fit(two), std::invalid_argument);
  auto points = raster(5, 5, 0.0, 0.0, tilted, 0.0, 0);
  points[7].z_mm = std::nan("");
  try {
    (void)ContactSurface::fit(points);
    FAIL() << "a NaN height was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("point 7 has z_mm"), std::string::npos) << e.what();
  }
  ContactSurfaceOptions bad;
  bad.max_degree = 5;
  EXPECT_THROW((void)ContactSurface::fit(raster(5, 5, 0.0, 0.0, tilted, 0.0, 0), bad), std::invalid_argument);
  bad = {};
  bad.significance = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace palp::field
