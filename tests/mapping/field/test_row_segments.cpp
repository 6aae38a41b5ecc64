// segment_row: one segment for a level or tilted row, several for a curved one with the
// depth-error bound checked by dense sampling, waypoints on the offset surface, bad input.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/field/surface_fit.hpp"

namespace palp::field {
namespace {

using ::testing::HasSubstr;

template <typename F>
FittedSurface fit_lattice(F&& z) {
  std::vector<SurfacePoint> pts;
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 10; ++i) {
      const double x = 10.0 * i;
      const double y = 10.0 * j;
      pts.push_back({x, y, z(x, y)});
    }
  }
  return FittedSurface::fit(pts);
}

// The largest depth error of the straight moves, sampled every 2 micrometres.
double dense_error_mm(const FittedSurface& s, const std::vector<RowWaypoint>& w, double depth) {
  double worst = 0.0;
  for (std::size_t k = 0; k + 1 < w.size(); ++k) {
    const double length = std::abs(w[k + 1].x_mm - w[k].x_mm);
    const int n = std::max(2, static_cast<int>(length / 0.002));
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      const double x = w[k].x_mm + t * (w[k + 1].x_mm - w[k].x_mm);
      const double z = w[k].z_mm + t * (w[k + 1].z_mm - w[k].z_mm);
      worst = std::max(worst, std::abs(s.height_mm(x, w[k].y_mm) + depth - z));
    }
  }
  return worst;
}

void expect_on_offset_surface(const FittedSurface& s, const std::vector<RowWaypoint>& w, double y,
                              double depth) {
  for (const auto& p : w) {
    EXPECT_DOUBLE_EQ(p.y_mm, y);
    EXPECT_NEAR(p.z_mm, s.height_mm(p.x_mm, y) + depth, 1e-12) << "at x = " << p.x_mm;
  }
}

TEST(RowSegments, ALevelRowIsOneSegment) {
  const FittedSurface s = fit_lattice([](double, double) { return 24.0; });
  const auto w = segment_row(s, 5.0, 85.0, 20.0, 0.5);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_DOUBLE_EQ(w.front().x_mm, 5.0);
  EXPECT_DOUBLE_EQ(w.back().x_mm, 85.0);
  EXPECT_NEAR(w.front().z_mm, 24.5, 1e-12);
  expect_on_offset_surface(s, w, 20.0, 0.5);
}

TEST(RowSegments, ATiltedRowIsOneSegmentInEitherDirection) {
  const FittedSurface s = fit_lattice([](double x, double y) { return 24.0 + 0.14 * x - 0.09 * y; });
  for (const auto& [x0, x1] : {std::pair{0.0, 90.0}, {90.0, 0.0}}) {
    const auto w = segment_row(s, x0, x1, 13.0, 0.5);
    ASSERT_EQ(w.size(), 2u);
    EXPECT_DOUBLE_EQ(w.front().x_mm, x0);
    EXPECT_DOUBLE_EQ(w.back().x_mm, x1);
    EXPECT_LT(dense_error_mm(s, w, 0.5), 1e-9);
    expect_on_offset_surface(s, w, 13.0, 0.5);
  }
}

TEST(RowSegments, ACurvedRowIsSplitUnderTheBound) {
  // A ridge across the row: 1.5 mm high, 15 mm wide, on a tilt.
  const auto ridge = [](double x, double y) {
    const double u = (x - 45.0) / 15.0;
    return 24.0 + 0.05 * x + 0.01 * y - 1.5 * std::exp(-u * u);
  };
  const FittedSurface s = fit_lattice(ridge);
  for (const double bound : {0.05, 0.01}) {
    for (const auto& [x0, x1] : {std::pair{0.0, 90.0}, {90.0, 0.0}}) {
      const auto w = segment_row(s, x0, x1, 22.0, 0.4, {.max_depth_error_mm = bound});
      EXPECT_GT(w.size(), 3u) << "bound " << bound;
      EXPECT_DOUBLE_EQ(w.front().x_mm, x0);
      EXPECT_DOUBLE_EQ(w.back().x_mm, x1);
      for (std::size_t k = 0; k + 1 < w.size(); ++k) {
        EXPECT_GT((w[k + 1].x_mm - w[k].x_mm) * (x1 - x0), 0.0) << "waypoints run from x0 to x1";
      }
      // The sampled check the split uses can miss at most c h^2 / 8 between its samples.
      EXPECT_LE(dense_error_mm(s, w, 0.4), bound + 1e-4) << "bound " << bound;
      expect_on_offset_surface(s, w, 22.0, 0.4);
    }
  }
  // A tighter bound needs more segments.
  EXPECT_GT(segment_row(s, 0.0, 90.0, 22.0, 0.4, {.max_depth_error_mm = 0.01}).size(),
            segment_row(s, 0.0, 90.0, 22.0, 0.4, {.max_depth_error_mm = 0.05}).size());
}

