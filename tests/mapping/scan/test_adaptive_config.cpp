// The [adaptive] table: documented defaults, every key, strict errors with the full dotted key,
// and the factory building the adaptive sequence from a scan configuration.

#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/adaptive_config.hpp"
#include "palp/mapping/scan/plan/adaptive_sequence.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/sequence_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {
namespace {

constexpr const char* kScan = R"(
[scan]
strategy = "adaptive"

[region]
origin_mm = [10, 10]
size_mm = [80, 25]
safe_z_mm = 20
)";

TEST(AdaptiveConfig, AbsentTableGivesTheDocumentedDefaults) {
  const adaptive::AdaptivePlannerOptions o = parse_adaptive_options("", 1.0);
  EXPECT_DOUBLE_EQ(o.budget_fraction, 0.25);
  EXPECT_FALSE(o.stop_max_std_n_per_mm.has_value());
  EXPECT_DOUBLE_EQ(o.seed_spacing_mm, 4.0);
  EXPECT_EQ(o.kernel, adaptive::KernelType::matern52);
  EXPECT_DOUBLE_EQ(o.initial_length_scale_mm, 3.0);
  EXPECT_NEAR(o.fit.length_scale_min_m, 1e-3, 1e-15);
  EXPECT_NEAR(o.fit.length_scale_max_m, 30e-3, 1e-15);
  EXPECT_EQ(o.refit_every, 20);
  EXPECT_EQ(o.max_fit_points, 250);
  EXPECT_DOUBLE_EQ(o.acquisition.straddle_z, 1.96);
  EXPECT_DOUBLE_EQ(o.acquisition.peak_kappa, 1.96);
  EXPECT_DOUBLE_EQ(o.acquisition.peak_window_mm, 3.0);
  EXPECT_DOUBLE_EQ(o.acquisition.threshold_mad_multiple, 4.0);
  EXPECT_DOUBLE_EQ(o.acquisition.threshold_range_fraction, 0.1);
  EXPECT_DOUBLE_EQ(o.acquisition.travel_penalty, 0.05);
  // An empty table is the same as none.
  EXPECT_DOUBLE_EQ(default_adaptive_options().seed_spacing_mm, o.seed_spacing_mm);
}

TEST(AdaptiveConfig, EveryKeyIsRead) {
  const std::string t = (R"(
budget_fraction = 0.2
stop_max_std_n_per_mm = 0.01
seed_spacing_mm = 6
kernel = "squared_exponential"
initial_length_scale_mm = 2.5
length_scale_min_mm = 0.8
length_scale_max_mm = 12
refit_every = 7
max_fit_points = 100
straddle_z = 1.5
peak_kappa = 2
peak_window_mm = 4
threshold_mad_multiple = 3
threshold_range_fraction = 0.2
travel_penalty = 0
)");
  const adaptive::AdaptivePlannerOptions o = parse_adaptive_options(t, 1.0);
  EXPECT_DOUBLE_EQ(o.budget_fraction, 0.2);
  ASSERT_TRUE(o.stop_max_std_n_per_mm.has_value());
  EXPECT_DOUBLE_EQ(*o.stop_max_std_n_per_mm, 0.01);
  EXPECT_DOUBLE_EQ(o.seed_spacing_mm, 6.0);
  EXPECT_EQ(o.kernel, adaptive::KernelType::squared_exponential);
  EXPECT_DOUBLE_EQ(o.initial_length_scale_mm, 2.5);
  EXPECT_NEAR(o.fit.length_scale_min_m, 0.8e-3, 1e-15);
  EXPECT_NEAR(o.fit.length_scale_max_m, 12e-3, 1e-15);
  EXPECT_EQ(o.refit_every, 7);
  EXPECT_EQ(o.max_fit_points, 100);
  EXPECT_DOUBLE_EQ(o.acquisition.straddle_z, 1.5);
  EXPECT_DOUBLE_EQ(o.acquisition.peak_kappa, 2.0);
  EXPECT_DOUBLE_EQ(o.acquisition.peak_window_mm, 4.0);
  EXPECT_DOUBLE_EQ(o.acquisition.threshold_mad_multiple, 3.0);
  EXPECT_DOUBLE_EQ(o.acquisition.threshold_range_fraction, 0.2);
  EXPECT_DOUBLE_EQ(o.acquisition.travel_penalty, 0.0);
}

