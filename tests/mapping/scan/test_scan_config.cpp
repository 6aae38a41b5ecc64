// The scan configuration: defaults, the fixtures, and every bad-config case.

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/rig/simulator_setup.hpp"
#include "palp/mapping/scan/adaptive_config.hpp"
#include "palp/mapping/scan/registration_lattice.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kFixtures = PALP_FIXTURES_DIR;

constexpr const char* kMinimal = R"(
[region]
origin_mm = [10, 10]
size_mm = [20, 10]
safe_z_mm = 20
)";

core::ConfigError expect_config_error(const std::string& text) {
  try {
    parse_scan_config(text, "test.toml");
  } catch (const core::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "expected ConfigError for:\n" << text;
  return core::ConfigError("", "");
}

TEST(ScanConfig, MinimalFileTakesDocumentedDefaults) {
  const ScanConfig c = parse_scan_config(kMinimal, "minimal");
  EXPECT_EQ(c.text, kMinimal);
  EXPECT_EQ(c.source, "minimal");
  EXPECT_TRUE(c.devices.simulated);
  EXPECT_EQ(c.devices.stage, "sim");
  ASSERT_NE(rig::simulated_world(c), nullptr);
  EXPECT_FALSE(c.simulator->from_table);
  EXPECT_DOUBLE_EQ(c.adaptive.seed_spacing_mm, default_adaptive_options().seed_spacing_mm);
  // Stage limits and load-cell calibration come from the simulated world.
  EXPECT_EQ(c.stage.max_mm, rig::simulated_world(c)->stage.max_mm);
  EXPECT_EQ(c.stage.acceleration_mm_per_s2, rig::simulated_world(c)->stage.acceleration_mm_per_s2);
  EXPECT_DOUBLE_EQ(c.loadcells.rate_hz, rig::simulated_world(c)->load_cells.rate_hz);
  EXPECT_EQ(c.geometry.stage_rpy_deg, rig::simulated_world(c)->robot.mount.rpy_deg);
  // Robot: Table II.
  EXPECT_DOUBLE_EQ(c.robot.parameters.length_m, 0.050);
  EXPECT_DOUBLE_EQ(c.robot.parameters.pitch_radius_m, 0.003);
  EXPECT_DOUBLE_EQ(c.robot.parameters.kappa, 1.0);
  EXPECT_FALSE(c.robot.configuration.has_value());  // auto
  EXPECT_DOUBLE_EQ(c.region.step_mm, 1.0);
  EXPECT_EQ(c.region.nx(), 21);
  EXPECT_EQ(c.region.ny(), 11);
  EXPECT_DOUBLE_EQ(c.probe.depth_mm, 0.5);
  EXPECT_DOUBLE_EQ(c.probe.clearance_mm, 2.0);
  EXPECT_DOUBLE_EQ(c.probe.approach_feed_mm_per_min, 60.0);
  EXPECT_DOUBLE_EQ(c.probe.contact_threshold_g, 5.0);
  EXPECT_DOUBLE_EQ(c.probe.settle_s, 0.2);
  EXPECT_EQ(c.probe.readings, 8);
  EXPECT_DOUBLE_EQ(c.probe.safety_force_limit_g, 500.0);
  EXPECT_EQ(c.probe.on_safety_limit, SafetyPolicy::kSkip);
  EXPECT_EQ(c.tare.policy, TarePolicy::kEveryRow);
  EXPECT_EQ(c.tare.readings, 16);
  EXPECT_EQ(c.scan.strategy, Strategy::kRaster);
  EXPECT_EQ(c.scan.operator_name, "");
  std::array<char, 256> host{};
  ASSERT_EQ(::gethostname(host.data(), host.size() - 1), 0);
  EXPECT_EQ(c.scan.rig, host.data()) << "a scan names the computer that ran it when [scan] rig is not set";
}

TEST(ScanConfig, DefaultContactNormalIsStageZInBaseFrame) {
  const ScanConfig c = parse_scan_config(kMinimal);
  const core::Vector3 expected = c.geometry.R_BS() * core::Vector3::UnitZ();
  EXPECT_NEAR((c.geometry.contact_normal_B - expected).norm(), 0.0, 1e-12);
  EXPECT_NEAR(c.geometry.contact_normal_B.norm(), 1.0, 1e-12);
  // The simulator's default mount (rpy [0, -90, 0]) turns stage +Z into base -X.
  EXPECT_NEAR(c.geometry.contact_normal_B.x(), -1.0, 1e-12);
}

TEST(ScanConfig, RotationIsYawPitchRollAboutFixedAxes) {
  rig::GeometryConfig g;
  g.stage_rpy_deg = {90.0, 0.0, 0.0};  // roll about x: y -> z
  EXPECT_NEAR((g.R_BS() * core::Vector3::UnitY() - core::Vector3::UnitZ()).norm(), 0.0, 1e-12);
  g.stage_rpy_deg = {0.0, 0.0, 90.0};  // yaw about z: x -> y
  EXPECT_NEAR((g.R_BS() * core::Vector3::UnitX() - core::Vector3::UnitY()).norm(), 0.0, 1e-12);
  g.stage_rpy_deg = {90.0, 0.0, 90.0};  // Rz Rx: y -> z first, z stays
  EXPECT_NEAR((g.R_BS() * core::Vector3::UnitY() - core::Vector3::UnitZ()).norm(), 0.0, 1e-12);
  g.stage_origin_mm = {1.0, -2.0, 3.0};
  EXPECT_NEAR((g.p_BS_B() - core::Vector3(0.001, -0.002, 0.003)).norm(), 0.0, 1e-15);
}

TEST(ScanConfig, ExplicitValuesAreRead) {
  const std::string text = std::string(kMinimal) + R"(
[robot]
length_mm = 55
kappa = 1.169
theta_c_deg = 15.21
[robot.configuration]
theta_deg = 60
delta_deg = -30
[geometry]
contact_normal = [0, 0, 2]
[probe]
depth_mm = 0.75
on_safety_limit = "abort"
readings = 4
[tare]
policy = "every_point"
[scan]
rig = "bench-3"
operator = "ada"
sample = "strip"
notes = "n"
strategy = "adaptive"
[adaptive]
budget_fraction = 0.25
seed_spacing_mm = 5
)";
  const ScanConfig c = parse_scan_config(text);
  EXPECT_DOUBLE_EQ(c.robot.parameters.length_m, 0.055);
  EXPECT_DOUBLE_EQ(c.robot.parameters.kappa, 1.169);
  EXPECT_NEAR(c.robot.parameters.theta_c_rad, core::deg_to_rad(15.21), 1e-15);
  ASSERT_TRUE(c.robot.configuration.has_value());
  EXPECT_NEAR(c.robot.configuration->theta_L_rad, core::deg_to_rad(60.0), 1e-15);
  EXPECT_NEAR(c.robot.configuration->delta_rad, core::deg_to_rad(-30.0), 1e-15);
  EXPECT_NEAR((c.geometry.contact_normal_B - core::Vector3::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(c.probe.depth_mm, 0.75);
  EXPECT_EQ(c.probe.on_safety_limit, SafetyPolicy::kAbort);
  EXPECT_EQ(c.probe.readings, 4);
  EXPECT_EQ(c.tare.policy, TarePolicy::kEveryPoint);
  EXPECT_EQ(c.scan.rig, "bench-3");
  EXPECT_EQ(c.scan.operator_name, "ada");
  EXPECT_EQ(c.scan.sample_name, "strip");
  EXPECT_EQ(c.scan.strategy, Strategy::kAdaptive);
  // Read once, at load, into the planner's options.
  EXPECT_DOUBLE_EQ(c.adaptive.budget_fraction, 0.25);
  EXPECT_DOUBLE_EQ(c.adaptive.seed_spacing_mm, 5.0);
}

TEST(ScanConfig, ConfigurationAutoStringIsAccepted) {
  const ScanConfig c = parse_scan_config(std::string(kMinimal) + "[robot]\nconfiguration = \"auto\"\n");
  EXPECT_FALSE(c.robot.configuration.has_value());
}

TEST(ScanConfig, RealDevicesNeedStageGeometryAndLoadCellsAndGetNoWorld) {
  const std::string text = std::string(kMinimal) + R"(
[devices]
stage = "serial:///dev/ttyUSB0?baud=115200"
actuators = "tcp://127.0.0.1:5024"
loadcells = "tcp://127.0.0.1:5025"
[stage]
min_mm = [0, 0, 0]
max_mm = [200, 100, 50]
max_rate_mm_per_min = [800, 800, 400]
acceleration_mm_per_s2 = [20, 20, 10]
[loadcells]
rate_hz = 10
gain_g_per_count = [0.25, 0.25, 0.25]
offset_counts = [100, -50, 3]
[geometry]
stage_rpy_deg = [0, -90, 0]
stage_origin_mm = [50, -40, -47]
)";
  const ScanConfig c = parse_scan_config(text);
  EXPECT_FALSE(c.devices.simulated);
  EXPECT_EQ(rig::simulated_world(c), nullptr);
  EXPECT_DOUBLE_EQ(c.stage.max_mm[0], 200.0);
  EXPECT_DOUBLE_EQ(c.stage.max_rate_mm_per_min[2], 400.0);
  EXPECT_DOUBLE_EQ(c.loadcells.rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(c.loadcells.offset_counts[1], -50.0);
  EXPECT_DOUBLE_EQ(c.geometry.stage_origin_mm[2], -47.0);
}

TEST(ScanConfig, TcpDevicesWithSimulatorTableTakeTheWorldsDefaults) {
  // Simulated servers over loopback TCP: the world in [simulator] describes the devices.
  const std::string text = std::string(kMinimal) + R"(
[devices]
stage = "tcp://127.0.0.1:5023"
actuators = "tcp://127.0.0.1:5024"
loadcells = "tcp://127.0.0.1:5025"
[simulator.stage]
max_mm = [120, 60, 40]
)";
  const ScanConfig c = parse_scan_config(text);
  EXPECT_FALSE(c.devices.simulated);
  ASSERT_NE(rig::simulated_world(c), nullptr);
  ASSERT_TRUE(c.simulator->from_table);
  EXPECT_DOUBLE_EQ(c.stage.max_mm[0], 120.0);
}

TEST(ScanConfig, GridCountToleratesFloatingPointSteps) {
  RegionConfig r;
  r.size_mm = {80.0, 25.0};
  r.step_mm = 0.1;
  EXPECT_EQ(r.nx(), 801);
  EXPECT_EQ(r.ny(), 251);
  r.step_mm = 3.0;  // 80 / 3 = 26.67: the last point stays inside the region
  EXPECT_EQ(r.nx(), 27);
  r.size_mm = {0.0, 0.0};
  EXPECT_EQ(r.nx(), 1);
}

TEST(ScanConfig, FixturesParseWithTheExpectedWorld) {
  for (const char* name : {"paper_phantom.toml", "uniform_phantom.toml", "tilted_phantom.toml"}) {
    SCOPED_TRACE(name);
    const ScanConfig c = load_scan_config(kFixtures / name);
    EXPECT_EQ(c.region.nx(), 81);
    EXPECT_EQ(c.region.ny(), 26);
    EXPECT_DOUBLE_EQ(c.probe.depth_mm, 0.5);
    EXPECT_TRUE(c.devices.simulated);
    ASSERT_NE(rig::simulated_world(c), nullptr);
    ASSERT_TRUE(c.robot.configuration.has_value());
    EXPECT_FALSE(c.text.empty());
  }
  const ScanConfig paper = load_scan_config(kFixtures / "paper_phantom.toml");
  ASSERT_EQ(rig::simulated_world(paper)->phantom.inclusions.size(), 3u);
  std::vector<double> diameters;
  for (const auto& b : rig::simulated_world(paper)->phantom.inclusions) {
    diameters.push_back(b.diameter_mm);
    EXPECT_DOUBLE_EQ(b.depth_mm, 0.5);
  }
  EXPECT_EQ(diameters, (std::vector<double>{6.34, 9.51, 12.69}));
  EXPECT_TRUE(
      rig::simulated_world(load_scan_config(kFixtures / "uniform_phantom.toml"))->phantom.inclusions.empty());
  const ScanConfig tilted = load_scan_config(kFixtures / "tilted_phantom.toml");
  EXPECT_EQ(rig::simulated_world(tilted)->phantom.inclusions.size(), 3u);
  EXPECT_GE(std::abs(rig::simulated_world(tilted)->phantom.tilt_x_deg), 2.0);
  EXPECT_LE(std::abs(rig::simulated_world(tilted)->phantom.tilt_x_deg), 5.0);
}

TEST(ScanConfig, UnreadableFileNamesThePath) {
  try {
    load_scan_config("/nonexistent/palpate.toml");
    FAIL() << "expected ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.key(), "/nonexistent/palpate.toml");
  }
}

TEST(ScanConfig, UnknownKeyIsNamedWithItsFullDottedPath) {
  const auto e = expect_config_error(std::string(kMinimal) +
                                     "[robot.configuration]\ntheta_deg = 60\ndelta_deg = 0\nphi_deg = 1\n");
  EXPECT_EQ(e.key(), "robot.configuration.phi_deg");
  EXPECT_EQ(e.reason(), "unknown key");
}

// A large simulated stage, so that only the grid-point bound limits the region.
std::string large_stage_region(int width_mm, int height_mm) {
  return "[region]\norigin_mm = [0, 0]\nsize_mm = [" + std::to_string(width_mm) + ", " +
         std::to_string(height_mm) + "]\nsafe_z_mm = 20\n[simulator.stage]\nmax_mm = [20000, 20000, 40]\n";
}

TEST(ScanConfig, GridPointsAreBoundedByTheDocumentedMaximum) {
  ASSERT_EQ(kMaxGridPoints, 4'000'000);
  // 2000 x 2000 points at 1 mm: exactly the maximum.
  const ScanConfig at_max = parse_scan_config(large_stage_region(1999, 1999));
  EXPECT_EQ(static_cast<long long>(at_max.region.nx()) * at_max.region.ny(), kMaxGridPoints);
  const auto over = expect_config_error(large_stage_region(2000, 1999));
  EXPECT_EQ(over.key(), "region.size_mm");
  EXPECT_THAT(over.reason(), HasSubstr("2001 x 2000 = 4002000 grid points, more than the maximum of 4000000"))
      << over.reason();
  // Counts whose product is beyond any int are refused, not wrapped around.
  const auto huge = expect_config_error(
      "[region]\norigin_mm = [0, 0]\nsize_mm = [99999, 99999]\nstep_mm = 0.05\nsafe_z_mm = 20\n"
      "[simulator.stage]\nmax_mm = [100000, 100000, 40]\n");
  EXPECT_EQ(huge.key(), "region.size_mm");
  EXPECT_THAT(huge.reason(), HasSubstr("more than the maximum"));
}

TEST(ScanConfig, MotionStepsBelowTheStageResolutionAreRefused) {
  ASSERT_DOUBLE_EQ(kStageResolutionMm, 0.001);
  for (const char* key : {"approach_step_mm", "depth_mm", "clearance_mm", "search_range_mm"}) {
    SCOPED_TRACE(key);
    const auto e = expect_config_error(std::string(kMinimal) + "[probe]\n" + key + " = 0.0009\n");
    EXPECT_EQ(e.key(), std::string("probe.") + key);
    EXPECT_THAT(e.reason(), HasSubstr("below the stage's resolution of 0.001 mm"));
  }
  // The resolution itself is a valid step.
  const ScanConfig c = parse_scan_config(std::string(kMinimal) + "[probe]\napproach_step_mm = 0.001\n");
  EXPECT_DOUBLE_EQ(c.probe.approach_step_mm, 0.001);
}

// The curve's contact target (stroke_feed.hpp): off unless asked, its slowest stroke no
// faster than its fastest.
TEST(ScanConfig, TheCurvesContactTargetAndItsSlowestFeed) {
  const ScanConfig off = parse_scan_config(std::string(kMinimal));
  EXPECT_EQ(off.probe.curve_contact_sigma_mm, 0.0);
  EXPECT_EQ(off.probe.curve_min_feed_mm_per_min, 3.0);
  const ScanConfig on = parse_scan_config(
      std::string(kMinimal) + "[probe]\ncurve_contact_sigma_mm = 0.015\ncurve_feed_mm_per_min = 2\n");
  EXPECT_EQ(on.probe.curve_contact_sigma_mm, 0.015);
  EXPECT_EQ(on.probe.curve_min_feed_mm_per_min, 2.0) << "min(3, curve_feed_mm_per_min)";
  const auto slow = expect_config_error(
      std::string(kMinimal) + "[probe]\ncurve_feed_mm_per_min = 20\ncurve_min_feed_mm_per_min = 30\n");
  EXPECT_EQ(slow.key(), "probe.curve_min_feed_mm_per_min");
  EXPECT_THAT(slow.reason(), HasSubstr("must be at most curve_feed_mm_per_min (20), got 30"));
  EXPECT_EQ(expect_config_error(std::string(kMinimal) + "[probe]\ncurve_contact_sigma_mm = -0.01\n").key(),
            "probe.curve_contact_sigma_mm");
}

TEST(ScanConfig, FeedsRatesAndClockFactorsHaveSaneRanges) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[probe]\napproach_feed_mm_per_min = 0.5\n", "probe.approach_feed_mm_per_min"},
      {"[loadcells]\nrate_hz = 0.5\n", "loadcells.rate_hz"},
      {"[simulator.load_cells]\nrate_hz = 0.5\n", "simulator.load_cells.rate_hz"},
      {"[simulator.clock]\nmode = \"scaled\"\nfactor = 0.0009\n", "simulator.clock.factor"},
      {"[simulator.clock]\nmode = \"scaled\"\nfactor = 2e6\n", "simulator.clock.factor"},
      {"[simulator.stage]\nmax_rate_mm_per_min = [3000, 3000, 200000]\n",
       "simulator.stage.max_rate_mm_per_min"},
      {"[simulator.stage]\nacceleration_mm_per_s2 = [0.5, 200, 100]\n",
       "simulator.stage.acceleration_mm_per_s2"},
      {"[simulator.stage]\nhoming_feed_mm_per_min = 0.5\n", "simulator.stage.homing_feed_mm_per_min"},
      {"[simulator.actuators]\nmin_mm = [-1e6, -6, -6]\n", "simulator.actuators.min_mm"},
      // Values that would turn the simulated readings into NaN.
      {"[simulator.noise]\ndrift_period_s = 1e-300\n", "simulator.noise.drift_period_s"},
      {"[simulator.phantom]\nfriction_velocity_mm_per_s = 1e-300\n",
       "simulator.phantom.friction_velocity_mm_per_s"},
      {"[simulator.phantom.modulus_field]\ncorrelation_mm = 1e-310\n",
       "simulator.phantom.modulus_field.correlation_mm"},
  };
  for (const auto& [table, key] : cases) {
    SCOPED_TRACE(table);
    EXPECT_EQ(expect_config_error(std::string(kMinimal) + table).key(), key);
  }
  // The ends of the ranges are valid.
  const ScanConfig c =
      parse_scan_config(std::string(kMinimal) +
                        "[probe]\napproach_feed_mm_per_min = 1\n[loadcells]\nrate_hz = 1000\n"
                        "[simulator.clock]\nmode = \"scaled\"\nfactor = 0.001\n");
  EXPECT_DOUBLE_EQ(c.probe.approach_feed_mm_per_min, 1.0);
  EXPECT_DOUBLE_EQ(c.loadcells.rate_hz, 1000.0);
  EXPECT_DOUBLE_EQ(rig::simulated_world(c)->clock.factor, 0.001);
}

