// Each configuration default is written once, in its key list: a minimal file read by the
// product's reader gives the list's defaults, the structs default-construct to them, and no
// key spells a number in its text that its fallback already holds.

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "key_defaults.hpp"
#include "palp/config/key_list.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/adaptive_config.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/validation_plan.hpp"

namespace palp::scan {
namespace {

using testing::expect_key_defaults;

constexpr const char* kMinimalScan = "[region]\norigin_mm = [10, 10]\nsize_mm = [20, 10]\nsafe_z_mm = 20\n";

const config::KeyTable& table_named(std::string_view name) {
  for (const config::KeyTable* t : scan_config_key_tables()) {
    if (t->name == name) return *t;
  }
  throw std::logic_error("no key list " + std::string(name));
}

// A text that is nothing but a number or an array of numbers ("0.5", "[1, 1, 1]").
bool plain_numbers(std::string_view text) {
  std::string s(text);
  if (s.size() >= 2 && s.front() == '[' && s.back() == ']') s = s.substr(1, s.size() - 2);
  if (s.empty()) return false;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = std::min(s.find(',', start), s.size());
    const std::string item = s.substr(start, end - start);
    char* stop = nullptr;
    const char* begin = item.c_str();
    std::strtod(begin, &stop);
    if (stop == begin) return false;
    while (*stop == ' ') ++stop;
    if (*stop != '\0') return false;
    start = end + 1;
  }
  return true;
}

TEST(ConfigDefaults, ADefaultShownIsTheFallbackAsTheReferencePrintsIt) {
  EXPECT_EQ(config::default_shown({.name = "a", .fallback = 0.5}), "0.5");
  EXPECT_EQ(config::default_shown({.name = "a", .type = config::Type::kInteger, .fallback = 16}), "16");
  EXPECT_EQ(config::default_shown({.name = "a", .type = config::Type::kBoolean, .fallback = 0}), "false");
  EXPECT_EQ(config::default_shown({.name = "a", .type = config::Type::kNumbers, .fallback = 500, .size = 3}),
            "[500, 500, 500]");
  EXPECT_EQ(config::default_shown({.name = "a", .fallback = 80, .default_text = "world's / {}"}),
            "world's / 80");
  EXPECT_EQ(config::default_shown({.name = "a", .default_text = "\"sim\""}), "\"sim\"");
  EXPECT_EQ(config::default_shown({.name = "a"}), "-");
  EXPECT_TRUE(plain_numbers("0.5"));
  EXPECT_TRUE(plain_numbers("[52.8, -40, -47.3]"));
  EXPECT_FALSE(plain_numbers("min(0.5, region.step_mm)"));
  EXPECT_FALSE(plain_numbers("world's / [500, 500, 500]"));
}

// The one check over every key list a file may hold (the scan's, the rig's, the simulator's
// and its faults', the validation plan's): a number is the fallback's to hold, and a text
// beside a fallback says where the fallback goes ("{}").
TEST(ConfigDefaults, EveryNumericDefaultIsWrittenOnceAsTheFallback) {
  std::vector<const config::KeyTable*> tables = scan_config_key_tables();
  for (const config::KeyTable* t : procedures::validation_plan_key_tables()) tables.push_back(t);
  int with_fallback = 0;
  for (const config::KeyTable* t : tables) {
    for (const config::Key& k : t->keys) {
      const std::string key = config::dotted(t->name, k.name);
      if (k.has_fallback()) {
        ++with_fallback;
        if (!k.default_text.empty())
          EXPECT_NE(k.default_text.find("{}"), std::string_view::npos)
              << key << ": the text \"" << k.default_text << "\" repeats or contradicts fallback "
              << k.fallback;
      }
      // The simulator's arrays that are not one number repeated keep their text (the struct
      // holds them; test_world_defaults checks the two agree).
      const bool sim_array = t->name.starts_with("simulator") && k.type == config::Type::kNumbers;
      if (!sim_array)
        EXPECT_FALSE(plain_numbers(k.default_text))
            << key << ": \"" << k.default_text << "\" is a number: write it as the key's fallback";
    }
  }
  EXPECT_GT(with_fallback, 80);  // the lists were walked
}

TEST(ConfigDefaults, AMinimalScanConfigurationReadsAsTheKeyListsDefaults) {
  const ScanConfig c = parse_scan_config(kMinimalScan, "minimal.toml");
  const ProbeConfig p0;
  expect_key_defaults(table_named("region"), {{"step_mm", {c.region.step_mm, RegionConfig{}.step_mm}}});
  expect_key_defaults(
      table_named("probe"),
      {{"clearance_mm", {c.probe.clearance_mm, p0.clearance_mm}},
       {"approach_feed_mm_per_min", {c.probe.approach_feed_mm_per_min, p0.approach_feed_mm_per_min}},
       {"approach_step_mm", {c.probe.approach_step_mm, p0.approach_step_mm}},
       {"search_range_mm", {c.probe.search_range_mm, p0.search_range_mm}},
       {"contact_threshold_g", {c.probe.contact_threshold_g, p0.contact_threshold_g}},
       {"depth_mm", {c.probe.depth_mm, p0.depth_mm}},
       {"settle_s", {c.probe.settle_s, p0.settle_s}},
       {"readings", {static_cast<double>(c.probe.readings), static_cast<double>(p0.readings)}},
       {"safety_force_limit_g", {c.probe.safety_force_limit_g, p0.safety_force_limit_g}},
       // min(100, 500 / 2): the fallback, with the default safety limit.
       {"jog_force_limit_g", {c.probe.jog_force_limit_g, p0.jog_force_limit_g}},
       {"curve_feed_mm_per_min", {c.probe.curve_feed_mm_per_min, p0.curve_feed_mm_per_min}},
       {"curve_lead_mm", {c.probe.curve_lead_mm, p0.curve_lead_mm}},
       {"curve_contact_sigma_mm", {c.probe.curve_contact_sigma_mm, p0.curve_contact_sigma_mm}},
       // min(3, curve_feed_mm_per_min): the fallback, with the default feed.
       {"curve_min_feed_mm_per_min", {c.probe.curve_min_feed_mm_per_min, p0.curve_min_feed_mm_per_min}}});
  EXPECT_EQ(to_string(c.probe.method), keys::kProbeMethod.text_fallback());
  EXPECT_EQ(to_string(p0.method), keys::kProbeMethod.text_fallback());
  expect_key_defaults(table_named("sample"),
                      {{"poisson_ratio", {c.sample.poisson_ratio, SampleConfig{}.poisson_ratio}}});
  EXPECT_FALSE(c.sample.thickness_mm) << "a half-space by default";
  EXPECT_TRUE(c.sample.bonded);
  EXPECT_EQ(c.robot.tip_radius_m, core::mm_to_m(1.5));
  EXPECT_EQ(to_string(c.probe.on_safety_limit), keys::kOnSafetyLimit.text_fallback());
  EXPECT_EQ(to_string(p0.on_safety_limit), keys::kOnSafetyLimit.text_fallback());

  expect_key_defaults(
      table_named("tare"),
      {{"readings", {static_cast<double>(c.tare.readings), static_cast<double>(TareConfig{}.readings)}}});
  EXPECT_EQ(to_string(c.tare.policy), keys::kTarePolicy.text_fallback());
  EXPECT_EQ(to_string(TareConfig{}.policy), keys::kTarePolicy.text_fallback());

  expect_key_defaults(table_named("scan"), {{"max_hold_s", {c.scan.max_hold_s, SessionConfig{}.max_hold_s}}});
  EXPECT_EQ(to_string(c.scan.strategy), keys::kStrategy.text_fallback());
  EXPECT_EQ(to_string(SessionConfig{}.strategy), keys::kStrategy.text_fallback());
  EXPECT_EQ(c.scan.operator_name, keys::kOperator.text_fallback());
  EXPECT_EQ(c.scan.sample_name, keys::kSample.text_fallback());
  EXPECT_EQ(c.scan.notes, keys::kNotes.text_fallback());

  EXPECT_EQ(c.calibration.rig, keys::kCalibrationRig.text_fallback());
  EXPECT_EQ(CalibrationConfig{}.rig, keys::kCalibrationRig.text_fallback());

  // The simulated stage's 3000 mm/min does not cap the 15 mm/s; a 1 mm step does not narrow the bin.
  const ContinuousConfig k0;
  expect_key_defaults(
      table_named("continuous"),
      {{"speed_mm_per_s", {c.continuous.speed_mm_per_s, k0.speed_mm_per_s}},
       {"bin_mm", {c.continuous.bin_mm, k0.bin_mm}},
       {"registration_step_mm", {c.continuous.registration_step_mm, k0.registration_step_mm}},
       {"registration_contact_sigma_mm",
        {c.continuous.registration_contact_sigma_mm, k0.registration_contact_sigma_mm}},
       {"max_depth_error_mm", {c.continuous.max_depth_error_mm, k0.max_depth_error_mm}},
       {"tare_interval_s", {c.continuous.tare_interval_s, k0.tare_interval_s}},
       {"tare_readings",
        {static_cast<double>(c.continuous.tare_readings), static_cast<double>(k0.tare_readings)}}});
}

TEST(ConfigDefaults, AnAbsentAdaptiveTableReadsAsItsKeyListsDefaults) {
  const adaptive::AdaptivePlannerOptions o = parse_scan_config(kMinimalScan).adaptive;
  const adaptive::AdaptivePlannerOptions planner;
  const auto mm = [](double m) { return core::m_to_mm(m); };
  expect_key_defaults(
      adaptive_key_table(),
      {{"budget_fraction", {o.budget_fraction, planner.budget_fraction}},
       {"seed_spacing_mm", {o.seed_spacing_mm, planner.seed_spacing_mm}},
       {"initial_length_scale_mm", {o.initial_length_scale_mm, planner.initial_length_scale_mm}},
       {"length_scale_min_mm", {mm(o.fit.length_scale_min_m), mm(planner.fit.length_scale_min_m)}},
       {"length_scale_max_mm", {mm(o.fit.length_scale_max_m), mm(planner.fit.length_scale_max_m)}},
       {"refit_every", {static_cast<double>(o.refit_every), static_cast<double>(planner.refit_every)}},
       {"max_fit_points",
        {static_cast<double>(o.max_fit_points), static_cast<double>(planner.max_fit_points)}},
       {"straddle_z", {o.acquisition.straddle_z, planner.acquisition.straddle_z}},
       {"peak_kappa", {o.acquisition.peak_kappa, planner.acquisition.peak_kappa}},
       {"peak_window_mm", {o.acquisition.peak_window_mm, planner.acquisition.peak_window_mm}},
       {"threshold_mad_multiple",
        {o.acquisition.threshold_mad_multiple, planner.acquisition.threshold_mad_multiple}},
       {"threshold_range_fraction",
        {o.acquisition.threshold_range_fraction, planner.acquisition.threshold_range_fraction}},
       {"travel_penalty", {o.acquisition.travel_penalty, planner.acquisition.travel_penalty}}},
      // A scan's seed lattice is finer than the planner's own default (adaptive_config.hpp).
      {"seed_spacing_mm"});
  EXPECT_FALSE(o.stop_max_std_n_per_mm.has_value());
  EXPECT_EQ(adaptive::to_string(o.kernel), adaptive_key_table().at("kernel").text_fallback());
  EXPECT_EQ(adaptive::to_string(planner.kernel), adaptive_key_table().at("kernel").text_fallback());
}

TEST(ConfigDefaults, AMinimalValidationPlanReadsAsTheKeyListsDefaults) {
  const procedures::ValidationPlan plan = procedures::parse_validation_plan(
      "[[configurations]]\ntheta_deg = 60\ndelta_deg = 0\ndirection_deg = 0\n", "plan.toml");
  const procedures::ValidationPlan p0;
  const config::KeyTable& root = *procedures::validation_plan_key_tables().front();
  expect_key_defaults(
      root,
      {{"repeats", {static_cast<double>(plan.repeats), static_cast<double>(p0.repeats)}},
       {"readings", {static_cast<double>(plan.readings), static_cast<double>(p0.readings)}},
       {"tare_readings", {static_cast<double>(plan.tare_readings), static_cast<double>(p0.tare_readings)}},
       {"settle_s", {plan.settle_s, p0.settle_s}}});
  EXPECT_EQ(plan.configurations.at(0).loads_g, procedures::table_iv_plan().configurations.at(0).loads_g);
}

}  // namespace
}  // namespace palp::scan
