// The rig's configuration: read once from the parsed file, "sim" resolved and mixing refused
// here, the simulated world and its faults read once, and the key lists that drive the
// readers and the reference.

#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "key_defaults.hpp"
#include "palp/config/document.hpp"
#include "palp/config/key_list.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/rig/rig_config.hpp"
#include "palp/mapping/rig/simulator_setup.hpp"

namespace palp::rig {
namespace {

RigConfig read(const std::string& text) { return read_rig_config(config::parse_toml(text, "rig.toml")); }

std::string error_of(const std::string& text) {
  try {
    (void)read(text);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RigConfig, AFileWithoutDevicesIsTheSimulatorWithTheDefaultWorld) {
  const RigConfig c = read("");
  EXPECT_TRUE(c.devices.simulated);
  EXPECT_FALSE(c.devices.named);
  ASSERT_NE(c.simulator, nullptr);
  EXPECT_FALSE(c.simulator->from_table);
  ASSERT_NE(simulated_world(c), nullptr);
  EXPECT_EQ(c.stage.max_mm, simulated_world(c)->stage.max_mm);
  EXPECT_EQ(c.geometry.stage_rpy_deg, simulated_world(c)->robot.mount.rpy_deg);
}

TEST(RigConfig, TheSimulatorTableIsReadOnceWithItsFaults) {
  const RigConfig c = read(R"(
[simulator]
seed = 7
[simulator.stage]
max_mm = [120, 60, 40]
[simulator.faults.stage]
drop_after_lines = 5
)");
  ASSERT_NE(c.simulator, nullptr);
  EXPECT_TRUE(c.simulator->from_table);
  EXPECT_EQ(c.simulator->config.world.seed, 7u);
  EXPECT_EQ(c.simulator->config.faults.stage.drop_after_lines, 5u);
  EXPECT_DOUBLE_EQ(c.stage.max_mm[0], 120.0);  // the stage's travel is the world's
  EXPECT_EQ(simulator_config(c).faults.stage.drop_after_lines, 5u);
}

TEST(RigConfig, RealDevicesHaveNoSimulator) {
  const RigConfig c = read(R"(
[devices]
stage = "tcp://127.0.0.1:5023"
actuators = "tcp://127.0.0.1:5024"
loadcells = "serial:///dev/ttyUSB0"
[stage]
min_mm = [0, 0, 0]
max_mm = [100, 50, 40]
[loadcells]
gain_g_per_count = [1, 1, 1]
offset_counts = [0, 0, 0]
[geometry]
stage_rpy_deg = [0, -90, 0]
stage_origin_mm = [50, -40, -47]
)");
  EXPECT_FALSE(c.devices.simulated);
  EXPECT_EQ(c.simulator, nullptr);
  EXPECT_EQ(simulated_world(c), nullptr);
}

TEST(RigConfig, MixingSimulatedAndRealDevicesIsRefusedOnce) {
  EXPECT_EQ(error_of("[devices]\nstage = \"tcp://127.0.0.1:5023\"\n"),
            "devices.stage: cannot mix real devices with the in-process simulator: name all three devices, "
            "or none");
  EXPECT_TRUE(is_simulator_uri("sim"));
  EXPECT_TRUE(is_simulator_uri("sim:stage"));
  EXPECT_FALSE(is_simulator_uri("tcp://127.0.0.1:5023"));
  EXPECT_FALSE(is_simulator_uri("not a uri"));
}

TEST(RigConfig, ErrorsReadDottedKeyMessageGotValue) {
  EXPECT_EQ(error_of("[robot]\nlength_mm = 0\n"), "robot.length_mm: must be in [1, 1000], got 0");
  EXPECT_EQ(error_of("[robot]\nlength_mm = \"long\"\n"), "robot.length_mm: must be a number, got a string");
  EXPECT_EQ(error_of("[robot]\nbogus = 1\n"), "robot.bogus: unknown key");
  EXPECT_EQ(error_of("[simulator.stage]\nmin_mm = [0, \"x\", 0]\n"),
            "simulator.stage.min_mm[1]: must be a number, got a string");
  EXPECT_EQ(error_of("[simulator.faults.loadcells]\nsaturated_channel = 4\n"),
            "simulator.faults.loadcells.saturated_channel: must be in [0, 3], got 4");
  const std::string syntax = error_of("[robot\n");
  EXPECT_EQ(syntax.rfind("rig.toml:1:", 0), 0u) << syntax;  // source:line:column
  EXPECT_NE(syntax.find(": TOML syntax error: "), std::string::npos) << syntax;
}

TEST(RigConfig, TheRobotKeyListsDefaultsAreTheModelsDefaults) {
  const core::RobotParameters p;
  const RigConfig c = read("");
  EXPECT_EQ(c.robot.parameters.length_m, p.length_m);
  const config::KeyTable* robot = nullptr;
  for (const config::KeyTable* t : rig_key_tables()) {
    if (t->name == "robot") robot = t;
  }
  ASSERT_NE(robot, nullptr);
  EXPECT_DOUBLE_EQ(core::mm_to_m(robot->at("length_mm").fallback), p.length_m);
  EXPECT_DOUBLE_EQ(core::mm_to_m(robot->at("pitch_radius_mm").fallback), p.pitch_radius_m);
  EXPECT_DOUBLE_EQ(core::deg_to_rad(robot->at("division_angle_deg").fallback), p.division_angle_rad);
  EXPECT_DOUBLE_EQ(core::gpa_to_pa(robot->at("youngs_modulus_primary_gpa").fallback),
                   p.youngs_modulus_primary_pa);
  EXPECT_DOUBLE_EQ(core::gpa_to_pa(robot->at("youngs_modulus_secondary_gpa").fallback),
                   p.youngs_modulus_secondary_pa);
  EXPECT_DOUBLE_EQ(core::mm_to_m(robot->at("outer_diameter_primary_mm").fallback),
                   p.outer_diameter_primary_m);
  EXPECT_DOUBLE_EQ(core::mm_to_m(robot->at("inner_diameter_primary_mm").fallback),
                   p.inner_diameter_primary_m);
  EXPECT_DOUBLE_EQ(core::mm_to_m(robot->at("outer_diameter_secondary_mm").fallback),
                   p.outer_diameter_secondary_m);
  EXPECT_DOUBLE_EQ(core::mm_to_m(robot->at("inner_diameter_secondary_mm").fallback),
                   p.inner_diameter_secondary_m);
  EXPECT_DOUBLE_EQ(robot->at("kappa").fallback, p.kappa);
  EXPECT_DOUBLE_EQ(core::deg_to_rad(robot->at("theta_c_deg").fallback), p.theta_c_rad);
  EXPECT_DOUBLE_EQ(core::deg_to_rad(robot->at("theta_l_min_deg").fallback), p.theta_L_min_rad);
}

const config::KeyTable& rig_table(std::string_view name) {
  for (const config::KeyTable* t : rig_key_tables()) {
    if (t->name == name) return *t;
  }
  throw std::logic_error("no key list " + std::string(name));
}

constexpr const char* kRealDevices = R"(
[devices]
stage = "tcp://127.0.0.1:5023"
actuators = "tcp://127.0.0.1:5024"
loadcells = "serial:///dev/ttyUSB0"
[stage]
min_mm = [0, 0, 0]
max_mm = [100, 50, 40]
[loadcells]
gain_g_per_count = [1, 1, 1]
offset_counts = [0, 0, 0]
[geometry]
stage_rpy_deg = [0, -90, 0]
stage_origin_mm = [50, -40, -47]
)";

// What a user sees: the defaults of a minimal file are the key lists', and so are the structs'.
TEST(RigConfig, AMinimalFileReadsAsTheKeyListsDefaults) {
  const RigConfig sim = read("");
  EXPECT_EQ(sim.devices.stage, keys::kStageUri.text_fallback());
  EXPECT_EQ(sim.devices.actuators, keys::kActuatorsUri.text_fallback());
  EXPECT_EQ(sim.devices.loadcells, keys::kLoadCellsUri.text_fallback());
  EXPECT_EQ(DevicesConfig{}.stage, keys::kStageUri.text_fallback());
  EXPECT_EQ(sim.devices.stage_reset_on_connect, keys::kResetOnConnect.fallback_bool());
  EXPECT_EQ(DevicesConfig{}.stage_reset_on_connect, keys::kResetOnConnect.fallback_bool());

  // Without a simulated world the stage's rates and the board's timing are the lists' own.
  const RigConfig real = read(kRealDevices);
  const StageLimits s0;
  const LoadCellCalibration l0;
  EXPECT_EQ(real.stage.max_rate_mm_per_min, config::fallback_array<3>(keys::kMaxRate));
  EXPECT_EQ(s0.max_rate_mm_per_min, config::fallback_array<3>(keys::kMaxRate));
  EXPECT_EQ(real.stage.acceleration_mm_per_s2, config::fallback_array<3>(keys::kAccel));
  EXPECT_EQ(s0.acceleration_mm_per_s2, config::fallback_array<3>(keys::kAccel));
  testing::expect_key_defaults(rig_table("loadcells"),
                               {{"rate_hz", {real.loadcells.rate_hz, l0.rate_hz}},
                                {"latency_ms", {real.loadcells.latency_ms, l0.latency_ms}}});
  testing::expect_key_defaults(
      rig_table("stage"),
      {{"reset_on_connect",
        {static_cast<double>(real.devices.stage_reset_on_connect),
         static_cast<double>(DevicesConfig{}.stage_reset_on_connect)}},
       {"max_rate_mm_per_min", {real.stage.max_rate_mm_per_min[0], s0.max_rate_mm_per_min[0]}},
       {"acceleration_mm_per_s2", {real.stage.acceleration_mm_per_s2[0], s0.acceleration_mm_per_s2[0]}}});

  // [robot]: the model's defaults, in the file's units.
  const core::RobotParameters& p = real.robot.parameters;
  const core::RobotParameters p0;
  const auto mm = [](double m) { return core::m_to_mm(m); };
  const auto deg = [](double rad) { return core::rad_to_deg(rad); };
  const auto gpa = [](double pa) { return core::pa_to_gpa(pa); };
  testing::expect_key_defaults(
      rig_table("robot"),
      {{"length_mm", {mm(p.length_m), mm(p0.length_m)}},
       {"pitch_radius_mm", {mm(p.pitch_radius_m), mm(p0.pitch_radius_m)}},
       {"division_angle_deg", {deg(p.division_angle_rad), deg(p0.division_angle_rad)}},
       {"youngs_modulus_primary_gpa", {gpa(p.youngs_modulus_primary_pa), gpa(p0.youngs_modulus_primary_pa)}},
       {"youngs_modulus_secondary_gpa",
        {gpa(p.youngs_modulus_secondary_pa), gpa(p0.youngs_modulus_secondary_pa)}},
       {"outer_diameter_primary_mm", {mm(p.outer_diameter_primary_m), mm(p0.outer_diameter_primary_m)}},
       {"inner_diameter_primary_mm", {mm(p.inner_diameter_primary_m), mm(p0.inner_diameter_primary_m)}},
       {"outer_diameter_secondary_mm", {mm(p.outer_diameter_secondary_m), mm(p0.outer_diameter_secondary_m)}},
       {"inner_diameter_secondary_mm", {mm(p.inner_diameter_secondary_m), mm(p0.inner_diameter_secondary_m)}},
       {"kappa", {p.kappa, p0.kappa}},
       {"theta_c_deg", {deg(p.theta_c_rad), deg(p0.theta_c_rad)}},
       {"theta_l_min_deg", {deg(p.theta_L_min_rad), deg(p0.theta_L_min_rad)}},
       {"tip_radius_mm", {mm(real.robot.tip_radius_m), mm(RobotSetup{}.tip_radius_m)}}});
  EXPECT_FALSE(real.robot.configuration.has_value());  // "auto"
  EXPECT_EQ(keys::kConfiguration.text_fallback(), "auto");
}

TEST(RigConfig, EveryKeyListHasUniqueDocumentedKeys) {
  for (const config::KeyTable* t : rig_key_tables()) {
    SCOPED_TRACE(std::string(t->name));
    EXPECT_FALSE(t->doc.empty());
    std::set<std::string_view> names;
    for (const config::Key& k : t->keys) {
      EXPECT_TRUE(names.insert(k.name).second) << k.name;
      EXPECT_FALSE(k.doc.empty()) << k.name;
      if (k.type == config::Type::kChoice) EXPECT_FALSE(k.choices.empty()) << k.name;
    }
  }
}

}  // namespace
}  // namespace palp::rig