TEST(ScanConfig, ScanStringsRefuseControlCharacters) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"operator = \"a\\u0000b\"", "scan.operator"},
      {"sample = \"a\\u001bb\"", "scan.sample"},
      {"sample = \"tab\\there\"", "scan.sample"},
      {"operator = \"a\\nb\"", "scan.operator"},
      {"notes = \"a\\u007fb\"", "scan.notes"},
      {"notes = \"a\\u0085b\"", "scan.notes"},  // C1 control (NEL)
      {"notes = \"a\\rb\"", "scan.notes"},
      {"rig = \"a\\u001bb\"", "scan.rig"},
  };
  for (const auto& [line, key] : bad) {
    SCOPED_TRACE(line);
    const auto e = expect_config_error(std::string(kMinimal) + "[scan]\n" + line + "\n");
    EXPECT_EQ(e.key(), key);
    EXPECT_THAT(e.reason(), HasSubstr("control character"));
  }
  // Notes may hold tabs and lines; any printable text (UTF-8 included) is fine everywhere.
  const ScanConfig c = parse_scan_config(std::string(kMinimal) +
                                         "[scan]\noperator = \"Zoë Ångström\"\nnotes = \"a\\tb\\nc\"\n");
  EXPECT_EQ(c.scan.operator_name, "Zoë Ångström");
  EXPECT_EQ(c.scan.notes, "a\tb\nc");
}

