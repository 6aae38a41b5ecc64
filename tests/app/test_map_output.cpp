// Where the map goes: `palpate scan --map-out` checks its folder before the scan starts; image
// and grid files are written whole or not at all; a map that cannot be written after a complete
// scan leaves the scan complete and says how to make it again; `palpate map` on a full disk
// leaves no truncated file behind.

#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "map_report.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"
#include "unprivileged.hpp"

namespace palp::cli {
namespace {

namespace fs = std::filesystem;
using ::palp::testing::names_in;
using testing::ChildSetup;
using testing::CliResult;
using ::testing::HasSubstr;
using testing::run_cli;
using testing::run_exe;
using testing::ScratchDir;

const std::string kFixtures = PALP_FIXTURES_DIR;
const std::string kOneBall = kFixtures + "/test_one_ball.toml";

TEST(MapOutput, ScanRefusesAMapFolderThatDoesNotExistBeforeScanning) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  testing::write_file(dir.file("a_file"), "not a folder");
  for (const std::string& image : {dir.file("no_such_folder/x.png"), dir.file("a_file/x.png")}) {
    SCOPED_TRACE(image);
    const CliResult r = run_cli({"scan", "--config", kOneBall, "--db", db, "--map-out", image, "--quiet"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr("--map-out"));
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(db)) << "nothing is written for a bad --map-out";
  }
  // An image path that is itself a folder.
  fs::create_directory(dir / "taken.png");
  const CliResult r =
      run_cli({"scan", "--config", kOneBall, "--db", db, "--map-out", dir.file("taken.png"), "--quiet"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--map-out"));
  EXPECT_FALSE(fs::exists(db));
}

TEST(MapOutput, ScanRefusesAReadOnlyMapFolderBeforeScanning) {
  ScratchDir dir;
  fs::permissions(dir.path(), fs::perms::all);  // the database's folder: writable by anyone
  const fs::path read_only = dir / "read_only";
  fs::create_directory(read_only);
  ::palp::testing::make_read_only(read_only);
  const std::string db = dir.file("scan.db");
  const auto r = run_exe(
      {"scan", "--config", kOneBall, "--db", db, "--map-out", (read_only / "x.png").string(), "--quiet"},
      dir.file("run"), std::chrono::seconds(60), ChildSetup{.uid = ::palp::testing::unprivileged_user()});
  if (r.code == testing::kChildSetupFailed) GTEST_SKIP() << "cannot run palpate as an unprivileged user here";
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--map-out"));
  EXPECT_FALSE(fs::exists(db)) << "nothing is written for a read-only --map-out";
  EXPECT_TRUE(fs::is_empty(read_only));
}

TEST(MapOutput, AMapThatCannotBeWrittenAfterTheScanKeepsTheScanComplete) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  // The field CSV's name is taken by a folder: the map fails after the whole scan is stored.
  fs::create_directory(dir / "x_map.csv");
  const CliResult r =
      run_cli({"scan", "--config", kOneBall, "--db", db, "--map-out", dir.file("x.png"), "--quiet"});
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_THAT(r.out, HasSubstr("scan 1 complete: 24 samples"));
  EXPECT_EQ(testing::scan_status(db, 1), "complete");
  EXPECT_THAT(r.err, HasSubstr("scan 1 is complete"));
  EXPECT_THAT(r.err, HasSubstr("x_map.csv"));
  EXPECT_THAT(r.err, HasSubstr("palpate map 1 --db " + db));
  EXPECT_TRUE(fs::is_directory(dir / "x_map.csv"));
  for (const auto& name : names_in(dir.path())) {
    EXPECT_THAT(name, ::testing::Not(HasSubstr(".tmp"))) << "a temporary file was left behind: " << name;
  }
  // The map can be made once the way is clear.
  fs::remove(dir / "x_map.csv");
  const CliResult again = run_cli({"map", "1", "--db", db, "--out", dir.file("x.png")});
  EXPECT_EQ(again.code, 0) << again.err;
  EXPECT_TRUE(fs::exists(dir / "x_map.csv"));
}

TEST(MapOutput, MapOnAFullDiskLeavesNoTruncatedFile) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  ASSERT_EQ(run_cli({"scan", "--config", kOneBall, "--db", db, "--no-map", "--quiet"}).code, 0);
  const fs::path maps = dir / "maps";
  fs::create_directory(maps);
  // Writes beyond 64 KB fail as on a full disk: the database is only read before the image
  // (about 500 KB) is written.
  const auto r = run_exe({"map", "1", "--db", db, "--out", (maps / "m.png").string()}, dir.file("map"),
                         std::chrono::seconds(60), ChildSetup{.file_size_limit = 64LL * 1024});
  ASSERT_NE(r.code, testing::kChildSetupFailed);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_THAT(r.err, HasSubstr("m.png"));
  EXPECT_TRUE(fs::is_empty(maps)) << "left behind: " << *names_in(maps).begin();
  // Nothing was recorded, and the map is made once there is room.
  const CliResult ok = run_cli({"map", "1", "--db", db, "--out", (maps / "m.png").string()});
  EXPECT_EQ(ok.code, 0) << ok.err;
  // The stiffness map, the modulus map and the fitted contacts' topography, each with its grids.
  std::set<std::string> expected;
  for (const std::string stem : {"m", "m_modulus", "m_contact"}) {
    expected.insert(stem + ".png");
    for (const char* grid : {"_grid.csv", "_map.csv", "_map.f32", "_map.f32.json"})
      expected.insert(stem + grid);
  }
  EXPECT_EQ(names_in(maps), expected);
}

// test_one_ball's world on a stage of `stage_mm` square, probing a region of `region_mm`
// square at 50 mm, with a one-step contact search (most points find no surface: flagged).
std::string wide_scan_config(const std::string& stage_mm, const std::string& region_mm) {
  std::string text = testing::read_fixture("test_one_ball.toml");
  text = testing::replace_once(
      text, "origin_mm = [71, 18.5]\nsize_mm = [10, 6]\nstep_mm = 2",
      "origin_mm = [0, 0]\nsize_mm = [" + region_mm + ", " + region_mm + "]\nstep_mm = 50");
  text = testing::replace_once(text, "approach_step_mm = 0.05\nsearch_range_mm = 15",
                               "approach_step_mm = 1\nsearch_range_mm = 1");
  text = testing::replace_once(text, "policy = \"every_row\"", "policy = \"once\"");
  text = testing::replace_once(text, "max_mm = [100, 50, 40]",
                               "max_mm = [" + stage_mm + ", " + stage_mm + ", 40]");
  return text + "\n[adaptive]\nseed_spacing_mm = 50\n";  // its default, 4 mm, is below this step
}

TEST(MapOutput, AMapOfTooManyValuesIsRefusedNamingAResolutionThatFits) {
  ASSERT_EQ(scan::kMaxMapValues, 20'000'000);
  ScratchDir dir;
  const std::string config = dir.file("wide.toml");
  testing::write_file(config, wide_scan_config("200", "150"));  // 4 x 4 points over 150 mm
  const std::string db = dir.file("scan.db");
  // Off the phantom, no point touches anything: the scan says so (exit 1) and is stored.
  const CliResult scan = run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"});
  ASSERT_EQ(scan.code, 1) << scan.err;
  ASSERT_EQ(testing::scan_status(db, 1), "complete");
  // At 0.02 mm: 7501 x 7501 values.
  const CliResult r =
      run_cli({"map", "1", "--db", db, "--resolution-mm", "0.02", "--out", dir.file("m.png")});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--resolution-mm"));
  EXPECT_THAT(r.err, HasSubstr("56265001 values"));
  EXPECT_THAT(r.err, HasSubstr("use 0.05 mm or coarser"));
  EXPECT_FALSE(fs::exists(dir / "m.png"));
}

TEST(MapOutput, AScanWhoseMapWouldNotFitEndsCompleteWithTheResolutionToUse) {
  ScratchDir dir;
  const std::string config = dir.file("huge.toml");
  testing::write_file(config, wide_scan_config("5000", "4500"));  // 91 x 91 points over 4.5 m
  const std::string db = dir.file("scan.db");
  const CliResult r = run_cli({"scan", "--config", config, "--db", db, "--quiet"});
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_EQ(testing::scan_status(db, 1), "complete");
  EXPECT_THAT(r.err,
              HasSubstr("scan 1 is complete, but its map at 0.1 mm would have more than 20000000 values"))
      << r.err;
  EXPECT_THAT(r.err, HasSubstr("palpate map 1 --db " + db + " --resolution-mm 2"));
}

}  // namespace
}  // namespace palp::cli
