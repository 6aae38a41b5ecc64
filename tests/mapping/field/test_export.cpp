#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fixtures.hpp"
#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/grid_export.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "scratch_dir.hpp"
#include "synthetic_fields.hpp"

namespace palp::field {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A scratch folder of this test program's own, removed when it exits.
fs::path temp(const std::string& name) {
  static const ::palp::testing::ScratchDir dir;
  return dir / name;
}

using ::palp::testing::read_file;

ScalarField sample_field() { return upsample_bicubic(testing::make_field(testing::three_bumps(2)), 0.5); }

TEST(GridExport, FieldCsvRoundTrips) {
  ScalarField f = sample_field();
  f.geometry.x0_mm = 12.5;
  f.geometry.y0_mm = -3.0;
  const fs::path p = temp("palp_field.csv");
  write_field_csv(p, f);
  const ScalarField back = read_field_csv(p);
  EXPECT_EQ(back.geometry.nx, f.geometry.nx);
  EXPECT_EQ(back.geometry.ny, f.geometry.ny);
  EXPECT_NEAR(back.geometry.x0_mm, 12.5, 1e-9);
  EXPECT_NEAR(back.geometry.y0_mm, -3.0, 1e-9);
  EXPECT_NEAR(back.geometry.step_mm, 0.5, 1e-9);
  ASSERT_EQ(back.values.size(), f.values.size());
  for (std::size_t i = 0; i < f.values.size(); ++i)
    EXPECT_NEAR(back.values[i], f.values[i], 1e-6 * std::abs(f.values[i]));
  // Header: the corner cell, then x positions.
  const std::string text = read_file(p);
  EXPECT_EQ(text.rfind("y_mm\\x_mm,12.5,13,13.5,", 0), 0u) << text.substr(0, 60);
}

TEST(GridExport, RawFloat32RoundTripsWithItsSidecar) {
  const ScalarField f = sample_field();
  const fs::path p = temp("palp_field.f32");
  write_field_raw(p, f);
  EXPECT_EQ(fs::file_size(p), f.values.size() * 4);
  const nlohmann::json header = nlohmann::json::parse(read_file(raw_sidecar_path(p)));
  EXPECT_EQ(header.at("nx"), f.geometry.nx);
  EXPECT_EQ(header.at("ny"), f.geometry.ny);
  EXPECT_EQ(header.at("dtype"), "float32");
  EXPECT_EQ(header.at("units"), "N/mm");
  const ScalarField back = read_field_raw(p);
  EXPECT_EQ(back.geometry.nx, f.geometry.nx);
  EXPECT_DOUBLE_EQ(back.geometry.step_mm, f.geometry.step_mm);
  for (std::size_t i = 0; i < f.values.size(); ++i)
    EXPECT_FLOAT_EQ(static_cast<float>(back.values[i]), static_cast<float>(f.values[i]));
}

TEST(GridExport, GridCsvListsEveryPointWithItsState) {
  const FieldGeometry g{3, 2, 5.0, 6.0, 1.0};
  const std::vector<GridRecord> records = {
      {0, 0, 0.2, false}, {1, 0, 0.3, true}, {2, 0, 0.4, false}, {0, 1, 0.5, false}, {2, 1, 0.6, false}};
  const fs::path p = temp("palp_grid.csv");
  write_grid_csv(p, StiffnessGrid::from_records(g, records));
  std::istringstream lines(read_file(p));
  std::string line;
  std::vector<std::string> rows;
  while (std::getline(lines, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 7u);
  EXPECT_EQ(rows[0], "ix,iy,x_mm,y_mm,stiffness_n_per_mm,state");
  EXPECT_EQ(rows[1], "0,0,5,6,0.2,measured");
  EXPECT_EQ(rows[2].substr(0, 8), "1,0,6,6,");
  EXPECT_THAT(rows[2], HasSubstr(",flagged"));
  EXPECT_THAT(rows[5], HasSubstr(",missing"));  // (1, 1)
}

TEST(GridExport, ReadersNameTheBadFile) {
  const fs::path p = temp("palp_bad.csv");
  std::ofstream(p) << "y_mm\\x_mm,0,1\n0,1.0,abc\n";
  try {
    (void)read_field_csv(p);
    FAIL() << "bad CSV accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("palp_bad.csv"));
    EXPECT_THAT(std::string(e.what()), HasSubstr("line 2"));
  }
  EXPECT_THROW((void)read_field_csv(temp("palp_does_not_exist.csv")), std::runtime_error);
  const fs::path raw = temp("palp_short.f32");
  write_field_raw(raw, sample_field());
  fs::resize_file(raw, 100);
  EXPECT_THROW((void)read_field_raw(raw), std::runtime_error);
  EXPECT_THROW(write_field_csv("/nonexistent-dir/x.csv", sample_field()), std::runtime_error);
}

TEST(StiffnessMapPipeline, WritesImageAndDataFilesAndDescribesPeaks) {
  const ScalarField raw = testing::make_field(testing::three_bumps(3));
  std::vector<GridRecord> records;
  for (int iy = 0; iy < raw.geometry.ny; ++iy) {
    for (int ix = 0; ix < raw.geometry.nx; ++ix) records.push_back({ix, iy, raw.at(ix, iy), false});
  }
  const StiffnessMap map = build_stiffness_map(StiffnessGrid::from_records(raw.geometry, records));
  EXPECT_EQ(map.field.geometry.nx, 801);
  EXPECT_EQ(map.field.geometry.ny, 251);
  ASSERT_EQ(map.peaks.size(), 3u);

  const MapFiles files = write_map_files(map, temp("palp_scan_3.png"), HeatmapOptions{});
  EXPECT_EQ(files.field_csv.filename(), "palp_scan_3_map.csv");
  EXPECT_EQ(files.field_raw_header.filename(), "palp_scan_3_map.f32.json");
  for (const fs::path& p :
       {files.image, files.field_csv, files.grid_csv, files.field_raw, files.field_raw_header}) {
    EXPECT_TRUE(fs::exists(p)) << p;
  }
  EXPECT_FALSE(cv::imread(files.image.string()).empty());
  EXPECT_EQ(read_field_raw(files.field_raw).values.size(), map.field.values.size());

  const nlohmann::json peaks = map.peaks;
  ASSERT_TRUE(peaks.is_array());
  ASSERT_EQ(peaks.size(), 3u);
  for (const char* key :
       {"x_mm", "y_mm", "stiffness_n_per_mm", "prominence_n_per_mm", "area_mm2", "diameter_mm"}) {
    EXPECT_TRUE(peaks[0].contains(key)) << key;
  }
  EXPECT_DOUBLE_EQ(peaks[1].at("x_mm").get<double>(), map.peaks[1].x_mm);
  // Iso-lines only above the background unless asked otherwise.
  EXPECT_DOUBLE_EQ(*heatmap_options_for(map, HeatmapOptions{}).contour_min,
                   map.background.threshold_n_per_mm);
  HeatmapOptions all_lines;
  all_lines.contour_min = -1.0;
  EXPECT_DOUBLE_EQ(*heatmap_options_for(map, all_lines).contour_min, -1.0);
}

}  // namespace
}  // namespace palp::field