TEST(ScanConfig, AnEmptyRigNameIsRefused) {
  const auto e = expect_config_error(std::string(kMinimal) + "[scan]\nrig = \"\"\n");
  EXPECT_EQ(e.key(), "scan.rig");
  EXPECT_THAT(e.reason(), HasSubstr("must not be empty"));
}

TEST(ScanConfig, AnArrayOfOneElementIsCountedInTheSingular) {
  const auto e = expect_config_error("[region]\norigin_mm = [1]\nsize_mm = [2, 2]\nsafe_z_mm = 20\n");
  EXPECT_EQ(e.key(), "region.origin_mm");
  EXPECT_EQ(e.reason(), "must be an array of 2 numbers, got 1 element");
}

// Every file in fixtures/bad_configs starts with "# expect: KEY | REASON FRAGMENT".
struct BadCase {
  fs::path path;
  std::string key;
  std::string reason;
};

std::vector<BadCase> bad_cases() {
  std::vector<BadCase> cases;
  for (const auto& entry : fs::directory_iterator(kFixtures / "bad_configs")) {
    if (entry.path().extension() != ".toml") continue;
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    const std::string tag = "# expect: ";
    EXPECT_EQ(first.rfind(tag, 0), 0u) << entry.path() << " lacks an expect line";
    const std::string rest = first.substr(std::min(first.size(), tag.size()));
    const auto bar = rest.find(" | ");
    EXPECT_NE(bar, std::string::npos) << entry.path();
    cases.push_back(
        {entry.path(), rest.substr(0, bar), bar == std::string::npos ? "" : rest.substr(bar + 3)});
  }
  std::sort(cases.begin(), cases.end(), [](const BadCase& a, const BadCase& b) { return a.path < b.path; });
  return cases;
}

