// The map's acceptance, measured on the simulator: full raster scans of the three phantom
// fixtures (as `palpate scan` runs them), mapped by make_scan_map and scored against the
// simulator's ground truth in stage XY.
//   paper phantom:   exactly three peaks, each within 0.5 mm of its ball's centre, diameters
//                    ranked in the balls' size order;
//   uniform phantom: no peak;
//   tilted phantom:  the same as the paper phantom.

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <numeric>
#include <set>

#include <fmt/format.h>

#include "test_acceptance_support.hpp"

namespace palp::cli::testing {
namespace {

constexpr double kLocationToleranceMm = 0.5;

// Prints the figures (for the report) and checks the acceptance for a phantom with balls.
void expect_balls_found(const SimulatedScan& scan, const std::string& what) {
  ASSERT_EQ(scan.end, scan::ScanEnd::kComplete) << what;
  ASSERT_EQ(scan.balls.size(), 3u) << what << ": the fixture has the paper's three balls";
  EXPECT_EQ(scan.map.peaks.size(), 3u) << what << ": peaks " << nlohmann::json(scan.map.peaks).dump();
  const auto matches = match_balls(scan);
  std::set<std::size_t> used;
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const Ball& b = scan.balls[i];
    const PeakMatch& m = matches[i];
    std::cout << fmt::format(
        "[ figures  ] {}: ball {:.2f} mm at stage ({:.2f}, {:.2f}): peak {} error {:.3f} mm, "
        "diameter {:.2f} mm\n",
        what, b.diameter_mm, b.stage_xy_mm.x(), b.stage_xy_mm.y(), m.peak + 1, m.error_mm, m.diameter_mm);
    EXPECT_LT(m.error_mm, kLocationToleranceMm) << what << ": ball of " << b.diameter_mm << " mm";
    used.insert(m.peak);
  }
  EXPECT_EQ(used.size(), matches.size()) << what << ": every ball has its own peak";
  // Diameters in the balls' size order.
  std::vector<std::size_t> by_size(scan.balls.size());
  std::iota(by_size.begin(), by_size.end(), 0);
  std::sort(by_size.begin(), by_size.end(), [&](std::size_t a, std::size_t b) {
    return scan.balls[a].diameter_mm < scan.balls[b].diameter_mm;
  });
  for (std::size_t k = 1; k < by_size.size(); ++k) {
    EXPECT_LT(matches[by_size[k - 1]].diameter_mm, matches[by_size[k]].diameter_mm)
        << what << ": peak of the " << scan.balls[by_size[k - 1]].diameter_mm << " mm ball vs the "
        << scan.balls[by_size[k]].diameter_mm << " mm one";
  }
}

TEST(AcceptanceMap, PaperPhantomGivesThreePeaksOnTheBalls) {
  ScratchDir folder;
  const SimulatedScan scan =
      run_simulated_scan("paper_phantom.toml", folder.file("scan.db"), folder.file("map.png"));
  expect_balls_found(scan, "paper phantom");
}

TEST(AcceptanceMap, UniformPhantomGivesNoPeak) {
  ScratchDir folder;
  const SimulatedScan scan =
      run_simulated_scan("uniform_phantom.toml", folder.file("scan.db"), folder.file("map.png"));
  ASSERT_EQ(scan.end, scan::ScanEnd::kComplete);
  EXPECT_TRUE(scan.balls.empty());
  EXPECT_TRUE(scan.map.peaks.empty()) << nlohmann::json(scan.map.peaks).dump();
}

TEST(AcceptanceMap, TiltedPhantomGivesTheSameAsTheFlatOne) {
  ScratchDir folder;
  const SimulatedScan scan =
      run_simulated_scan("tilted_phantom.toml", folder.file("scan.db"), folder.file("map.png"));
  expect_balls_found(scan, "tilted phantom");
}

}  // namespace
}  // namespace palp::cli::testing
