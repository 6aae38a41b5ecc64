// Sub-sample peak location on the tops a probed map really has: a plateau (a thin layer over a
// large inclusion saturates the contact stiffness), a plateau whose top slopes, and two
// inclusions so close that the stronger one's half-prominence level lies below their saddle.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/peaks.hpp"
#include "synthetic_fields.hpp"

namespace palp::field {
namespace {

using testing::FieldRecipe;
using testing::make_field;

// Adds a saturated inclusion: a disc of `radius_mm` at full `height`, edges falling over
// `edge_mm` (a smooth step), and a linear slope of `slope_per_mm` (fraction of height per mm
// along x) across it.
void add_plateau(ScalarField& f, double cx, double cy, double radius_mm, double edge_mm, double height,
                 double slope_per_mm = 0.0) {
  for (int iy = 0; iy < f.geometry.ny; ++iy) {
    for (int ix = 0; ix < f.geometry.nx; ++ix) {
      const double x = f.geometry.x_mm(ix), y = f.geometry.y_mm(iy);
      const double r = std::hypot(x - cx, y - cy);
      const double step = 0.5 * std::erfc((r - radius_mm) / edge_mm);
      f.at(ix, iy) += height * step * (1.0 + slope_per_mm * (x - cx));
    }
  }
}

double distance(const Peak& p, double x, double y) { return std::hypot(p.x_mm - x, p.y_mm - y); }

TEST(PeakLocation, PlateauIsLocatedAtItsCentre) {
  // 8 mm across (the 12.69 mm ball's saturated top), 3 % sensor noise: the maximum sample lands
  // anywhere on the plateau.
  double worst = 0.0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    FieldRecipe r;
    r.seed = seed;
    r.noise_fraction = 0.03;
    ScalarField f = make_field(r);
    const double cx = 40.37, cy = 12.71;
    add_plateau(f, cx, cy, 4.0, 1.0, 0.6);
    const std::vector<Peak> peaks = find_peaks(upsample_bicubic(f, 0.1));
    ASSERT_EQ(peaks.size(), 1u) << "seed " << seed;
    worst = std::max(worst, distance(peaks[0], cx, cy));
    // The half-prominence region is the disc's outline.
    EXPECT_NEAR(peaks[0].diameter_mm, 8.0, 0.8) << "seed " << seed;
  }
  EXPECT_LT(worst, 0.25);
}

TEST(PeakLocation, SlopingPlateauIsLocatedAtItsCentreNotItsHighSide) {
  // The top rises by 2 % of the height per mm: its maximum is on the plateau's edge, 4 mm off.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    FieldRecipe r;
    r.seed = seed;
    ScalarField f = make_field(r);
    const double cx = 30.5, cy = 13.2;
    add_plateau(f, cx, cy, 4.0, 1.0, 0.6, 0.02);
    const std::vector<Peak> peaks = find_peaks(upsample_bicubic(f, 0.1));
    ASSERT_EQ(peaks.size(), 1u) << "seed " << seed;
    EXPECT_LT(distance(peaks[0], cx, cy), 0.3)
        << "seed " << seed << " at " << peaks[0].x_mm << ", " << peaks[0].y_mm;
  }
}

TEST(PeakLocation, CloseNeighbourDoesNotPullTheStrongerPeak) {
  // 5.5 mm apart: the stronger bump's half-prominence level (measured down to the background) lies
  // below the saddle between them, so its region must stop above the saddle or it takes in the
  // neighbour and its centroid moves towards it.
  FieldRecipe r;
  r.noise_fraction = 0.0;
  r.texture_fraction = 0.0;
  r.bumps = {{30.0, 12.0, 0.6, 1.5}, {35.5, 12.0, 0.55, 1.5}};
  const std::vector<Peak> peaks = find_peaks(upsample_bicubic(make_field(r), 0.1));
  ASSERT_EQ(peaks.size(), 2u);
  EXPECT_LT(distance(peaks[0], 30.0, 12.0), 0.3) << peaks[0].x_mm;
  EXPECT_LT(distance(peaks[1], 35.5, 12.0), 0.3) << peaks[1].x_mm;
  // Neither region spans both bumps: each is narrower than the spacing. (Alone, the stronger
  // one's half-height region would be 2.355 sqrt(1.5^2 + 1^2) = 4.2 mm across.)
  EXPECT_LT(peaks[0].diameter_mm, 4.5);
  EXPECT_LT(peaks[1].diameter_mm, 4.5);
}

TEST(PeakLocation, SubSampleOffsetOfASmoothBumpIsRecovered) {
  // Bumps between the 1 mm samples at several sub-sample offsets: no pull towards a sample.
  for (const double offset : {0.0, 0.25, 0.5, 0.75}) {
    FieldRecipe r;
    r.noise_fraction = 0.0;
    r.texture_fraction = 0.0;
    r.bumps = {{40.0 + offset, 12.0 + 0.5 * offset, 0.6, 2.0}};
    const std::vector<Peak> peaks = find_peaks(upsample_bicubic(make_field(r), 0.1));
    ASSERT_EQ(peaks.size(), 1u) << "offset " << offset;
    EXPECT_LT(distance(peaks[0], 40.0 + offset, 12.0 + 0.5 * offset), 0.06) << "offset " << offset;
  }
}

}  // namespace
}  // namespace palp::field