TEST(ScanConfig, EveryBadConfigFixtureFailsWithItsKeyAndReason) {
  const auto cases = bad_cases();
  ASSERT_GE(cases.size(), 35u);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.path.filename().string());
    try {
      load_scan_config(c.path);
      ADD_FAILURE() << "no ConfigError";
    } catch (const core::ConfigError& e) {
      // Syntax errors are keyed by "<path>:<line>:<column>".
      const std::string& key = e.key();
      const bool key_ok = key == c.key || (key.size() > c.key.size() &&
                                           key.compare(key.size() - c.key.size(), c.key.size(), c.key) == 0 &&
                                           key[key.size() - c.key.size() - 1] == '/');
      EXPECT_TRUE(key_ok) << "key '" << key << "', expected '" << c.key << "' (" << e.what() << ")";
      EXPECT_THAT(e.reason(), HasSubstr(c.reason))
          << "reason '" << e.reason() << "' lacks '" << c.reason << "'";
    }
  }
}

TEST(ScanConfig, StageResetOnConnectIsOffByDefaultAndABoolean) {
  EXPECT_FALSE(parse_scan_config(kMinimal).devices.stage_reset_on_connect);
  // Allowed with the simulated stage too: it is how the driver connects, not a limit.
  const ScanConfig on = parse_scan_config(std::string(kMinimal) + "[stage]\nreset_on_connect = true\n");
  EXPECT_TRUE(on.devices.stage_reset_on_connect);
  EXPECT_EQ(on.stage.max_mm, rig::simulated_world(on)->stage.max_mm);
  const ScanConfig off = parse_scan_config(std::string(kMinimal) + "[stage]\nreset_on_connect = false\n");
  EXPECT_FALSE(off.devices.stage_reset_on_connect);
  for (const char* bad : {"\"yes\"", "1", "[true]"}) {
    const auto e = expect_config_error(std::string(kMinimal) + "[stage]\nreset_on_connect = " + bad + "\n");
    EXPECT_EQ(e.key(), "stage.reset_on_connect") << bad;
  }
  // The simulated stage's limits still come from [simulator.stage] only, named by key.
  const auto limit = expect_config_error(
      std::string(kMinimal) + "[stage]\nreset_on_connect = true\nmax_rate_mm_per_min = [1, 1, 1]\n");
  EXPECT_EQ(limit.key(), "stage.max_rate_mm_per_min");
  const auto unknown = expect_config_error(std::string(kMinimal) + "[stage]\nreset_on_conect = true\n");
  EXPECT_EQ(unknown.key(), "stage.reset_on_conect");
}

