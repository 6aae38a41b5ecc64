#include "palp/mapping/scan/validation_plan.hpp"

#include <cmath>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "palp/config/config_file.hpp"
#include "palp/config/strict_table.hpp"
#include "palp/core/config_error.hpp"

namespace palp::procedures {
namespace {

using config::Range;
using config::StrictTable;
using core::ConfigError;

constexpr double kMaxLoadG = 2000.0;
constexpr int kMaxLoads = 100;
constexpr int kMaxConfigurations = 50;
// Within this of straight only one force direction is sensible (rank 1).
constexpr double kStraightMarginDeg = 2.0;

std::vector<double> table_iv_loads() { return {5.4, 15.4, 25.4, 35.4, 45.4, 55.4}; }

std::vector<double> read_loads(const toml::node& node, const std::string& key) {
  const toml::array* array = node.as_array();
  if (!array)
    throw ConfigError(key, fmt::format("must be an array of numbers, got {}", config::type_name(node)));
  if (array->empty() || array->size() > kMaxLoads)
    throw ConfigError(key, fmt::format("must hold 1 to {} loads, got {}", kMaxLoads, array->size()));
  std::vector<double> loads;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const std::string element = fmt::format("{}[{}]", key, i);
    const toml::node& n = *array->get(i);
    double v = 0.0;
    if (const auto* f = n.as_floating_point()) {
      v = f->get();
    } else if (const auto* k = n.as_integer()) {
      v = static_cast<double>(k->get());
    } else {
      throw ConfigError(element, fmt::format("must be a number, got {}", config::type_name(n)));
    }
    if (!std::isfinite(v) || v <= 0.0 || v > kMaxLoadG)
      throw ConfigError(element, fmt::format("must be in (0, {:g}] g, got {:g}", kMaxLoadG, v));
    loads.push_back(v);
  }
  return loads;
}

ValidationConfiguration read_configuration(StrictTable t, const std::vector<double>& default_loads) {
  ValidationConfiguration c;
  c.theta_deg = t.required_number("theta_deg", {0.0, 180.0});
  if (std::abs(c.theta_deg - 90.0) < kStraightMarginDeg)
    throw ConfigError(t.key("theta_deg"),
                      fmt::format("{:g} is within {:g} deg of straight (90), where only one force direction "
                                  "is sensible",
                                  c.theta_deg, kStraightMarginDeg));
  c.delta_deg = t.required_number("delta_deg", {-360.0, 360.0});
  c.direction_deg = t.required_number("direction_deg", {-360.0, 360.0});
  if (const toml::node* loads = t.node("loads_g")) {
    c.loads_g = read_loads(*loads, t.key("loads_g"));
  } else {
    c.loads_g = default_loads;
  }
  t.finish();
  return c;
}

}  // namespace

int ValidationPlan::loads() const {
  int n = 0;
  for (const auto& c : configurations) n += static_cast<int>(c.loads_g.size());
  return n;
}

ValidationPlan table_iv_plan() {
  ValidationPlan plan;
  plan.configurations = {{60.0, 0.0, -3.8, table_iv_loads()},
                         {30.0, -90.0, -31.2, table_iv_loads()},
                         {45.0, 135.0, 40.6, table_iv_loads()}};
  plan.text = "Table IV";
  plan.source = "Table IV";
  return plan;
}

ValidationPlan parse_validation_plan(std::string text, std::string source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw ConfigError(fmt::format("{}:{}:{}", source, where.line, where.column),
                      fmt::format("TOML syntax error: {}", e.description()));
  }
  ValidationPlan plan;
  StrictTable top(&root, "");
  plan.repeats = top.integer("repeats", 3, 1, 100);
  plan.readings = top.integer("readings", 16, 1, 1000);
  plan.tare_readings = top.integer("tare_readings", 32, 1, 1000);
  plan.settle_s = top.number("settle_s", 0.5, Range::non_negative(60.0));
  std::vector<double> default_loads = table_iv_loads();
  if (const toml::node* loads = top.node("loads_g")) default_loads = read_loads(*loads, "loads_g");
  const toml::node* configurations = top.node("configurations");
  if (!configurations) throw ConfigError("configurations", "required: at least one [[configurations]] table");
  const toml::array* array = configurations->as_array();
  if (!array || !array->is_array_of_tables())
    throw ConfigError("configurations", "must be an array of tables ([[configurations]])");
  if (array->empty() || array->size() > kMaxConfigurations)
    throw ConfigError("configurations", fmt::format("must hold 1 to {} configurations, got {}",
                                                    kMaxConfigurations, array->size()));
  for (std::size_t i = 0; i < array->size(); ++i) {
    plan.configurations.push_back(read_configuration(
        StrictTable(array->get(i)->as_table(), fmt::format("configurations[{}]", i)), default_loads));
  }
  top.finish();
  plan.text = std::move(text);
  plan.source = std::move(source);
  return plan;
}

ValidationPlan load_validation_plan(const std::filesystem::path& path) {
  return parse_validation_plan(config::read_config_file(path, "plan file"), path.string());
}

}  // namespace palp::procedures
