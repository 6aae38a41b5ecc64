// Jogs from the rig panel against the simulator, through its devices only: a jog watches the
// sensed tip force and stops at probe.jog_force_limit_g, a retract always runs, and the forces
// a jog senses are pushed on /api/live while it moves.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "fixtures.hpp"
#include "http_client.hpp"
#include "palp/console/server.hpp"
#include "palp/core/notation.hpp"
#include "scratch_dir.hpp"
#include "wait_until.hpp"

namespace palp::console {
namespace {

using nlohmann::json;
using namespace palp::console::testing;
using palp::testing::ScratchDir;
using ::testing::HasSubstr;

using ::palp::testing::read_fixture;

ServerOptions options_for(const ScratchDir& dir) {
  ServerOptions o;
  o.db_path = dir.file("console.db");
  o.listen = {"127.0.0.1", 0};
  o.software_version = "test";
  return o;
}

json wait_for_complete(std::uint16_t port, std::int64_t id) {
  json scan;
  const bool completed = ::palp::testing::wait_until(
      [&] {
        const Reply r = get(port, "/api/scans/" + std::to_string(id));
        if (r.status != 200) return false;
        scan = json::parse(r.body);
        return scan["scan"]["status"] == "complete" && !scan["maps"].empty();
      },
      std::chrono::seconds(120), std::chrono::milliseconds(50));
  if (!completed) ADD_FAILURE() << "scan " << id << " never completed: " << scan.dump();
  return scan;
}

// Polls GET /api/rig until the rig is idle with a known position (its devices are open).
json wait_for_idle_rig(std::uint16_t port) {
  json rig;
  const bool idle = ::palp::testing::wait_until([&] {
    rig = json::parse(get(port, "/api/rig").body);
    const json& p = rig["position_mm"];
    return rig["state"] == "idle" && rig["scan_id"].is_null() && p.is_array() &&
           std::all_of(p.begin(), p.end(), [](const json& v) { return v.is_number(); });
  });
  if (!idle) ADD_FAILURE() << "the rig never became idle: " << rig.dump();
  return rig;
}

Reply jog(std::uint16_t port, double x_mm, double y_mm, double z_mm) {
  const json body = {{"x_mm", x_mm}, {"y_mm", y_mm}, {"z_mm", z_mm}, {"feed_mm_per_min", 600}};
  return post(port, "/api/rig/jog", body.dump(), as_client("A"));
}

// The contact the scan found at stage (x, y): the console's own sensing, not the simulator's.
double contact_z_at(std::uint16_t port, std::int64_t id, double x_mm, double y_mm) {
  const json s = json::parse(get(port, "/api/scans/" + std::to_string(id) + "/samples?format=json").body);
  const auto& columns = s["columns"];
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) - columns.begin());
  };
  for (const auto& row : s["samples"]) {
    const auto value = [&](const std::string& name) {
      return row.is_array() ? row[column(name)] : row[name];
    };
    if (std::abs(value("x_mm").get<double>() - x_mm) < 1e-6 &&
        std::abs(value("y_mm").get<double>() - y_mm) < 1e-6)
      return value("contact_z_mm").get<double>();
  }
  ADD_FAILURE() << "no sample at (" << x_mm << ", " << y_mm << ")";
  return NAN;
}

// The numbers of fixtures/test_one_ball.toml the bounds below follow from.
constexpr double kJogLimitG = 100.0;          // probe.jog_force_limit_g by default: min(100, 400 / 2)
constexpr double kApproachMmPerS = 2.0;       // probe.approach_feed_mm_per_min = 120: a jog's +Z feed
constexpr double kDecelerationMmPerS2 = 100;  // simulator.stage.acceleration_mm_per_s2 (Z)
constexpr double kModulusKpa = 90.0;          // simulator.phantom.youngs_modulus_kpa
constexpr double kModulusRelativeStd = 0.03;  // ... .modulus_field.relative_std
constexpr double kPoisson = 0.5;
constexpr double kTipRadiusMm = 1.5;  // the simulator's default tip sphere
// simulator.noise.load_cell_g = 10: uniform +-10 g a reading, std 5.8 g; a mean of 4 has std
// 2.9 g a channel, 8.7 g at 3 std, and the force sensed at theta_L = 60 deg is within about
// twice that.
constexpr double kForceNoiseG = 20.0;