TEST(ScanConfig, MaxHoldIsBoundedSeconds) {
  EXPECT_DOUBLE_EQ(parse_scan_config(kMinimal).scan.max_hold_s, 300.0);
  EXPECT_DOUBLE_EQ(parse_scan_config(std::string(kMinimal) + "[scan]\nmax_hold_s = 0\n").scan.max_hold_s,
                   0.0);
  EXPECT_DOUBLE_EQ(parse_scan_config(std::string(kMinimal) + "[scan]\nmax_hold_s = 86400\n").scan.max_hold_s,
                   86400.0);
  for (const char* bad : {"-1", "86401", "1e300", "nan", "\"long\""}) {
    const auto e = expect_config_error(std::string(kMinimal) + "[scan]\nmax_hold_s = " + bad + "\n");
    EXPECT_EQ(e.key(), "scan.max_hold_s") << bad;
  }
}

TEST(ScanConfig, ContinuousStrategyAndItsKeys) {
  const ScanConfig plain = parse_scan_config(kMinimal);
  EXPECT_EQ(plain.scan.strategy, Strategy::kRaster);
  EXPECT_DOUBLE_EQ(plain.continuous.speed_mm_per_s, 38.0);
  EXPECT_TRUE(plain.continuous.adaptive_registration);
  EXPECT_DOUBLE_EQ(plain.continuous.bin_mm, 0.5);
  EXPECT_DOUBLE_EQ(plain.continuous.registration_step_mm, 10.0);
  EXPECT_DOUBLE_EQ(plain.continuous.max_depth_error_mm, 0.05);
  const ScanConfig c = parse_scan_config(std::string(kMinimal) +
                                         "[scan]\nstrategy = \"continuous\"\n"
                                         "[continuous]\nspeed_mm_per_s = 5\nbin_mm = 1\n"
                                         "registration_step_mm = 4\nmax_depth_error_mm = 0.02\n"
                                         "tare_interval_s = 0\ntare_readings = 128\n");
  EXPECT_EQ(c.scan.strategy, Strategy::kContinuous);
  EXPECT_STREQ(to_string(c.scan.strategy), "continuous");
  EXPECT_DOUBLE_EQ(c.continuous.speed_mm_per_s, 5.0);
  EXPECT_DOUBLE_EQ(c.continuous.bin_mm, 1.0);
  EXPECT_DOUBLE_EQ(c.continuous.registration_step_mm, 4.0);
  EXPECT_DOUBLE_EQ(c.continuous.max_depth_error_mm, 0.02);
  EXPECT_DOUBLE_EQ(c.continuous.tare_interval_s, 0.0);
  EXPECT_EQ(c.continuous.tare_readings, 128);
  // A grid finer than the default bin gets the step as its bin.
  const ScanConfig fine = parse_scan_config(
      std::string(kMinimal).replace(std::string(kMinimal).find("safe_z_mm"), 0, "step_mm = 0.2\n"));
  EXPECT_DOUBLE_EQ(fine.continuous.bin_mm, 0.2);
  const std::vector<std::pair<std::string, std::string>> bad = {{"speed_mm_per_s", "0"},
                                                                {"speed_mm_per_s", "101"},
                                                                {"speed_mm_per_s", "nan"},
                                                                {"bin_mm", "0"},
                                                                {"bin_mm", "1.5"},
                                                                {"registration_step_mm", "0.4"},
                                                                {"registration_step_mm", "201"},
                                                                {"max_depth_error_mm", "0"},
                                                                {"max_depth_error_mm", "6"},
                                                                {"speed_mm_per_s", "\"fast\""}};
  for (const auto& [key, value] : bad) {
    std::string text = std::string(kMinimal) + "[continuous]\n";
    text += key;
    text += " = ";
    text += value;
    text += "\n";
    const auto e = expect_config_error(text);
    EXPECT_EQ(e.key(), "continuous." + key) << value;
  }
  EXPECT_EQ(expect_config_error(std::string(kMinimal) + "[continuous]\nspeed = 5\n").key(),
            "continuous.speed");
  EXPECT_EQ(expect_config_error(std::string(kMinimal) + "[scan]\nstrategy = \"sliding\"\n").key(),
            "scan.strategy");
}

