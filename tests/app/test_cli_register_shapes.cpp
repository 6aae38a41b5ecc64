// `palpate register` and the scans that use it on samples the simulator turns on the carriage
// (simulator.phantom.yaw_deg, about the sample's corner) and curves (simulator.phantom.surface):
// the registration finds the turn, and the raster and continuous maps find the balls at their
// sample coordinates, within 0.5 mm and with no false peak. The procedures measure through the
// devices (the simulated operator sights the corners, as an operator would); only the test
// reads the simulator's truth.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "palp/core/notation.hpp"
#include "shaped_phantom.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using testing::read_fixture;
using testing::replace_once;
using testing::run_cli;
using testing::ScratchDir;
using testing::write_file;

using ::palp::testing::kShapedBalls;
using ::palp::testing::ShapedBall;

struct ShapeCase {
  const char* name;
  ::palp::testing::ShapedSample sample;
  const char* strategy;
};

// The paper's registered config on the shaped sample, its region the sample's [4, 36] x [4, 26].
std::string shape_config(const ShapeCase& c) {
  std::string text = read_fixture("paper_phantom_registered.toml");
  text = replace_once(text, "strategy = \"raster\"", std::string("strategy = \"") + c.strategy + "\"");
  text =
      replace_once(text, "origin_mm = [5, 5]\nsize_mm = [80, 25]", "origin_mm = [4, 4]\nsize_mm = [32, 22]");
  return ::palp::testing::with_shaped_phantom(text, c.sample);
}

// The registration's rotation: stage = R k + o with the stage moving opposite to the sample,
// so half a turn on top of the sample's yaw, in (-180, 180].
double expected_rotation_deg(double yaw_deg) {
  double r = std::fmod(yaw_deg + 180.0, 360.0);
  if (r > 180.0) r -= 360.0;
  if (r <= -180.0) r += 360.0;
  return r;
}

double angle_between_deg(double a, double b) {
  double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

// Registers the sample of `config` (turned by yaw_deg, its centre under the tip at MPos (50, 25)),
// scans it in its own coordinates, and checks the registration and the map's peaks.
void register_and_map(const std::string& name, const std::string& config, double yaw_deg) {
  ScratchDir dir;
  const std::string db = dir.file("r.db");
  const auto reg = run_cli({"register", "--config", config, "--db", db, "--json"});
  ASSERT_EQ(reg.code, 0) << reg.err;
  const json r = json::parse(reg.out);
  EXPECT_LT(angle_between_deg(r["rotation_deg"].get<double>(), expected_rotation_deg(yaw_deg)), 0.5)
      << reg.out;
  EXPECT_LT(r["rms_mm"].get<double>(), 0.3);
  // The stage over the corner: the tip's place less the corner's on the carriage.
  const auto centre = ::palp::testing::shaped_centre_turned_mm(yaw_deg);
  EXPECT_NEAR(r["origin_mm"][0].get<double>(), 50.0 + centre[0], 1.0) << reg.out;
  EXPECT_NEAR(r["origin_mm"][1].get<double>(), 25.0 + centre[1], 1.0) << reg.out;

  const auto scan =
      run_cli({"scan", "--config", config, "--db", db, "--map-out", dir.file("map.png"), "--quiet"});
  ASSERT_EQ(scan.code, 0) << scan.err;
  const auto show = run_cli({"show", "1", "--db", db, "--json"});
  ASSERT_EQ(show.code, 0) << show.err;
  const json s = json::parse(show.out);
  EXPECT_EQ(s["scan"]["coordinates"], "sample");
  ASSERT_FALSE(s["maps"].empty());
  ASSERT_EQ(s["maps"][0]["kind"], "stiffness");
  const json& peaks = s["maps"][0]["peaks"];
  const auto distance = [](const json& p, const ShapedBall& b) {
    return std::hypot(p["x_mm"].get<double>() - b.x_mm, p["y_mm"].get<double>() - b.y_mm);
  };
  // Every ball found within 0.5 mm; every peak within 3 mm of a ball (no false peak).
  double worst_mm = 0.0;
  for (const ShapedBall& b : kShapedBalls) {
    double nearest = 1e9;
    for (const auto& p : peaks) nearest = std::min(nearest, distance(p, b));
    EXPECT_LT(nearest, 0.5) << "ball at (" << b.x_mm << ", " << b.y_mm << "): " << peaks.dump();
    worst_mm = std::max(worst_mm, nearest);
  }
  for (const auto& p : peaks) {
    double nearest = 1e9;
    for (const ShapedBall& b : kShapedBalls) nearest = std::min(nearest, distance(p, b));
    EXPECT_LT(nearest, 3.0) << "a false peak: " << p.dump();
  }
  std::printf("%s: rotation %.3f deg, rms %.3f mm; %zu peaks, the balls' worst %.3f mm\n", name.c_str(),
              r["rotation_deg"].get<double>(), r["rms_mm"].get<double>(), peaks.size(), worst_mm);
}

class RegisterShapes : public ::testing::TestWithParam<ShapeCase> {};

TEST_P(RegisterShapes, RegistersTheTurnAndMapsTheBallsAtTheirSampleCoordinates) {
  const ShapeCase c = GetParam();
  ScratchDir dir;
  const std::string config = dir.file("shape.toml");
  write_file(config, shape_config(c));
  register_and_map(c.name, config, c.sample.yaw_deg);
}

// fixtures/curved_phantom.toml is the shaped sample as a dome of 60 mm turned by 8 degrees.
TEST(RegisterShapesFixture, TheCurvedPhantomRegistersAndMapsItsBalls) {
  register_and_map("curved_phantom.toml", ::palp::testing::fixture_path("curved_phantom.toml"), 8.0);
}

INSTANTIATE_TEST_SUITE_P(
    Samples, RegisterShapes,
    ::testing::Values(ShapeCase{"Yaw7Raster", {7.0, "plane", 60.0}, "raster"},
                      ShapeCase{"Yaw90Raster", {90.0, "plane", 60.0}, "raster"},
                      ShapeCase{"Yaw187Raster", {187.0, "plane", 60.0}, "raster"},
                      ShapeCase{"DomeYawm12Raster", {-12.0, "dome", 60.0}, "raster"},
                      ShapeCase{"CylinderYaw5Raster", {5.0, "cylinder", 50.0}, "raster"},
                      ShapeCase{"Yaw7Continuous", {7.0, "plane", 60.0}, "continuous"},
                      ShapeCase{"Yaw187Continuous", {187.0, "plane", 60.0}, "continuous"},
                      ShapeCase{"DomeYawm12Continuous", {-12.0, "dome", 60.0}, "continuous"},
                      ShapeCase{"CylinderYaw5Continuous", {5.0, "cylinder", 50.0}, "continuous"}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace palp::cli
