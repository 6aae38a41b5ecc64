// Acceptance on the simulator: the adaptive strategy, through the ordinary session and
// the map's own peak finder, finds every inclusion within 1 mm with no false peak using at most
// 25% of the raster's probes, on the paper phantom, five seeded random phantoms (two to four
// balls of 5-13 mm, tops 0.5-2 mm deep) and the hardest hand-made case (fixtures/
// adaptive_deep_phantom.toml). Everything is seeded: the figures are reproducible.

#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "palp/mapping/compare/compare.hpp"
#include "test_adaptive_session_support.hpp"

namespace palp::scan {
namespace {

using adaptive_testing::read_fixture;
using adaptive_testing::ScratchFolder;

compare::StrategyRun run_adaptive(const std::string& config_text, const std::string& label) {
  ScratchFolder folder;
  const ScanConfig config = parse_scan_config(config_text, label);
  compare::StrategyRun run = compare::run_simulated_strategy(config, Strategy::kAdaptive,
                                                             (folder.path() / "acceptance.db").string());
  std::printf(
      "  %-28s %d balls: %d probes (%.1f%% of %d), %.0f s simulated, max error %.2f mm, %d missed, %d "
      "false\n",
      label.c_str(), run.score.balls, run.probes,
      100.0 * run.probes / (config.region.nx() * config.region.ny()), config.region.nx() * config.region.ny(),
      run.duration_s, run.score.max_error_mm, run.score.missed, run.score.false_peaks);
  return run;
}

class AdaptiveAcceptance : public ::testing::TestWithParam<const char*> {};

TEST_P(AdaptiveAcceptance, EveryInclusionWithinOneMillimetreNoFalsePeakAQuarterOfTheProbes) {
  const std::string fixture = GetParam();
  const std::string text = read_fixture(fixture);
  const ScanConfig config = parse_scan_config(text, fixture);
  const int raster_probes = config.region.nx() * config.region.ny();
  const compare::StrategyRun run = run_adaptive(text, fixture);
  EXPECT_EQ(run.end, ScanEnd::kComplete);
  ASSERT_GE(run.score.balls, 2);
  EXPECT_LE(4 * run.probes, raster_probes);
  EXPECT_EQ(run.score.found, run.score.balls);
  EXPECT_EQ(run.score.missed, 0);
  EXPECT_EQ(run.score.false_peaks, 0);
  EXPECT_EQ(run.score.peaks_found, run.score.balls);
  EXPECT_LE(run.score.max_error_mm, 1.0);
}

INSTANTIATE_TEST_SUITE_P(Simulator, AdaptiveAcceptance,
                         ::testing::Values("paper_phantom.toml", "random_phantom_1.toml",
                                           "random_phantom_2.toml", "random_phantom_3.toml",
                                           "random_phantom_4.toml", "random_phantom_5.toml",
                                           "adaptive_deep_phantom.toml"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string name = info.param;
                           name = name.substr(0, name.find('.'));
                           return name;
                         });

TEST(AdaptiveAcceptanceControl, TooSmallABudgetMissesTheDeepBalls) {
  // The acceptance above is not automatic: with 5% of the raster (fewer probes than the seed
  // lattice) the weak deep balls are not located.
  const compare::StrategyRun run =
      run_adaptive(read_fixture("adaptive_deep_phantom.toml") + "\n[adaptive]\nbudget_fraction = 0.05\n",
                   "deep phantom, 5% budget");
  EXPECT_TRUE(run.score.missed > 0 || run.score.false_peaks > 0 || run.score.max_error_mm > 1.0);
}

}  // namespace
}  // namespace palp::scan