TEST(AdaptiveConfig, BadTablesNameTheFullKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bogus = 1", "adaptive.bogus"},
      {"budget_fraction = 0", "adaptive.budget_fraction"},
      {"budget_fraction = 1.5", "adaptive.budget_fraction"},
      {"budget_fraction = \"quarter\"", "adaptive.budget_fraction"},
      {"stop_max_std_n_per_mm = 0", "adaptive.stop_max_std_n_per_mm"},
      {"seed_spacing_mm = 0.5", "adaptive.seed_spacing_mm"},  // finer than the 1 mm grid
      {"seed_spacing_mm = 60", "adaptive.seed_spacing_mm"},
      {"kernel = \"rbf\"", "adaptive.kernel"},
      {"kernel = 3", "adaptive.kernel"},
      {"initial_length_scale_mm = -1", "adaptive.initial_length_scale_mm"},
      {"length_scale_min_mm = 10\nlength_scale_max_mm = 5", "adaptive.length_scale_min_mm"},
      {"refit_every = 0", "adaptive.refit_every"},
      {"refit_every = 2.5", "adaptive.refit_every"},
      {"max_fit_points = 1", "adaptive.max_fit_points"},
      {"straddle_z = -0.1", "adaptive.straddle_z"},
      {"peak_kappa = 11", "adaptive.peak_kappa"},
      {"peak_window_mm = -1", "adaptive.peak_window_mm"},
      {"threshold_mad_multiple = -1", "adaptive.threshold_mad_multiple"},
      {"threshold_range_fraction = 2", "adaptive.threshold_range_fraction"},
      {"travel_penalty = -0.5", "adaptive.travel_penalty"},
      {"[nested]\nx = 1", "adaptive.nested"},
  };
  for (const auto& [text, key] : cases) {
    const std::string& t = text;
    try {
      (void)parse_adaptive_options(t, 1.0);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(e.key(), key) << text << ": " << e.what();
      EXPECT_FALSE(e.reason().empty());
    }
  }
}

TEST(AdaptiveConfig, SeedSpacingIsCheckedAgainstTheRegionStep) {
  const std::string t = "seed_spacing_mm = 1.5";
  EXPECT_DOUBLE_EQ(parse_adaptive_options(t, 1.0).seed_spacing_mm, 1.5);
  EXPECT_THROW((void)parse_adaptive_options(t, 2.0), core::ConfigError);
}

TEST(AdaptiveConfig, FactoryBuildsTheAdaptiveSequenceFromTheScanConfig) {
  const ScanConfig config = parse_scan_config(kScan, "adaptive.toml");
  const auto sequence = make_probe_sequence(config, plan_scan(config));
  EXPECT_STREQ(sequence->strategy_name(), "adaptive");
  EXPECT_EQ(sequence->planned_points(), 81 * 26 / 4);  // floor(0.25 * 2106)
  EXPECT_NE(dynamic_cast<AdaptiveSequence*>(sequence.get()), nullptr);

  const ScanConfig tenth =
      parse_scan_config(std::string(kScan) + "\n[adaptive]\nbudget_fraction = 0.1\n", "a.toml");
  EXPECT_EQ(make_probe_sequence(tenth, plan_scan(tenth))->planned_points(), 210);

  const ScanConfig raster = parse_scan_config(R"(
[region]
origin_mm = [10, 10]
size_mm = [80, 25]
safe_z_mm = 20
)",
                                              "raster.toml");
  const auto r = make_probe_sequence(raster, plan_scan(raster));
  EXPECT_STREQ(r->strategy_name(), "raster");
  EXPECT_EQ(r->planned_points(), 2106);
}

TEST(AdaptiveConfig, ScanConfigRejectsABadTableWithItsKey) {
  // Refused while the scan config is read, so `plan` and `scan` stop before any device.
  try {
    (void)parse_scan_config(std::string(kScan) + "\n[adaptive]\nseed_spacing = 4\n", "bad.toml");
    ADD_FAILURE() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.key(), "adaptive.seed_spacing");
  }
}

}  // namespace
}  // namespace palp::scan
