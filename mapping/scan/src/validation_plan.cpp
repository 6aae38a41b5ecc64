#include "palp/mapping/scan/validation_plan.hpp"

#include <cmath>

#include <fmt/format.h>

#include "palp/config/config_file.hpp"
#include "palp/config/document.hpp"
#include "palp/config/strict_table.hpp"
#include "palp/config/toml_document.hpp"
#include "palp/core/config_error.hpp"

namespace palp::procedures {
namespace {

using config::StrictTable;
using core::ConfigError;
using namespace keys;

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
  c.theta_deg = t.required_number(kThetaDeg);
  if (std::abs(c.theta_deg - 90.0) < kStraightMarginDeg)
    throw ConfigError(t.key(kThetaDeg),
                      fmt::format("{:g} is within {:g} deg of straight (90), where only one force direction "
                                  "is sensible",
                                  c.theta_deg, kStraightMarginDeg));
  c.delta_deg = t.required_number(kDeltaDeg);
  c.direction_deg = t.required_number(kDirectionDeg);
  if (const toml::node* loads = t.node(kConfigurationLoads)) {
    c.loads_g = read_loads(*loads, t.key(kConfigurationLoads));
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
  const config::Document document = config::parse_toml(std::move(text), std::move(source));
  const toml::table& root = config::toml_root(document);
  ValidationPlan plan;
  StrictTable top(&root, kPlanTable);
  plan.repeats = top.integer_value(kRepeats);
  plan.readings = top.integer_value(kReadings);
  plan.tare_readings = top.integer_value(kTareReadings);
  plan.settle_s = top.value(kSettle);
  std::vector<double> default_loads = table_iv_loads();
  if (const toml::node* loads = top.node(kLoads)) default_loads = read_loads(*loads, "loads_g");
  const toml::node* configurations = top.node(kConfigurations);
  if (!configurations) throw ConfigError("configurations", "required: at least one [[configurations]] table");
  const toml::array* array = configurations->as_array();
  if (!array || !array->is_array_of_tables())
    throw ConfigError("configurations", "must be an array of tables ([[configurations]])");
  if (array->empty() || array->size() > kMaxConfigurations)
    throw ConfigError("configurations", fmt::format("must hold 1 to {} configurations, got {}",
                                                    kMaxConfigurations, array->size()));
  for (std::size_t i = 0; i < array->size(); ++i) {
    plan.configurations.push_back(read_configuration(
        StrictTable(array->get(i)->as_table(), kConfigurationTable, fmt::format("configurations[{}]", i)),
        default_loads));
  }
  top.finish();
  plan.text = document.text();
  plan.source = document.source();
  return plan;
}

std::vector<const config::KeyTable*> validation_plan_key_tables() {
  return {&kPlanTable, &kConfigurationTable};
}

ValidationPlan load_validation_plan(const std::filesystem::path& path) {
  return parse_validation_plan(config::read_config_file(path, "plan file"), path.string());
}

}  // namespace palp::procedures
