#include "palp/devices/sim/world_config_toml.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "palp/core/config_error.hpp"

namespace palp::devices::sim {
namespace {

using core::ConfigError;

// Reads the keys of one table, remembers which ones it was asked about, and rejects the
// rest in finish(): every key is checked for type and named with its full dotted path.
class TableReader {
 public:
  TableReader(const toml::table& table, std::string prefix) : table_(table), prefix_(std::move(prefix)) {}

  std::string key(const std::string& k) const { return prefix_ + "." + k; }

  const toml::node* get(const std::string& k) {
    known_.insert(k);
    return table_.get(k);
  }

  void number(const std::string& k, double& out) {
    if (const auto* n = get(k)) out = as_number(*n, key(k));
  }
  void integer(const std::string& k, int& out, int lo, int hi) {
    if (const auto* n = get(k)) {
      const auto v = n->value_exact<std::int64_t>();
      if (!v) throw ConfigError(key(k), "must be an integer");
      if (*v < lo || *v > hi) throw ConfigError(key(k), fmt::format("must be in [{}, {}], got {}", lo, hi, *v));
      out = static_cast<int>(*v);
    }
  }
  void seed(const std::string& k, std::uint64_t& out) {
    if (const auto* n = get(k)) {
      const auto v = n->value_exact<std::int64_t>();
      if (!v) throw ConfigError(key(k), "must be an integer");
      if (*v < 0) throw ConfigError(key(k), fmt::format("must be >= 0, got {}", *v));
      out = static_cast<std::uint64_t>(*v);
    }
  }
  void boolean(const std::string& k, bool& out) {
    if (const auto* n = get(k)) {
      const auto v = n->value_exact<bool>();
      if (!v) throw ConfigError(key(k), "must be true or false");
      out = *v;
    }
  }
  void string(const std::string& k, std::string& out) {
    if (const auto* n = get(k)) {
      const auto v = n->value_exact<std::string>();
      if (!v) throw ConfigError(key(k), "must be a string");
      out = *v;
    }
  }
  template <std::size_t N>
  void numbers(const std::string& k, std::array<double, N>& out) {
    if (const auto* n = get(k)) {
      const auto* arr = n->as_array();
      if (!arr || arr->size() != N) throw ConfigError(key(k), fmt::format("must be an array of {} numbers", N));
      for (std::size_t i = 0; i < N; ++i) out[i] = as_number(*arr->get(i), fmt::format("{}[{}]", key(k), i));
    }
  }
  // Sub-table (absent: nullptr).
  const toml::table* table(const std::string& k) {
    const auto* n = get(k);
    if (!n) return nullptr;
    const auto* t = n->as_table();
    if (!t) throw ConfigError(key(k), "must be a table");
    return t;
  }

  void finish() const {
    for (auto&& [k, v] : table_) {
      const std::string name(k.str());
      if (!known_.count(name)) throw ConfigError(key(name), "unknown key");
    }
  }

 private:
  static double as_number(const toml::node& n, const std::string& full_key) {
    if (const auto d = n.value_exact<double>()) {
      if (!std::isfinite(*d)) throw ConfigError(full_key, "must be a finite number");
      return *d;
    }
    if (const auto i = n.value_exact<std::int64_t>()) return static_cast<double>(*i);
    throw ConfigError(full_key, "must be a number");
  }