// How far the stage travels after the force's mean passes the limit: the board's latency
// (20 ms), the lag of the mean of 4 readings at 80 Hz (1.5 periods, 19 ms), one more reading
// (12.5 ms) and the halt's status poll (20 ms), at the +Z feed, then the deceleration v^2 / 2a.
// 72 ms at 2 mm/s and 0.02 mm: 0.16 mm, taken as 0.25 mm.
constexpr double kOvershootMm = 0.25;

// Hertz depth of a 1.5 mm sphere pressed with force F into a half-space of modulus E:
// F = 4/3 E* sqrt(R) d^1.5, E* = E / (1 - nu^2). The thin-layer factor (>= 1) only stiffens.
double hertz_depth_mm(double force_g, double modulus_kpa) {
  const double e_star_pa = modulus_kpa * 1e3 / (1.0 - kPoisson * kPoisson);
  const double r_m = kTipRadiusMm * 1e-3;
  return 1e3 *
         std::pow(3.0 * core::grams_to_newtons(force_g) / (4.0 * e_star_pa * std::sqrt(r_m)), 2.0 / 3.0);
}

TEST(SecJogForce, RepeatedZJogsIntoTheSampleStopAtTheForceLimitAndARetractStillRuns) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  // A scan first: it finds where the surface is (and leaves the robot at its probing
  // configuration, theta_L = 60 deg).
  const Reply started = post(port, "/api/scans", read_fixture("test_one_ball.toml"), as_client("A"));
  ASSERT_EQ(started.status, 201) << started.body;
  const std::int64_t id = json::parse(started.body)["id"];
  wait_for_complete(port, id);
  // Background, 7 mm from the ball (grid point (5, 0)).
  const double x_mm = 81.0, y_mm = 18.5;
  const double contact_z_mm = contact_z_at(port, id, x_mm, y_mm);
  ASSERT_TRUE(std::isfinite(contact_z_mm));

  LiveSocket live(port);
  json rig = wait_for_idle_rig(port);
  // Clear of the sample (region.safe_z_mm = 22), then over the point.
  ASSERT_EQ(jog(port, 0, 0, 20.0 - rig["position_mm"][2].get<double>()).status, 200);
  rig = wait_for_idle_rig(port);
  const Reply over =
      jog(port, x_mm - rig["position_mm"][0].get<double>(), y_mm - rig["position_mm"][1].get<double>(), 0);
  ASSERT_EQ(over.status, 200) << over.body;

  // The sensed force at a stop stays within the limit plus what the stage travels after
  // seeing it, on the stiffest plausible background (E0 (1 + 5 std), thin-layer factor up to
  // 1.2 at 15 mm: the Hertz slope 1.5 F / d, about 63 g/mm at 100 g), plus the noise of a
  // mean of 4 readings (kForceNoiseG).
  const double stiff_depth_mm = hertz_depth_mm(kJogLimitG, kModulusKpa * (1 + 5 * kModulusRelativeStd) * 1.2);
  const double slope_g_per_mm = 1.5 * kJogLimitG / stiff_depth_mm;
  const double margin_g = slope_g_per_mm * kOvershootMm + kForceNoiseG;
  const double bound_g = kJogLimitG + margin_g;
  // The scan's contact lies at or past the surface, so the stage can stand at most the depth
  // the softest plausible background (E0 (1 - 5 std), no thin-layer factor) takes to give
  // that force past it.
  const double deepest_z_mm =
      contact_z_mm + hertz_depth_mm(bound_g, kModulusKpa * (1 - 5 * kModulusRelativeStd));

  int stopped = 0;
  double last_z_mm = 20.0;
  for (int i = 0; i < 10; ++i) {
    const Reply r = jog(port, 0, 0, i < 2 ? 2.0 : 1.0);
    const json j = json::parse(r.body);
    // The rig's status in the answer: the force sensed standing at the end, and where.
    ASSERT_TRUE(j["tip_force_n"].is_number()) << r.body;
    const double force_g = core::newtons_to_grams(j["tip_force_n"].get<double>());
    last_z_mm = j["position_mm"][2].get<double>();
    EXPECT_LE(force_g, bound_g) << r.body;
    if (r.status == 409) {
      ++stopped;
      EXPECT_EQ(j["key"], "probe.jog_force_limit_g") << r.body;
      EXPECT_EQ(j["jog"]["end"], "force limit") << r.body;
      EXPECT_THAT(j["error"].get<std::string>(), HasSubstr("force limit"));
      EXPECT_THAT(j["error"].get<std::string>(), HasSubstr("at stage ("));
      EXPECT_NEAR(j["jog"]["position_mm"][2].get<double>(), last_z_mm, 1e-3) << r.body;
    } else {
      EXPECT_EQ(r.status, 200) << r.body;
    }
  }
  EXPECT_GE(stopped, 1) << "no jog was stopped by the force limit";
  EXPECT_LT(last_z_mm, deepest_z_mm) << "contact at " << contact_z_mm << " mm";
  const json at_stop = wait_for_idle_rig(port);
  EXPECT_LT(at_stop["position_mm"][2].get<double>(), deepest_z_mm) << at_stop.dump();

  // At the limit a retract still runs, and takes the force off.
  const Reply back = jog(port, 0, 0, -2.0);
  ASSERT_EQ(back.status, 200) << back.body;
  EXPECT_LT(json::parse(back.body)["tip_force_n"].get<double>(), core::grams_to_newtons(kJogLimitG))
      << back.body;

  // The live socket carried the forces the jogs sensed while the stage moved, rising into
  // the sample.
  double live_peak_g = 0.0;
  int moving_readings = 0;
  while (live_peak_g < kJogLimitG * 0.5) {
    const auto m = live.read(std::chrono::seconds(10));
    ASSERT_TRUE(m.has_value()) << "no rig message with a force near the limit";
    const json j = json::parse(*m);
    if (j["type"] != "rig") continue;
    for (const auto& reading : j["readings"]) {
      if (!reading["moving"].get<bool>()) continue;
      ++moving_readings;
      live_peak_g = std::max(live_peak_g, core::newtons_to_grams(reading["tip_force_n"].get<double>()));
    }
  }
  EXPECT_GT(moving_readings, 0);
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// On a simulator running in real time the forces reach the page while the stage still moves:
// a rig message with a moving reading comes before the jog's answer. The robot starts straight,
// and this configuration's contact normal is along its axis, where a push cannot be sensed: the
// jog, clear of the sample, first takes the probing configuration (theta_L = 60 deg).
TEST(SecJogForce, TheForcesOfAJogArePushedLiveWhileTheStageMoves) {
  ScratchDir dir;
  std::string config = read_fixture("test_one_ball.toml");
  const std::string instant = "mode = \"instant\"";
  ASSERT_THAT(config, HasSubstr(instant));
  config.replace(config.find(instant), instant.size(), "mode = \"realtime\"");
  config += "\n[geometry]\ncontact_normal = [0, 0, 1]\n";
  write_file(dir.file("rig.toml"), config);
  ServerOptions o = options_for(dir);
  o.rig_config_path = dir.file("rig.toml");
  Server server(o);
  const auto port = server.port();
  const json rig = wait_for_idle_rig(port);
  EXPECT_NEAR(rig["configuration_deg"]["theta_L"].get<double>(), 90.0, 1.0) << rig.dump();

  LiveSocket live(port);
  std::atomic<bool> answered{false};
  Reply answer;
  std::thread jogging([&] {
    answer = jog(port, 0, 0, 2.0);  // 1 s at the approach feed, in the air (safe_z_mm = 22)
    answered.store(true);
  });
  bool moving_before_answer = false;
  while (!moving_before_answer) {
    const auto m = live.read(std::chrono::seconds(20));
    if (!m) break;
    const json j = json::parse(*m);
    if (j["type"] != "rig") continue;
    for (const auto& reading : j["readings"]) {
      if (reading["moving"].get<bool>() && reading["tip_force_n"].is_number() && !answered.load())
        moving_before_answer = true;
    }
  }
  jogging.join();
  EXPECT_TRUE(moving_before_answer) << "no force reached the live socket while the jog ran";
  ASSERT_EQ(answer.status, 200) << answer.body;
  const json after = json::parse(answer.body);
  EXPECT_NEAR(after["configuration_deg"]["theta_L"].get<double>(), 60.0, 1.0) << answer.body;
  EXPECT_EQ(after["jog"]["end"], "done") << answer.body;
}

}  // namespace
}  // namespace palp::console
