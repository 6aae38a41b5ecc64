// The maps of an adaptive scan from the command line: `palpate scan` of an adaptive config ends
// with the posterior-mean map (with peaks) and the posterior-std image, both stored in the maps
// table; making the map again from the database (what `palpate map ID` does) gives the same peaks.

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "map_report.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "test_cli_scan_support.hpp"

namespace palp::cli {
namespace {

using ::testing::HasSubstr;
using testing::run_cli;
using testing::ScratchDir;

TEST(AdaptiveScanMaps, ScanStoresPosteriorMeanAndStdMaps) {
  ScratchDir dir;
  const std::string db_path = dir.file("adaptive.db");
  const auto r = run_cli({"scan", "--config", std::string(PALP_FIXTURES_DIR) + "/adaptive_small_phantom.toml",
                          "--db", db_path, "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("adaptive"));
  EXPECT_THAT(r.out, HasSubstr("100 samples"));
  EXPECT_THAT(r.out, HasSubstr("posterior std "));

  storage::Database db = storage::Database::open(db_path, {storage::OpenOptions::Mode::kExisting});
  storage::Repository repo(db);
  const auto maps = repo.list_maps(1);
  ASSERT_EQ(maps.size(), 3u);  // the stiffness, its posterior std and the curves' modulus
  std::set<std::string> kinds;
  for (const auto& m : maps) {
    kinds.insert(m.kind);
    EXPECT_TRUE(std::filesystem::exists(m.image_path)) << m.image_path;
    EXPECT_TRUE(std::filesystem::exists(m.grid_csv_path)) << m.grid_csv_path;
    EXPECT_TRUE(std::filesystem::exists(m.grid_raw_path)) << m.grid_raw_path;
  }
  EXPECT_EQ(kinds, (std::set<std::string>{"stiffness", "posterior_std", "modulus"}));
  const auto of_kind = [&](const std::string& kind) {
    return *std::find_if(maps.begin(), maps.end(), [&](const auto& m) { return m.kind == kind; });
  };
  const auto stiffness = of_kind("stiffness");
  const auto posterior_std = of_kind("posterior_std");
  const auto peaks = repo.list_peaks(stiffness.id);
  EXPECT_EQ(peaks.size(), 2u);  // the fixture's two balls
  EXPECT_TRUE(repo.list_peaks(posterior_std.id).empty());

  // Again from the database, as `palpate map ID` does: the replayed posterior gives the same peaks.
  scan::MapRequest request;
  request.scan_id = 1;
  request.image = dir.file("again.png");
  const scan::MapReport again = scan::make_scan_map(repo, request);
  EXPECT_EQ(again.posterior_std_image.filename(), "again_std.png");
  EXPECT_TRUE(std::filesystem::exists(again.posterior_std_image));
  EXPECT_GT(again.posterior_std_map_id, again.map_id);
  ASSERT_EQ(again.peaks.size(), peaks.size());
  for (std::size_t i = 0; i < peaks.size(); ++i) {
    EXPECT_NEAR(again.peaks[i].x_mm, peaks[i].x_mm, 1e-9);
    EXPECT_NEAR(again.peaks[i].y_mm, peaks[i].y_mm, 1e-9);
  }
  EXPECT_EQ(repo.list_maps(1).size(), 6u);  // three more rows: stiffness, posterior std, modulus
}

}  // namespace
}  // namespace palp::cli
