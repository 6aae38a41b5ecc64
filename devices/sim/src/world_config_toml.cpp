#include "palp/devices/sim/world_config_toml.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "palp/config/strict_table.hpp"
#include "palp/core/config_error.hpp"

namespace palp::devices::sim {
namespace {

using config::StrictTable;
using core::ConfigError;

// The world's errors name only the type that was expected ("must be a number").
StrictTable reader(const toml::table& table, const std::string& prefix) {
  return StrictTable(&table, prefix, config::TypeErrors::kExpectedOnly);
}

// A seed is any non-negative 64-bit integer.
void read_seed(StrictTable& r, const std::string& k, std::uint64_t& out) {
  if (const auto v = r.int64(k)) {
    if (*v < 0) throw ConfigError(r.key(k), fmt::format("must be >= 0, got {}", *v));
    out = static_cast<std::uint64_t>(*v);
  }
}

void read_clock(const toml::table& t, const std::string& p, ClockConfig& c) {
  StrictTable r = reader(t, p);
  const std::string mode = r.string("mode", to_string(c.mode));
  try {
    c.mode = parse_clock_mode(mode);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(r.key("mode"), e.what());
  }
  c.factor = r.number("factor").value_or(c.factor);
  r.finish();
}

void read_axes(const toml::table& t, const std::string& p, AxesConfig& c) {
  StrictTable r = reader(t, p);
  c.min_mm = r.numbers<3>("min_mm").value_or(c.min_mm);
  c.max_mm = r.numbers<3>("max_mm").value_or(c.max_mm);
  c.max_rate_mm_per_min = r.numbers<3>("max_rate_mm_per_min").value_or(c.max_rate_mm_per_min);
  c.acceleration_mm_per_s2 = r.numbers<3>("acceleration_mm_per_s2").value_or(c.acceleration_mm_per_s2);
  c.initial_mm = r.numbers<3>("initial_mm").value_or(c.initial_mm);
  c.home_mm = r.numbers<3>("home_mm").value_or(c.home_mm);
  c.homing_feed_mm_per_min = r.number("homing_feed_mm_per_min").value_or(c.homing_feed_mm_per_min);
  c.homing_enabled = r.boolean("homing_enabled").value_or(c.homing_enabled);
  c.soft_limits = r.boolean("soft_limits").value_or(c.soft_limits);
  c.motion_time_scale = r.number("motion_time_scale").value_or(c.motion_time_scale);
  r.finish();
}

void read_phantom(const toml::table& t, const std::string& p, PhantomConfig& c) {
  StrictTable r = reader(t, p);
  c.origin_mm = r.numbers<3>("origin_mm").value_or(c.origin_mm);
  c.size_mm = r.numbers<2>("size_mm").value_or(c.size_mm);
  c.thickness_mm = r.number("thickness_mm").value_or(c.thickness_mm);
  c.tilt_x_deg = r.number("tilt_x_deg").value_or(c.tilt_x_deg);
  c.tilt_y_deg = r.number("tilt_y_deg").value_or(c.tilt_y_deg);
  c.youngs_modulus_kpa = r.number("youngs_modulus_kpa").value_or(c.youngs_modulus_kpa);
  c.poisson_ratio = r.number("poisson_ratio").value_or(c.poisson_ratio);
  c.friction_coefficient = r.number("friction_coefficient").value_or(c.friction_coefficient);
  c.friction_velocity_mm_per_s =
      r.number("friction_velocity_mm_per_s").value_or(c.friction_velocity_mm_per_s);
  c.thin_layer_chi_max = r.number("thin_layer_chi_max").value_or(c.thin_layer_chi_max);
  if (const auto* f = r.table("modulus_field")) {
    StrictTable fr = reader(*f, r.key("modulus_field"));
    c.modulus_field.relative_std = fr.number("relative_std").value_or(c.modulus_field.relative_std);
    c.modulus_field.correlation_mm = fr.number("correlation_mm").value_or(c.modulus_field.correlation_mm);
    c.modulus_field.modes = fr.integer("modes", c.modulus_field.modes, 1, 4096);
    read_seed(fr, "seed", c.modulus_field.seed);
    fr.finish();
  }
  if (const auto* n = r.node("inclusions")) {
    const auto* arr = n->as_array();
    if (!arr) throw ConfigError(r.key("inclusions"), "must be an array of tables ([[...inclusions]])");
    c.inclusions.clear();
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string k = fmt::format("{}[{}]", r.key("inclusions"), i);
      const auto* bt = arr->get(i)->as_table();
      if (!bt) throw ConfigError(k, "must be a table with x_mm, y_mm, diameter_mm, depth_mm");
      StrictTable br = reader(*bt, k);
      InclusionConfig b;
      for (const char* req : {"x_mm", "y_mm", "diameter_mm", "depth_mm"}) {
        if (!bt->contains(req)) throw ConfigError(br.key(req), "missing (required)");
      }
      b.x_mm = br.number("x_mm").value_or(b.x_mm);
      b.y_mm = br.number("y_mm").value_or(b.y_mm);
      b.diameter_mm = br.number("diameter_mm").value_or(b.diameter_mm);
      b.depth_mm = br.number("depth_mm").value_or(b.depth_mm);
      br.finish();
      c.inclusions.push_back(b);
    }
  }
  r.finish();
}

void read_robot(const toml::table& t, const std::string& p, RobotConfig& c) {
  StrictTable r = reader(t, p);
  c.length_mm = r.number("length_mm").value_or(c.length_mm);
  c.pitch_radius_mm = r.number("pitch_radius_mm").value_or(c.pitch_radius_mm);
  c.youngs_modulus_gpa = r.number("youngs_modulus_gpa").value_or(c.youngs_modulus_gpa);
  c.backbone_outer_diameter_mm =
      r.number("backbone_outer_diameter_mm").value_or(c.backbone_outer_diameter_mm);
  c.backbone_inner_diameter_mm =
      r.number("backbone_inner_diameter_mm").value_or(c.backbone_inner_diameter_mm);
  c.kappa = r.number("kappa").value_or(c.kappa);
  c.theta_c_deg = r.number("theta_c_deg").value_or(c.theta_c_deg);
  c.tip_radius_mm = r.number("tip_radius_mm").value_or(c.tip_radius_mm);
  if (const auto* m = r.table("mount")) {
    StrictTable mr = reader(*m, r.key("mount"));
    c.mount.rpy_deg = mr.numbers<3>("rpy_deg").value_or(c.mount.rpy_deg);
    c.mount.translation_mm = mr.numbers<3>("translation_mm").value_or(c.mount.translation_mm);
    mr.finish();
  }
  r.finish();
}

void read_load_cells(const toml::table& t, const std::string& p, LoadCellConfig& c) {
  StrictTable r = reader(t, p);
  c.rate_hz = r.number("rate_hz").value_or(c.rate_hz);
  c.latency_ms = r.number("latency_ms").value_or(c.latency_ms);
  c.adc_bits = r.integer("adc_bits", c.adc_bits, 8, 24);
  c.gain_g_per_count = r.numbers<3>("gain_g_per_count").value_or(c.gain_g_per_count);
  c.offset_counts = r.numbers<3>("offset_counts").value_or(c.offset_counts);
  c.pretension_g = r.number("pretension_g").value_or(c.pretension_g);
  r.finish();
}

void read_noise(const toml::table& t, const std::string& p, NoiseConfig& c) {
  StrictTable r = reader(t, p);
  c.load_cell_g = r.number("load_cell_g").value_or(c.load_cell_g);
  c.drift_g = r.number("drift_g").value_or(c.drift_g);
  c.drift_period_s = r.number("drift_period_s").value_or(c.drift_period_s);
  read_seed(r, "seed", c.seed);
  r.finish();
}

}  // namespace