using ::palp::testing::read_file;

TEST(ScanConfig, ARegistrationLatticeOverTheMaximumIsRefusedWithItsSize) {
  // The paper's phantom (80 x 25 mm) at 0.5 mm: 161 x 51 = 8,211 contact searches.
  std::string text = read_file(kFixtures / "paper_phantom.toml");
  text += "\n[continuous]\nregistration_step_mm = 0.5\n";
  // A raster scan does not register: its region is bounded by region.size_mm alone.
  EXPECT_NO_THROW(parse_scan_config(text));
  text.replace(text.find("strategy = \"raster\""), std::string("strategy = \"raster\"").size(),
               "strategy = \"continuous\"");
  const auto e = expect_config_error(text);
  EXPECT_EQ(e.key(), "continuous.registration_step_mm");
  EXPECT_THAT(e.what(), ::testing::HasSubstr("8211 points (161 x 51)"));
  EXPECT_THAT(e.what(), ::testing::HasSubstr("more than the 2500 allowed"));
  EXPECT_THAT(e.what(), ::testing::HasSubstr("got 0.5"));
  // The step it names is accepted, and gives at most the maximum.
  const std::string what = e.what();
  const auto at = what.find("at least ") + std::string("at least ").size();
  const double suggested = std::stod(what.substr(at));
  EXPECT_GT(suggested, 0.5);
  std::string fits = text.substr(0, text.find("\n[continuous]"));
  fits += "\n[continuous]\nregistration_step_mm = " + std::to_string(suggested) + "\n";
  const ScanConfig c = parse_scan_config(fits);
  EXPECT_LE(registration_lattice_points(c.region.size_mm, c.continuous.registration_step_mm),
            kMaxRegistrationPoints);
  EXPECT_GT(registration_lattice_points(c.region.size_mm, suggested - 0.1), kMaxRegistrationPoints)
      << "the step named is the smallest to 0.1 mm";
  // 1 mm over the phantom (2,106 points, as many as its raster) is within the bound.
  std::string one_mm = read_file(kFixtures / "paper_phantom.toml");
  one_mm += "\n[continuous]\nregistration_step_mm = 1\n";
  EXPECT_EQ(registration_lattice_points(parse_scan_config(one_mm).region.size_mm, 1.0), 2106);
}

}  // namespace
}  // namespace palp::scan
