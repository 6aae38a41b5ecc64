// The simulated world's and its faults' defaults are their key lists': an empty [simulator]
// table read by the product's reader gives them, the structs default-construct to them, and
// the arrays the lists show as text are the structs' arrays.

#include <array>
#include <chrono>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include "key_defaults.hpp"
#include "palp/config/key_list.hpp"
#include "palp/devices/sim/fault_injection.hpp"
#include "palp/devices/sim/world_config_toml.hpp"

namespace palp::devices::sim {
namespace {

using testing::expect_key_defaults;

const config::KeyTable& table_named(std::string_view name) {
  for (const config::KeyTable* t : world_key_tables()) {
    if (t->name == name) return *t;
  }
  for (const config::KeyTable* t : fault_key_tables()) {
    if (t->name == name) return *t;
  }
  throw std::logic_error("no key list " + std::string(name));
}

double num(std::size_t v) { return static_cast<double>(v); }

template <std::size_t N>
std::string shown(const std::array<double, N>& a) {
  std::ostringstream out;
  out << "[";
  for (std::size_t i = 0; i < N; ++i) out << (i == 0 ? "" : ", ") << a[i];
  out << "]";
  return out.str();
}

// "[600]*3" is the reference's short spelling of an array of one number repeated.
template <std::size_t N>
bool shows(std::string_view text, const std::array<double, N>& a) {
  if (text == shown(a)) return true;
  std::ostringstream repeated;
  repeated << "[" << a[0] << "]*" << N;
  for (double v : a) {
    if (v != a[0]) return false;
  }
  return text == repeated.str();
}

// Both devices' defaults in one text: "stage [0, 0, 0]; actuators [-6, -6, -6]".
bool shows_both(std::string_view text, const Array3& stage, const Array3& actuators) {
  const std::size_t split = text.find("; actuators ");
  if (!text.starts_with("stage ") || split == std::string_view::npos) return false;
  return shows(text.substr(6, split - 6), stage) && shows(text.substr(split + 12), actuators);
}

TEST(WorldDefaults, EmptySimulatorTablesReadAsTheKeyListsDefaults) {
  // Every subtable given, empty: each of their readers runs.
  const WorldConfig c = world_config_from_toml(
      toml::parse("[clock]\n[stage]\n[actuators]\n[phantom]\n[phantom.modulus_field]\n[robot]\n"
                  "[robot.mount]\n[load_cells]\n[noise]\n"));
  const WorldConfig w0;
  expect_key_defaults(table_named("simulator"), {{"seed", {num(c.seed), num(w0.seed)}}});
  expect_key_defaults(table_named("simulator.clock"), {{"factor", {c.clock.factor, w0.clock.factor}}});
  EXPECT_EQ(to_string(c.clock.mode), table_named("simulator.clock").at("mode").text_fallback());
  EXPECT_EQ(to_string(ClockConfig{}.mode), table_named("simulator.clock").at("mode").text_fallback());

  for (const auto& [name, read, constructed] :
       {std::tuple{"simulator.stage", c.stage, w0.stage},
        std::tuple{"simulator.actuators", c.actuators, w0.actuators}}) {
    expect_key_defaults(table_named(name),
                        {{"home_mm", {read.home_mm[0], constructed.home_mm[0]}},
                         {"homing_enabled", {num(read.homing_enabled), num(constructed.homing_enabled)}},
                         {"soft_limits", {num(read.soft_limits), num(constructed.soft_limits)}},
                         {"motion_time_scale", {read.motion_time_scale, constructed.motion_time_scale}}});
    EXPECT_EQ(read.home_mm, config::fallback_array<3>(table_named(name).at("home_mm")));
  }
  // The travel and rates differ between the two devices: the text shows both.
  const config::KeyTable& axes = table_named("simulator.stage");
  EXPECT_TRUE(shows_both(axes.at("min_mm").default_text, c.stage.min_mm, c.actuators.min_mm));
  EXPECT_TRUE(shows_both(axes.at("max_mm").default_text, c.stage.max_mm, c.actuators.max_mm));
  EXPECT_TRUE(shows_both(axes.at("max_rate_mm_per_min").default_text, c.stage.max_rate_mm_per_min,
                         c.actuators.max_rate_mm_per_min));
  EXPECT_TRUE(shows_both(axes.at("acceleration_mm_per_s2").default_text, c.stage.acceleration_mm_per_s2,
                         c.actuators.acceleration_mm_per_s2));
  EXPECT_TRUE(shows_both(axes.at("initial_mm").default_text, c.stage.initial_mm, c.actuators.initial_mm));
  std::ostringstream feeds;
  feeds << "stage " << c.stage.homing_feed_mm_per_min << "; actuators " << c.actuators.homing_feed_mm_per_min;
  EXPECT_EQ(axes.at("homing_feed_mm_per_min").default_text, feeds.str());

  const PhantomConfig& ph = c.phantom;
  const PhantomConfig& ph0 = w0.phantom;
  expect_key_defaults(
      table_named("simulator.phantom"),
      {{"origin_mm", {ph.origin_mm[0], ph0.origin_mm[0]}},
       {"thickness_mm", {ph.thickness_mm, ph0.thickness_mm}},
       {"tilt_x_deg", {ph.tilt_x_deg, ph0.tilt_x_deg}},
       {"tilt_y_deg", {ph.tilt_y_deg, ph0.tilt_y_deg}},
       {"yaw_deg", {ph.yaw_deg, ph0.yaw_deg}},
       {"surface_radius_mm", {ph.surface_radius_mm, ph0.surface_radius_mm}},
       {"youngs_modulus_kpa", {ph.youngs_modulus_kpa, ph0.youngs_modulus_kpa}},
       {"poisson_ratio", {ph.poisson_ratio, ph0.poisson_ratio}},
       {"friction_coefficient", {ph.friction_coefficient, ph0.friction_coefficient}},
       {"friction_velocity_mm_per_s", {ph.friction_velocity_mm_per_s, ph0.friction_velocity_mm_per_s}},
       {"thin_layer_chi_max", {ph.thin_layer_chi_max, ph0.thin_layer_chi_max}}});
  EXPECT_EQ(ph.origin_mm, config::fallback_array<3>(table_named("simulator.phantom").at("origin_mm")));
  EXPECT_TRUE(shows(table_named("simulator.phantom").at("size_mm").default_text, ph.size_mm));
  EXPECT_EQ(table_named("simulator.phantom").at("surface").text_fallback(), to_string(ph.surface));
  EXPECT_EQ(ph0.surface, ph.surface);
  expect_key_defaults(
      table_named("simulator.phantom.modulus_field"),
      {{"relative_std", {ph.modulus_field.relative_std, ph0.modulus_field.relative_std}},
       {"correlation_mm", {ph.modulus_field.correlation_mm, ph0.modulus_field.correlation_mm}},
       {"modes",
        {static_cast<double>(ph.modulus_field.modes), static_cast<double>(ph0.modulus_field.modes)}}});
  EXPECT_EQ(ph.modulus_field.seed, c.seed);  // "simulator.seed"
  EXPECT_EQ(ph0.modulus_field.seed, w0.seed);

  const RobotConfig& r = c.robot;
  const RobotConfig& r0 = w0.robot;
  expect_key_defaults(
      table_named("simulator.robot"),
      {{"length_mm", {r.length_mm, r0.length_mm}},
       {"pitch_radius_mm", {r.pitch_radius_mm, r0.pitch_radius_mm}},
       {"youngs_modulus_gpa", {r.youngs_modulus_gpa, r0.youngs_modulus_gpa}},
       {"backbone_outer_diameter_mm", {r.backbone_outer_diameter_mm, r0.backbone_outer_diameter_mm}},
       {"backbone_inner_diameter_mm", {r.backbone_inner_diameter_mm, r0.backbone_inner_diameter_mm}},
       {"kappa", {r.kappa, r0.kappa}},
       {"theta_c_deg", {r.theta_c_deg, r0.theta_c_deg}},
       {"tip_radius_mm", {r.tip_radius_mm, r0.tip_radius_mm}}});
  const config::KeyTable& mount = table_named("simulator.robot.mount");
  EXPECT_TRUE(shows(mount.at("rpy_deg").default_text, r.mount.rpy_deg)) << mount.at("rpy_deg").default_text;
  EXPECT_TRUE(shows(mount.at("translation_mm").default_text, r.mount.translation_mm));

  const LoadCellConfig& l = c.load_cells;
  const LoadCellConfig& l0 = w0.load_cells;
  expect_key_defaults(table_named("simulator.load_cells"),
                      {{"rate_hz", {l.rate_hz, l0.rate_hz}},
                       {"latency_ms", {l.latency_ms, l0.latency_ms}},
                       {"adc_bits", {static_cast<double>(l.adc_bits), static_cast<double>(l0.adc_bits)}},
                       {"gain_g_per_count", {l.gain_g_per_count[0], l0.gain_g_per_count[0]}},
                       {"offset_counts", {l.offset_counts[0], l0.offset_counts[0]}},
                       {"pretension_g", {l.pretension_g, l0.pretension_g}}});
  EXPECT_EQ(l.gain_g_per_count,
            config::fallback_array<3>(table_named("simulator.load_cells").at("gain_g_per_count")));
  EXPECT_EQ(l.offset_counts,
            config::fallback_array<3>(table_named("simulator.load_cells").at("offset_counts")));

  expect_key_defaults(table_named("simulator.noise"),
                      {{"load_cell_g", {c.noise.load_cell_g, w0.noise.load_cell_g}},
                       {"drift_g", {c.noise.drift_g, w0.noise.drift_g}},
                       {"drift_period_s", {c.noise.drift_period_s, w0.noise.drift_period_s}}});
  EXPECT_EQ(c.noise.seed, c.seed + 1);  // "simulator.seed + 1"
  EXPECT_EQ(w0.noise.seed, w0.seed + 1);
}

TEST(WorldDefaults, EmptyFaultTablesReadAsTheKeyListsDefaults) {
  const GrblFaults g = grbl_faults_from_toml(toml::table{}, "simulator.faults.stage");
  const GrblFaults g0;
  const auto ms = [](std::chrono::milliseconds d) { return static_cast<double>(d.count()); };
  expect_key_defaults(
      table_named("simulator.faults.stage"),
      {{"drop_after_lines", {num(g.drop_after_lines), num(g0.drop_after_lines)}},
       {"garbage_every_lines", {num(g.garbage_every_lines), num(g0.garbage_every_lines)}},
       {"response_delay_ms", {ms(g.response_delay), ms(g0.response_delay)}},
       {"silent_count", {num(g.silent_count), num(g0.silent_count)}},
       {"error_code", {static_cast<double>(g.error_code), static_cast<double>(g0.error_code)}},
       {"error_count", {num(g.error_count), num(g0.error_count)}},
       {"alarm_on_move", {num(g.alarm_on_move), num(g0.alarm_on_move)}},
       {"alarm_code", {static_cast<double>(g.alarm_code), static_cast<double>(g0.alarm_code)}},
       {"alarm_fraction", {g.alarm_fraction, g0.alarm_fraction}},
       {"hold_count", {num(g.hold_count), num(g0.hold_count)}},
       {"hold_delay_ms", {ms(g.hold_delay), ms(g0.hold_delay)}},
       {"hold_release_ms", {ms(g.hold_release), ms(g0.hold_release)}},
       {"feed_override", {static_cast<double>(g.feed_override), static_cast<double>(g0.feed_override)}},
       {"rapid_override", {static_cast<double>(g.rapid_override), static_cast<double>(g0.rapid_override)}},
       {"input_lags_a_write", {num(g.input_lags_a_write), num(g0.input_lags_a_write)}}});
  EXPECT_FALSE(g.any());

  const LoadCellFaults l = load_cell_faults_from_toml(toml::table{}, "simulator.faults.loadcells");
  const LoadCellFaults l0;
  expect_key_defaults(
      table_named("simulator.faults.loadcells"),
      {{"drop_after_lines", {num(l.drop_after_lines), num(l0.drop_after_lines)}},
       {"garbage_every_lines", {num(l.garbage_every_lines), num(l0.garbage_every_lines)}},
       {"response_delay_ms", {ms(l.response_delay), ms(l0.response_delay)}},
       {"silent_after_lines", {num(l.silent_after_lines), num(l0.silent_after_lines)}},
       {"stuck", {num(l.stuck), num(l0.stuck)}},
       {"saturated_channel",
        {static_cast<double>(l.saturated_channel), static_cast<double>(l0.saturated_channel)}}});
  EXPECT_FALSE(l.any());

  // The garbage's default as the reference spells it, in TOML, is the bytes the devices send,
  // but for the raw byte 0xFE, which a TOML string (UTF-8) cannot hold: it reads as U+00FE.
  const config::Key& garbage = table_named("simulator.faults.stage").at("garbage");
  const toml::table t = toml::parse("garbage = " + std::string(garbage.default_text));
  std::string sent = kDefaultGarbage;
  ASSERT_EQ(sent.substr(0, 2), "\x01\xfe");
  sent.replace(1, 1, "\xc3\xbe");
  EXPECT_EQ(t["garbage"].value<std::string>(), sent);
  EXPECT_EQ(g.garbage, kDefaultGarbage);
  EXPECT_EQ(l.garbage, kDefaultGarbage);
}

}  // namespace
}  // namespace palp::devices::sim
