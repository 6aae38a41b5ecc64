#include <gtest/gtest.h>

#include <filesystem>

#include "palp/core/config_error.hpp"
#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/heatmap.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "scratch_dir.hpp"
#include "synthetic_fields.hpp"

namespace palp::field {
namespace {

// A three-inclusion map with two masked grid points, as a scan would give it.
StiffnessMap sample_map() {
  const ScalarField raw = testing::make_field(testing::three_bumps(4));
  std::vector<GridRecord> records;
  for (int iy = 0; iy < raw.geometry.ny; ++iy) {
    for (int ix = 0; ix < raw.geometry.nx; ++ix) {
      if (ix == 50 && iy == 20) continue;  // never measured
      records.push_back({ix, iy, raw.at(ix, iy), ix == 30 && iy == 5});
    }
  }
  return build_stiffness_map(StiffnessGrid::from_records(raw.geometry, records));
}

HeatmapOptions titled() {
  HeatmapOptions o;
  o.title = map_title("paper phantom", "7", "2024-05-01 10:30");
  return o;
}

double region_stddev(const cv::Mat& img, const cv::Rect& r) {
  cv::Scalar mean, stddev;
  cv::meanStdDev(img(r), mean, stddev);
  return stddev[0] + stddev[1] + stddev[2];
}

int differing_pixels(const cv::Mat& a, const cv::Mat& b, const cv::Rect& r) {
  cv::Mat diff;
  cv::absdiff(a(r), b(r), diff);
  cv::Mat gray;
  cv::cvtColor(diff, gray, cv::COLOR_BGR2GRAY);
  return cv::countNonZero(gray > 20);
}

TEST(Heatmap, LayoutIsPaperSized) {
  const FieldGeometry g{801, 251, 0.0, 0.0, 0.1};  // 80 x 25 mm
  const HeatmapLayout l = heatmap_layout(g, HeatmapOptions{});
  EXPECT_EQ(l.map.width, 1200);
  EXPECT_EQ(l.map.height, 375);  // square millimetres
  EXPECT_DOUBLE_EQ(l.px_per_mm_x, l.px_per_mm_y);
  EXPECT_GT(l.image.width, l.map.width + l.colorbar.width);
  EXPECT_GE(l.colorbar.x, l.map.x + l.map.width);
  EXPECT_LE(l.title.y + l.title.height, l.map.y);
  // A tall region is limited in height instead.
  const HeatmapLayout tall = heatmap_layout(FieldGeometry{101, 301, 0.0, 0.0, 0.1}, HeatmapOptions{});
  EXPECT_EQ(tall.map.height, 800);
  EXPECT_NEAR(tall.map.width, 800.0 / 3.0, 1.0);
}

TEST(Heatmap, WritesADecodableImageWithTitleColorbarContoursPeaksAndMaskedCells) {
  const StiffnessMap map = sample_map();
  ASSERT_EQ(map.peaks.size(), 3u);
  const HeatmapOptions options = heatmap_options_for(map, titled());
  const cv::Mat img = render_heatmap(map.field, overlay_of(map), options);
  const HeatmapLayout l = heatmap_layout(map.field.geometry, options);
  ASSERT_EQ(img.size(), l.image);
  ASSERT_EQ(img.type(), CV_8UC3);

  const ::palp::testing::ScratchDir dir;
  const std::filesystem::path path = dir / "palp_heatmap_test.png";
  write_png(path, img);
  const cv::Mat back = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.size(), l.image);
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);  // PNG is lossless

  // The title band and the colorbar carry content.
  EXPECT_GT(region_stddev(img, l.title), 5.0);
  EXPECT_GT(region_stddev(img, l.colorbar), 50.0);
  // The colorbar runs from the colormap's low end (bottom) to its high end (top).
  const ColormapLut& lut = colormap_lut(Colormap::viridis);
  const cv::Point top(l.colorbar.x + l.colorbar.width / 2, l.colorbar.y + 1);
  const cv::Point bottom(l.colorbar.x + l.colorbar.width / 2, l.colorbar.y + l.colorbar.height - 2);
  EXPECT_LE(cv::norm(cv::Vec3d(img.at<cv::Vec3b>(top)) - cv::Vec3d(lut[255])), 12.0);
  EXPECT_LE(cv::norm(cv::Vec3d(img.at<cv::Vec3b>(bottom)) - cv::Vec3d(lut[0])), 12.0);
  // Colorbar labels to its right.
  const cv::Rect labels(l.colorbar.x + l.colorbar.width + 8, l.colorbar.y, 60, l.colorbar.height);
  EXPECT_GT(region_stddev(img, labels), 5.0);

