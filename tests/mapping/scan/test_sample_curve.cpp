// Which sample a click on a map picks (pick_sample), and the columns of one sample's curve.

#include <gtest/gtest.h>

#include <vector>

#include "palp/mapping/scan/maps/sample_curve.hpp"
#include "palp/mapping/scan/maps/scan_export.hpp"

namespace palp::scan {
namespace {

storage::SampleRecord sample_at(int ix, int iy, double x_mm, double y_mm, std::int64_t order) {
  storage::SampleRecord s;
  s.ix = ix;
  s.iy = iy;
  s.x_mm = x_mm;
  s.y_mm = y_mm;
  s.probe_order = order;
  return s;
}

TEST(PickSample, APointPicksTheNearestSampleAndAGridIndexItsOwn) {
  const std::vector<storage::SampleRecord> samples = {
      sample_at(0, 0, 10.0, 10.0, 0), sample_at(1, 0, 11.0, 10.0, 1), sample_at(0, 1, 10.0, 11.0, 2),
      sample_at(1, 1, storage::kMissing, storage::kMissing, 3)};
  EXPECT_EQ(pick_sample(samples, PointMm{10.9, 10.2}), 1u);
  EXPECT_EQ(pick_sample(samples, PointMm{9.0, 12.0}), 2u);
  EXPECT_EQ(pick_sample(samples, PointMm{11.0, 11.0}), 2u) << "equally near: the last probed of them";
  EXPECT_EQ(pick_sample(samples, storage::GridIndex{1, 1}), 3u) << "a grid index needs no position";
  EXPECT_EQ(pick_sample(samples, storage::GridIndex{2, 0}), std::nullopt);
  EXPECT_EQ(pick_sample({}, PointMm{0.0, 0.0}), std::nullopt);
}

TEST(PickSample, APointProbedAgainPicksItsLastProbe) {
  const std::vector<storage::SampleRecord> samples = {sample_at(0, 0, 10.0, 10.0, 0),
                                                      sample_at(0, 0, 10.0, 10.0, 1)};
  EXPECT_EQ(pick_sample(samples, storage::GridIndex{0, 0}), 1u);
  EXPECT_EQ(pick_sample(samples, PointMm{10.0, 10.0}), 1u);
}

TEST(CurveReadingColumns, AreTheExportsReadingColumnsWithTheIndentationFromTheContact) {
  std::vector<std::string> names;
  for (const CurveColumn& c : curve_reading_columns()) names.emplace_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"time_s", "stage_z_mm", "indentation_mm", "tau_1_g", "tau_2_g",
                                             "tau_3_g", "normal_force_n"}));
  storage::ScanCurveReading r;
  r.contact_z_mm = 24.25;
  r.reading.stage_z_mm = 24.75;
  r.reading.time_s = 3.5;
  const nlohmann::json rows = curve_rows(curve_reading_columns(), {r});
  EXPECT_EQ(rows[0]["indentation_mm"], 0.5);
  EXPECT_EQ(rows[0]["stage_z_mm"], 24.75);
  EXPECT_EQ(rows[0]["time_s"], 3.5);
  r.contact_z_mm = storage::kMissing;
  EXPECT_TRUE(curve_rows(curve_reading_columns(), {r})[0]["indentation_mm"].is_null())
      << "no contact, no indentation";
}

}  // namespace
}  // namespace palp::scan