WorldConfig world_config_from_toml(const toml::table& table, const std::string& prefix) {
  WorldConfig c;
  StrictTable r = reader(table, prefix);
  read_seed(r, "seed", c.seed);
  // Sub-seeds default to the master seed unless given explicitly.
  c.phantom.modulus_field.seed = c.seed;
  c.noise.seed = c.seed + 1;
  if (const auto* t = r.table("clock")) read_clock(*t, r.key("clock"), c.clock);
  if (const auto* t = r.table("stage")) read_axes(*t, r.key("stage"), c.stage);
  if (const auto* t = r.table("actuators")) read_axes(*t, r.key("actuators"), c.actuators);
  if (const auto* t = r.table("phantom")) read_phantom(*t, r.key("phantom"), c.phantom);
  if (const auto* t = r.table("robot")) read_robot(*t, r.key("robot"), c.robot);
  if (const auto* t = r.table("load_cells")) read_load_cells(*t, r.key("load_cells"), c.load_cells);
  if (const auto* t = r.table("noise")) read_noise(*t, r.key("noise"), c.noise);
  r.finish();
  c.validate(prefix);
  return c;
}

WorldConfig world_config_from_file(const std::string& path) {
  toml::table file;
  try {
    file = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path, fmt::format("{} (line {})", e.description(), e.source().begin.line));
  }
  const auto* node = file.get("simulator");
  if (!node) {
    WorldConfig c;
    c.validate();
    return c;
  }
  const auto* t = node->as_table();
  if (!t) throw ConfigError("simulator", "must be a table");
  return world_config_from_toml(*t, "simulator");
}

}  // namespace palp::devices::sim