  // Contours: thin dark lines that are not there without them.
  HeatmapOptions plain = options;
  plain.contours = false;
  const cv::Mat without = render_heatmap(map.field, overlay_of(map), plain);
  EXPECT_GT(differing_pixels(img, without, l.map), 2000);
  EXPECT_EQ(differing_pixels(img, without, l.title), 0);

  // Peak markers: a white ring around each peak.
  HeatmapOverlay no_peaks = overlay_of(map);
  no_peaks.peaks.clear();
  const cv::Mat unmarked = render_heatmap(map.field, no_peaks, options);
  for (const Peak& p : map.peaks) {
    const int px = l.map.x + static_cast<int>(p.x_mm * l.px_per_mm_x);
    const int py = l.map.y + static_cast<int>((25.0 - p.y_mm) * l.px_per_mm_y);
    EXPECT_GT(differing_pixels(img, unmarked, cv::Rect(px - 12, py - 12, 24, 24)), 40)
        << "peak at " << p.x_mm;
  }

  // Masked cells: hatched, i.e. changed from the plain field, at (30, 5) and (50, 20).
  HeatmapOverlay unmasked = overlay_of(map);
  unmasked.masked.clear();
  const cv::Mat clean = render_heatmap(map.field, unmasked, options);
  for (const auto& [x, y] : {std::pair{30.0, 5.0}, std::pair{50.0, 20.0}}) {
    const int px = l.map.x + static_cast<int>(x * l.px_per_mm_x);
    const int py = l.map.y + static_cast<int>((25.0 - y) * l.px_per_mm_y);
    EXPECT_GT(differing_pixels(img, clean, cv::Rect(px - 6, py - 6, 12, 12)), 20)
        << "masked cell " << x << ", " << y;
  }
}

TEST(Heatmap, RendersAnyFieldWithAnyColormap) {
  // An uncertainty image: no peaks, no mask, another label and colormap.
  ScalarField sd(FieldGeometry{81, 26, 10.0, 5.0, 1.0});
  for (int iy = 0; iy < 26; ++iy) {
    for (int ix = 0; ix < 81; ++ix) sd.at(ix, iy) = 0.01 + 0.001 * std::abs(ix - 40) + 0.0005 * iy;
  }
  HeatmapOptions o;
  o.colormap = Colormap::magma;
  o.colorbar_label = "posterior std (N/mm)";
  const cv::Mat img = render_heatmap(sd, HeatmapOverlay{}, o);
  const HeatmapLayout l = heatmap_layout(sd.geometry, o);
  EXPECT_EQ(img.size(), l.image);
  // Low values (the middle column) in the colormap's dark end.
  const cv::Vec3b mid = img.at<cv::Vec3b>(l.map.y + l.map.height - 3, l.map.x + l.map.width / 2);
  EXPECT_LT(mid[0] + mid[1] + mid[2], 200);
  // A flat field still renders.
  const ScalarField flat(FieldGeometry{10, 10, 0.0, 0.0, 1.0}, 0.3);
  EXPECT_NO_THROW((void)render_heatmap(flat, HeatmapOverlay{}, HeatmapOptions{}));
}

TEST(Heatmap, RejectsBadOptionsAndFields) {
  const ScalarField f(FieldGeometry{10, 10, 0.0, 0.0, 1.0}, 0.3);
  HeatmapOptions o;
  o.map_width_px = 50;
  EXPECT_THROW((void)render_heatmap(f, HeatmapOverlay{}, o), core::ConfigError);
  o = HeatmapOptions{};
  o.value_min = 1.0;
  o.value_max = 0.5;
  EXPECT_THROW((void)render_heatmap(f, HeatmapOverlay{}, o), core::ConfigError);
  ScalarField bad = f;
  bad.values[3] = std::nan("");
  EXPECT_THROW((void)render_heatmap(bad, HeatmapOverlay{}, HeatmapOptions{}), std::invalid_argument);
  EXPECT_THROW(write_png("/nonexistent-dir/x.png", cv::Mat(10, 10, CV_8UC3)), std::runtime_error);
}

TEST(Heatmap, TitleNamesSampleScanAndDate) {
  EXPECT_EQ(map_title("paper phantom", "7", "2024-05-01"),
            "Stiffness map: paper phantom - scan 7 - 2024-05-01");
  EXPECT_EQ(map_title("", "7", ""), "Stiffness map: scan 7");
}

}  // namespace
}  // namespace palp::field
