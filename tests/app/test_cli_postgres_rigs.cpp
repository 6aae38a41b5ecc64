// Several rigs on one PostgreSQL database, end to end: two `palpate scan` processes at once on
// one database store two scans, each whole and each under its rig's name; and a server lost
// mid-scan (pg_ctl stop -m immediate) ends the scan with exit 4 naming the database, keeps every
// committed sample, and a resume once the server is back completes the scan with no sample lost
// or duplicated. The lost server is a private cluster of this test, so that the shared one keeps
// serving the tests that run beside it.

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/storage_error.hpp"
#include "pg_private_cluster.hpp"
#include "pg_test_server.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"
#include "wait_until.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using ::palp::testing::PgScratchSchema;
using ::palp::testing::PrivateCluster;
using testing::Child;
using ::testing::HasSubstr;
using testing::run_exe;
using testing::ScratchDir;

constexpr std::size_t kLongPoints = 180;  // fixtures/test_kill_resume.toml's grid, 18 rows high

// The fixture's scan run by rig `rig`, its grid 18 rows high: several seconds of scanning, far
// longer than a second process takes to start.
std::string rig_config(const ScratchDir& dir, const std::string& rig) {
  std::string text = testing::read_fixture("test_kill_resume.toml");
  text = testing::replace_once(text, "[scan]\n", "[scan]\nrig = \"" + rig + "\"\n");
  text = testing::replace_once(text, "size_mm = [9, 5]", "size_mm = [9, 17]");
  const std::string path = dir.file(rig + ".toml");
  testing::write_file(path, text);
  return path;
}

// The scans stored, with their samples; empty while the database cannot be read (not created
// yet, or the server gone).
struct Stored {
  storage::ScanRecord scan;
  std::vector<storage::SampleRecord> samples;
};
std::vector<Stored> stored_scans(const std::string& uri) {
  try {
    storage::Database db = storage::Database::open(uri, {.mode = storage::OpenOptions::Mode::kRead});
    storage::Repository repo(db);
    std::vector<Stored> out;
    for (const auto& l : repo.list_scans()) out.push_back({l.scan, repo.list_samples(l.scan.id)});
    return out;
  } catch (const storage::StorageError&) {
    return {};
  }
}

std::size_t sample_count(const std::string& uri) {
  std::size_t n = 0;
  for (const auto& s : stored_scans(uri)) n += s.samples.size();
  return n;
}

// Each grid point once: the points, and fails the test on a second sample at one.
std::set<std::pair<int, int>> distinct_points(const std::vector<storage::SampleRecord>& samples) {
  std::set<std::pair<int, int>> points;
  for (const auto& s : samples) {
    EXPECT_TRUE(points.insert({s.ix, s.iy}).second)
        << "scan " << s.scan_id << ": a second sample at " << s.ix << ", " << s.iy;
  }
  return points;
}

