// SIGKILL and resume: the real `palpate scan` child is killed with kill -9 at seeded random
// moments and resumed each time until the scan completes. No committed sample may be lost
// or duplicated; the scan ends with exactly one sample per grid point.

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"

namespace palp::cli {
namespace {

using testing::Child;
using testing::scan_status;
using testing::ScratchDir;
using testing::stored_samples;

// fixtures/test_kill_resume.toml: 10 x 6 points, simulator clock scaled so that a whole
// scan takes ~3 s of wall time.
constexpr int kNx = 10;
constexpr int kNy = 6;

TEST(ScanKillResume, KilledAtRandomMomentsLosesAndDuplicatesNothing) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  const std::string config = std::string(PALP_FIXTURES_DIR) + "/test_kill_resume.toml";
  std::mt19937 rng(20261212);
  std::uniform_int_distribution<int> delay_ms(100, 900);

  std::set<std::int64_t> committed_before_kills;  // sample ids seen after each kill
  int kills = 0;
  int final_code = -1;
  for (int run = 0; run < 16 && final_code != 0; ++run) {
    const bool resume = !scan_status(db, 1).empty();
    std::vector<std::string> args{PALP_PALPATE_EXE, "scan", "--db", db, "--no-map", "--quiet"};
    if (resume) {
      args.insert(args.end(), {"--resume", "1"});
    } else {
      args.insert(args.end(), {"--config", config});
    }
    Child child(args, dir.file("run.out"), dir.file("run.err"));
    // The last runs are left to finish, so the loop ends even if the kills come early.
    const bool kill_this_run = run < 8;
    // Every other killed run is first let commit a sample, so that kills land mid-scan even when
    // a loaded machine takes longer than the random delays to start a process.
    if (kill_this_run && run % 2 == 1) {
      const std::size_t before = scan_status(db, 1).empty() ? 0 : stored_samples(db, 1).size();
      for (int waited = 0; waited < 1500 && child.wait_for(std::chrono::milliseconds(20)) == -1; ++waited) {
        if (!scan_status(db, 1).empty() && stored_samples(db, 1).size() > before) break;
      }
    }
    int code =
        child.wait_for(kill_this_run ? std::chrono::milliseconds(delay_ms(rng) / (run % 2 == 1 ? 3 : 1))
                                     : std::chrono::seconds(60));
    // The run may end by itself between the wait and the kill: then it is not a kill.
    if (code == -1 && kill_this_run) code = child.kill9();
    if (code == 128 + SIGKILL) {
      ++kills;
      if (scan_status(db, 1).empty()) continue;  // killed before the scan was recorded
      const auto samples = stored_samples(db, 1);
      std::set<std::pair<int, int>> points;
      for (const auto& s : samples) {
        EXPECT_TRUE(points.insert({s.ix, s.iy}).second) << "duplicate after kill " << kills;
        committed_before_kills.insert(s.id);
      }
      // The kill can land after the last sample was committed and the scan marked complete
      // (while the process exits): then there is nothing left to resume.
      if (scan_status(db, 1) == "complete") {
        final_code = 0;
        break;
      }
      // Otherwise a killed run leaves the scan "running" (nothing could mark it); resume accepts it.
      continue;
    }
    final_code = code;
    ASSERT_EQ(code, 0) << testing::read_file(dir.file("run.err"));
  }
  EXPECT_EQ(final_code, 0);
  EXPECT_GE(kills, 3) << "the scan must have been killed several times";

  EXPECT_EQ(scan_status(db, 1), "complete");
  const auto samples = stored_samples(db, 1);
  std::set<std::pair<int, int>> points;
  std::set<std::int64_t> ids;
  for (const auto& s : samples) {
    EXPECT_TRUE(points.insert({s.ix, s.iy}).second) << "duplicate sample at " << s.ix << ", " << s.iy;
    ids.insert(s.id);
  }
  EXPECT_EQ(samples.size(), static_cast<std::size_t>(kNx * kNy));
  EXPECT_EQ(points.size(), static_cast<std::size_t>(kNx * kNy));
  for (const std::int64_t id : committed_before_kills)
    EXPECT_EQ(ids.count(id), 1u) << "sample " << id << " lost";
  EXPECT_GT(committed_before_kills.size(), 0u);
  std::printf("kill -9: %d kills, %zu samples committed before them, %zu at the end\n", kills,
              committed_before_kills.size(), samples.size());
}

}  // namespace
}  // namespace palp::cli