TEST(RowSegments, AColumnAlongYIsSplitUnderTheBoundToo) {
  // The ridge of the test above turned to run along x: curved along y.
  const auto ridge = [](double x, double y) {
    const double u = (y - 20.0) / 8.0;
    return 24.0 + 0.01 * x + 0.05 * y - 1.0 * std::exp(-u * u);
  };
  const FittedSurface s = fit_lattice(ridge);
  const auto w = segment_line(s, 33.0, 2.0, 33.0, 38.0, 0.5);
  ASSERT_GT(w.size(), 3u);
  double worst = 0.0;
  for (std::size_t k = 0; k + 1 < w.size(); ++k) {
    EXPECT_DOUBLE_EQ(w[k].x_mm, 33.0);
    EXPECT_GT(w[k + 1].y_mm, w[k].y_mm) << "waypoints run from the start to the end";
    for (int i = 0; i <= 1000; ++i) {
      const double t = i / 1000.0;
      const double y = w[k].y_mm + t * (w[k + 1].y_mm - w[k].y_mm);
      const double z = w[k].z_mm + t * (w[k + 1].z_mm - w[k].z_mm);
      worst = std::max(worst, std::abs(s.height_mm(33.0, y) + 0.5 - z));
    }
  }
  EXPECT_LE(worst, 0.05 + 1e-4);
  EXPECT_DOUBLE_EQ(w.front().y_mm, 2.0);
  EXPECT_DOUBLE_EQ(w.back().y_mm, 38.0);
  // A level column is one segment.
  EXPECT_EQ(segment_line(fit_lattice([](double, double) { return 24.0; }), 5.0, 0.0, 5.0, 40.0, 0.5).size(),
            2u);
}

std::string message_of(double x0, double x1, double y, double depth, const RowSegmentOptions& o = {}) {
  const FittedSurface s = fit_lattice([](double, double) { return 24.0; });
  try {
    (void)segment_row(s, x0, x1, y, depth, o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(RowSegments, BadInputIsRefusedWithTheOffendingValue) {
  EXPECT_THAT(message_of(std::nan(""), 10, 5, 0.5), HasSubstr("x0_mm = nan"));
  EXPECT_THAT(message_of(0, INFINITY, 5, 0.5), HasSubstr("x1_mm = inf"));
  EXPECT_THAT(message_of(0, 10, std::nan(""), 0.5), HasSubstr("y_mm = nan"));
  EXPECT_THAT(message_of(0, 10, 5, -0.2), HasSubstr("depth_mm = -0.2"));
  EXPECT_THAT(message_of(0, 10, 5, 0.5, {.max_depth_error_mm = 0.0}),
              HasSubstr("continuous.max_depth_error_mm = 0"));
  EXPECT_THAT(message_of(0, 10, 5, 0.5, {.max_depth_error_mm = std::nan("")}),
              HasSubstr("continuous.max_depth_error_mm = nan"));
  EXPECT_THAT(message_of(0, 10, 5, 0.5, {.sample_step_mm = -1}), HasSubstr("sample_step_mm = -1"));
  EXPECT_NO_THROW(RowSegmentOptions{}.validate());
}

}  // namespace
}  // namespace palp::field