TEST(CliPostgresRigs, TwoRigsScanIntoOneDatabaseAtOnce) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  ScratchDir dir;
  const std::string& uri = schema.uri();
  {
    // The schema exists before both start, so that neither waits on the other's creation.
    storage::Database db = storage::Database::open(uri);
  }
  Child a(
      {PALP_PALPATE_EXE, "scan", "--db", uri, "--config", rig_config(dir, "rig-a"), "--no-map", "--quiet"},
      dir.file("a.out"), dir.file("a.err"));
  Child b(
      {PALP_PALPATE_EXE, "scan", "--db", uri, "--config", rig_config(dir, "rig-b"), "--no-map", "--quiet"},
      dir.file("b.out"), dir.file("b.err"));
  // At once: both scans exist, and each has samples, while neither has finished.
  EXPECT_TRUE(::palp::testing::wait_until([&] {
    const auto scans = stored_scans(uri);
    return (scans.size() == 2 && !scans[0].samples.empty() && !scans[1].samples.empty()) ||
           a.wait_for(std::chrono::milliseconds(0)) != -1 || b.wait_for(std::chrono::milliseconds(0)) != -1;
  }));
  const auto both_running = stored_scans(uri);
  ASSERT_EQ(both_running.size(), 2u);
  EXPECT_LT(both_running[0].samples.size(), kLongPoints) << "the scans ran one after the other";
  EXPECT_LT(both_running[1].samples.size(), kLongPoints) << "the scans ran one after the other";
  EXPECT_EQ(a.wait_for(std::chrono::seconds(180)), 0) << testing::read_file(dir.file("a.err"));
  EXPECT_EQ(b.wait_for(std::chrono::seconds(180)), 0) << testing::read_file(dir.file("b.err"));

  const auto scans = stored_scans(uri);
  ASSERT_EQ(scans.size(), 2u);
  std::set<std::string> rigs;
  for (const auto& s : scans) {
    SCOPED_TRACE(s.scan.rig);
    rigs.insert(s.scan.rig);
    EXPECT_EQ(s.scan.status, storage::ScanStatus::kComplete);
    EXPECT_EQ(distinct_points(s.samples).size(), kLongPoints);
    for (const auto& sample : s.samples) EXPECT_EQ(sample.scan_id, s.scan.id);
  }
  EXPECT_EQ(rigs, (std::set<std::string>{"rig-a", "rig-b"}));
  EXPECT_NE(scans[0].scan.uuid, scans[1].scan.uuid);

  const auto only_b = run_exe({"scans", "--db", uri, "--rig", "rig-b", "--json"}, dir.file("scans"));
  ASSERT_EQ(only_b.code, 0) << only_b.err;
  const auto listed = json::parse(only_b.out)["scans"];
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0]["rig"], "rig-b");
  EXPECT_EQ(listed[0]["samples"].get<std::size_t>(), kLongPoints);
}

TEST(CliPostgresRigs, AServerLostMidScanExitsFourKeepsWhatWasCommittedAndResumes) {
  PALP_REQUIRE_PG_SERVER();  // the private cluster needs what the shared one needs
  ScratchDir dir;
  PrivateCluster cluster(dir);
  const std::string& uri = cluster.uri();
  std::set<std::int64_t> committed;
  {
    Child child({PALP_PALPATE_EXE, "scan", "--db", uri, "--config", rig_config(dir, "rig-lost"), "--no-map",
                 "--quiet"},
                dir.file("run.out"), dir.file("run.err"));
    ASSERT_TRUE(::palp::testing::wait_until(
        [&] { return sample_count(uri) >= 5 || child.wait_for(std::chrono::milliseconds(0)) != -1; }));
    for (const auto& s : stored_scans(uri).at(0).samples) committed.insert(s.id);
    cluster.crash();
    const int code = child.wait_for(std::chrono::seconds(120));
    const std::string err = testing::read_file(dir.file("run.err"));
    EXPECT_EQ(code, 4) << err;
    EXPECT_THAT(err, HasSubstr("127.0.0.1:" + cluster.port())) << "the message names the database: " << err;
  }
  ASSERT_GE(committed.size(), 5u);
  ASSERT_LT(committed.size(), kLongPoints) << "the server was lost after the scan ended";

  cluster.restart();
  const auto after = stored_scans(uri);
  ASSERT_EQ(after.size(), 1u);
  std::set<std::int64_t> kept;
  for (const auto& s : after[0].samples) kept.insert(s.id);
  for (const std::int64_t id : committed)
    EXPECT_EQ(kept.count(id), 1u) << "committed sample " << id << " lost";
  const std::size_t before_resume = after[0].samples.size();
  EXPECT_LT(before_resume, kLongPoints);

  const auto resumed =
      run_exe({"scan", "--resume", std::to_string(after[0].scan.id), "--db", uri, "--no-map", "--quiet"},
              dir.file("resume"), std::chrono::seconds(180));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  const auto done = stored_scans(uri);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].scan.status, storage::ScanStatus::kComplete);
  EXPECT_EQ(done[0].scan.rig, "rig-lost");
  EXPECT_EQ(distinct_points(done[0].samples).size(), kLongPoints);
  std::set<std::int64_t> ids;
  for (const auto& s : done[0].samples) ids.insert(s.id);
  for (const std::int64_t id : kept) EXPECT_EQ(ids.count(id), 1u) << "sample " << id << " lost on resume";
}

}  // namespace
}  // namespace palp::cli