  const toml::table& table_;
  std::string prefix_;
  std::set<std::string> known_;
};

void read_clock(const toml::table& t, const std::string& p, ClockConfig& c) {
  TableReader r(t, p);
  std::string mode = to_string(c.mode);
  r.string("mode", mode);
  try {
    c.mode = parse_clock_mode(mode);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(r.key("mode"), e.what());
  }
  r.number("factor", c.factor);
  r.finish();
}

void read_axes(const toml::table& t, const std::string& p, AxesConfig& c) {
  TableReader r(t, p);
  r.numbers("min_mm", c.min_mm);
  r.numbers("max_mm", c.max_mm);
  r.numbers("max_rate_mm_per_min", c.max_rate_mm_per_min);
  r.numbers("acceleration_mm_per_s2", c.acceleration_mm_per_s2);
  r.numbers("initial_mm", c.initial_mm);
  r.numbers("home_mm", c.home_mm);
  r.number("homing_feed_mm_per_min", c.homing_feed_mm_per_min);
  r.boolean("homing_enabled", c.homing_enabled);
  r.boolean("soft_limits", c.soft_limits);
  r.finish();
}

void read_phantom(const toml::table& t, const std::string& p, PhantomConfig& c) {
  TableReader r(t, p);
  r.numbers("origin_mm", c.origin_mm);
  r.numbers("size_mm", c.size_mm);
  r.number("thickness_mm", c.thickness_mm);
  r.number("tilt_x_deg", c.tilt_x_deg);
  r.number("tilt_y_deg", c.tilt_y_deg);
  r.number("youngs_modulus_kpa", c.youngs_modulus_kpa);
  r.number("poisson_ratio", c.poisson_ratio);
  r.number("friction_coefficient", c.friction_coefficient);
  r.number("friction_velocity_mm_per_s", c.friction_velocity_mm_per_s);
  r.number("thin_layer_chi_max", c.thin_layer_chi_max);
  if (const auto* f = r.table("modulus_field")) {
    TableReader fr(*f, r.key("modulus_field"));
    fr.number("relative_std", c.modulus_field.relative_std);
    fr.number("correlation_mm", c.modulus_field.correlation_mm);
    fr.integer("modes", c.modulus_field.modes, 1, 4096);
    fr.seed("seed", c.modulus_field.seed);
    fr.finish();
  }
  if (const auto* n = r.get("inclusions")) {
    const auto* arr = n->as_array();
    if (!arr) throw ConfigError(r.key("inclusions"), "must be an array of tables ([[...inclusions]])");
    c.inclusions.clear();
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string k = fmt::format("{}[{}]", r.key("inclusions"), i);
      const auto* bt = arr->get(i)->as_table();
      if (!bt) throw ConfigError(k, "must be a table with x_mm, y_mm, diameter_mm, depth_mm");
      TableReader br(*bt, k);
      InclusionConfig b;
      for (const char* req : {"x_mm", "y_mm", "diameter_mm", "depth_mm"}) {
        if (!bt->contains(req)) throw ConfigError(br.key(req), "missing (required)");
      }
      br.number("x_mm", b.x_mm);
      br.number("y_mm", b.y_mm);
      br.number("diameter_mm", b.diameter_mm);
      br.number("depth_mm", b.depth_mm);
      br.finish();
      c.inclusions.push_back(b);
    }
  }
  r.finish();
}

void read_robot(const toml::table& t, const std::string& p, RobotConfig& c) {
  TableReader r(t, p);
  r.number("length_mm", c.length_mm);
  r.number("pitch_radius_mm", c.pitch_radius_mm);
  r.number("youngs_modulus_gpa", c.youngs_modulus_gpa);
  r.number("backbone_outer_diameter_mm", c.backbone_outer_diameter_mm);
  r.number("backbone_inner_diameter_mm", c.backbone_inner_diameter_mm);
  r.number("kappa", c.kappa);
  r.number("theta_c_deg", c.theta_c_deg);
  r.number("tip_radius_mm", c.tip_radius_mm);
  if (const auto* m = r.table("mount")) {
    TableReader mr(*m, r.key("mount"));
    mr.numbers("rpy_deg", c.mount.rpy_deg);
    mr.numbers("translation_mm", c.mount.translation_mm);
    mr.finish();
  }
  r.finish();
}

void read_load_cells(const toml::table& t, const std::string& p, LoadCellConfig& c) {
  TableReader r(t, p);
  r.number("rate_hz", c.rate_hz);
  r.integer("adc_bits", c.adc_bits, 8, 24);
  r.numbers("gain_g_per_count", c.gain_g_per_count);
  r.numbers("offset_counts", c.offset_counts);
  r.number("pretension_g", c.pretension_g);
  r.finish();
}

void read_noise(const toml::table& t, const std::string& p, NoiseConfig& c) {
  TableReader r(t, p);
  r.number("load_cell_g", c.load_cell_g);
  r.number("drift_g", c.drift_g);
  r.number("drift_period_s", c.drift_period_s);
  r.seed("seed", c.seed);
  r.finish();
}

}  // namespace

WorldConfig world_config_from_toml(const toml::table& table, const std::string& prefix) {
  WorldConfig c;
  TableReader r(table, prefix);
  r.seed("seed", c.seed);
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
