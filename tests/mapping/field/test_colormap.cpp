#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "palp/mapping/field/colormap.hpp"

namespace palp::field {
namespace {

using ::testing::HasSubstr;

double luma(const cv::Vec3b& bgr) { return 0.114 * bgr[0] + 0.587 * bgr[1] + 0.299 * bgr[2]; }

void expect_rgb_near(const cv::Vec3b& bgr, int r, int g, int b) {
  EXPECT_NEAR(bgr[2], r, 2);
  EXPECT_NEAR(bgr[1], g, 2);
  EXPECT_NEAR(bgr[0], b, 2);
}

TEST(Colormap, ParsesEveryNameAndRejectsOthers) {
  for (const std::string_view name : colormap_names()) EXPECT_EQ(colormap_name(parse_colormap(name)), name);
  EXPECT_EQ(parse_colormap("viridis"), Colormap::viridis);
  EXPECT_EQ(parse_colormap("gray"), Colormap::gray);
  try {
    (void)parse_colormap("jet");
    FAIL() << "jet accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("jet"));
    EXPECT_THAT(std::string(e.what()), HasSubstr("cividis"));
  }
}

TEST(Colormap, EndsMatchMatplotlib) {
  // matplotlib's _cm_listed tables, entries 0 and 255, times 255.
  expect_rgb_near(colormap_lut(Colormap::viridis)[0], 68, 1, 84);
  expect_rgb_near(colormap_lut(Colormap::viridis)[255], 253, 231, 37);
  expect_rgb_near(colormap_lut(Colormap::magma)[0], 0, 0, 4);
  expect_rgb_near(colormap_lut(Colormap::magma)[255], 252, 253, 191);
  expect_rgb_near(colormap_lut(Colormap::inferno)[255], 252, 255, 164);
  expect_rgb_near(colormap_lut(Colormap::plasma)[0], 13, 8, 135);
  expect_rgb_near(colormap_lut(Colormap::cividis)[0], 0, 34, 78);
  expect_rgb_near(colormap_lut(Colormap::gray)[128], 128, 128, 128);
}

TEST(Colormap, LightnessRisesAlongEveryMap) {
  for (const std::string_view name : colormap_names()) {
    const ColormapLut& lut = colormap_lut(parse_colormap(name));
    for (int i = 8; i < 256; i += 8) {
      EXPECT_GT(luma(lut[static_cast<std::size_t>(i)]), luma(lut[static_cast<std::size_t>(i - 8)]) - 1.0)
          << name << " at " << i;
    }
    EXPECT_GT(luma(lut[255]) - luma(lut[0]), 150.0) << name;
  }
}

}  // namespace
}  // namespace palp::field
