// `palpate db push` end to end, the real executable against the real PostgreSQL test cluster: a
// real scan's file pushed whole and a rerun adding nothing; a push killed (SIGKILL) at random
// moments and run again giving an exact copy; a lost server ending the push with exit 4 and the
// rig's file untouched; `--follow` showing a scan live while it runs in another process and
// ending cleanly on SIGTERM; and the bad inputs.

#include <signal.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/storage_error.hpp"
#include "pg_private_cluster.hpp"
#include "pg_test_server.hpp"
#include "pushed_scans.hpp"
#include "scratch_dir.hpp"
#include "test_scan_e2e_support.hpp"
#include "wait_until.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using ::palp::testing::PgPrivateCluster;
using ::palp::testing::PgScratchSchema;
using ::palp::testing::ScratchDir;
using testing::Child;
using ::testing::HasSubstr;
using testing::run_exe;

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

storage::Database open_source(const std::string& path) {
  return storage::Database::open(path, {.mode = storage::OpenOptions::Mode::kReadOnly});
}

// Every scan of the rig's file is in the lab database, row for row.
void expect_exact_copy(const std::string& rig, const std::string& uri) {
  storage::Database source = open_source(rig);
  storage::Database lab = storage::Database::open(uri, {.mode = storage::OpenOptions::Mode::kRead});
  ::palp::testing::expect_all_scans_copied(source, lab);
}

// A rig's file with enough rows that a push of it takes many commits: a raster scan of samples
// with curves and a continuous scan of lines with readings, both complete, and one running.
void store_big_rig_file(const std::string& path) {
  storage::Database rig = storage::Database::open(path);
  ::palp::testing::store_raster_scan(rig, "rig-k", 20, 400, 40, storage::ScanStatus::kComplete);
  ::palp::testing::store_continuous_scan(rig, "rig-k", 60, 150, storage::ScanStatus::kComplete);
  ::palp::testing::store_raster_scan(rig, "rig-k", 10, 35, 20, storage::ScanStatus::kRunning);
}
constexpr std::int64_t kBigRigGroups = 400 + 60 + 35;  // samples and lines

// Samples and lines in the schema, or -1 while it has no tables.
std::int64_t groups_in(PgScratchSchema& schema) {
  try {
    return schema.query_int("SELECT (SELECT count(*) FROM " + schema.name() +
                            ".samples) + (SELECT count(*) FROM " + schema.name() + ".scan_lines)");
  } catch (const std::exception&) {
    return -1;
  }
}

TEST(CliDbPush, ARealScanArrivesWholeAndARerunAddsNothing) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  ScratchDir dir;
  const std::string rig = dir.file("rig.db");
  const auto scanned = run_exe({"scan", "--config", std::string(PALP_FIXTURES_DIR) + "/test_kill_resume.toml",
                                "--db", rig, "--no-map", "--quiet"},
                               dir.file("scan"), std::chrono::seconds(180));
  ASSERT_EQ(scanned.code, 0) << scanned.err;
  const std::string before = file_bytes(rig);

  const auto first = run_exe({"db", "push", "--db", rig, "--to", schema.uri()}, dir.file("push1"));
  ASSERT_EQ(first.code, 0) << first.err;
  storage::Database source = open_source(rig);
  const auto scans = storage::Repository(source).list_scans();
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_THAT(first.out, HasSubstr(scans[0].scan.uuid));
  EXPECT_THAT(first.out, HasSubstr("complete), new: 60 samples"));
  expect_exact_copy(rig, schema.uri());

  const auto again = run_exe({"db", "push", "--db", rig, "--to", schema.uri(), "--json"}, dir.file("push2"));
  ASSERT_EQ(again.code, 0) << again.err;
  const json pass = json::parse(again.out);
  ASSERT_EQ(pass["scans"].size(), 1u);
  EXPECT_EQ(pass["scans"][0]["uuid"], scans[0].scan.uuid);
  EXPECT_FALSE(pass["scans"][0]["created"].get<bool>());
  for (const auto& [table, n] : pass["scans"][0]["added"].items()) EXPECT_EQ(n.get<int>(), 0) << table;
  EXPECT_EQ(file_bytes(rig), before) << "the push wrote the rig's file";
}

TEST(CliDbPush, APushKilledAtRandomMomentsAndRunAgainGivesAnExactCopy) {
  PALP_REQUIRE_PG_SERVER();
  ScratchDir dir;
  const std::string rig = dir.file("rig.db");
  store_big_rig_file(rig);
  const std::string before = file_bytes(rig);
  int cut = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    PgScratchSchema schema;
    { storage::Database created = storage::Database::open(schema.uri()); }
    std::mt19937 rng(seed);
    // Killed once the lab has at least this many samples and lines: somewhere in the push.
    const std::int64_t at = std::uniform_int_distribution<std::int64_t>(1, kBigRigGroups - 1)(rng);
    {
      Child push(::palp::testing::palpate_args(
                     {"db", "push", "--db", rig, "--to", schema.uri(), "--rows-per-commit", "300"}),
                 dir.file("k.out"), dir.file("k.err"));
      ASSERT_TRUE(::palp::testing::wait_until(
          [&] { return groups_in(schema) >= at || push.wait_for(std::chrono::milliseconds(0)) != -1; }));
      push.send(SIGKILL);
      push.wait_for(std::chrono::seconds(30));
    }
    if (groups_in(schema) < kBigRigGroups) ++cut;
    const auto rerun = run_exe({"db", "push", "--db", rig, "--to", schema.uri()}, dir.file("rerun"),
                               std::chrono::seconds(120));
    ASSERT_EQ(rerun.code, 0) << rerun.err;
    expect_exact_copy(rig, schema.uri());
  }
  EXPECT_GT(cut, 0) << "every push finished before it was killed: nothing was tested";
  EXPECT_EQ(file_bytes(rig), before);
}

TEST(CliDbPush, ALostServerExitsFourAndTheRigsFileIsOnlyRead) {
  PALP_REQUIRE_PG_SERVER();  // the private cluster needs what the shared one needs
  ScratchDir dir;
  PgPrivateCluster cluster(dir.file("pg_state"));
  const std::string rig = dir.file("rig.db");
  store_big_rig_file(rig);
  const std::string before = file_bytes(rig);

  // Lost mid-push: the push ends with exit 4 naming the server.
  {
    Child push(::palp::testing::palpate_args(
                   {"db", "push", "--db", rig, "--to", cluster.uri(), "--rows-per-commit", "100"}),
               dir.file("l.out"), dir.file("l.err"));
    ASSERT_TRUE(::palp::testing::wait_until([&] {
      try {
        storage::Database lab =
            storage::Database::open(cluster.uri(), {.mode = storage::OpenOptions::Mode::kRead});
        storage::Repository repo(lab);
        const auto scans = repo.list_scans();
        return (!scans.empty() && scans.back().sample_count >= 20) ||
               push.wait_for(std::chrono::milliseconds(0)) != -1;
      } catch (const storage::StorageError&) {
        return push.wait_for(std::chrono::milliseconds(0)) != -1;
      }
    }));
    cluster.crash();
    const int code = push.wait_for(std::chrono::seconds(120));
    const std::string err = testing::read_file(dir.file("l.err"));
    EXPECT_EQ(code, 4) << err;
    EXPECT_THAT(err, HasSubstr("127.0.0.1:" + cluster.port()));
  }
  // Lost before: the push cannot start.
  const auto refused = run_exe({"db", "push", "--db", rig, "--to", cluster.uri()}, dir.file("gone"));
  EXPECT_EQ(refused.code, 4) << refused.err;
  EXPECT_EQ(file_bytes(rig), before) << "the push wrote the rig's file";

  cluster.restart();
  const auto rerun = run_exe({"db", "push", "--db", rig, "--to", cluster.uri()}, dir.file("back"),
                             std::chrono::seconds(120));
  ASSERT_EQ(rerun.code, 0) << rerun.err;
  expect_exact_copy(rig, cluster.uri());

  // A follower that loses the server ends the same way (it does not retry by itself).
  {
    Child follow(::palp::testing::palpate_args(
                     {"db", "push", "--db", rig, "--to", cluster.uri(), "--follow", "--interval", "0.05"}),
                 dir.file("f.out"), dir.file("f.err"));
    ASSERT_TRUE(::palp::testing::wait_until([&] {
      return !testing::read_file(dir.file("f.out")).empty() ||
             follow.wait_for(std::chrono::milliseconds(0)) != -1;
    })) << "the follower printed nothing";
    cluster.crash();
    EXPECT_EQ(follow.wait_for(std::chrono::seconds(120)), 4) << testing::read_file(dir.file("f.err"));
  }
  EXPECT_EQ(file_bytes(rig), before);
}

TEST(CliDbPush, SigintEndsAPushAtACommitAndARerunCompletesIt) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  ScratchDir dir;
  const std::string rig = dir.file("rig.db");
  store_big_rig_file(rig);
  { storage::Database created = storage::Database::open(schema.uri()); }
  {
    // One sample or line a transaction: hundreds of commits, and a signal ends it at the next.
    Child push(::palp::testing::palpate_args(
                   {"db", "push", "--db", rig, "--to", schema.uri(), "--rows-per-commit", "1"}),
               dir.file("i.out"), dir.file("i.err"));
    ASSERT_TRUE(::palp::testing::wait_until(
        [&] { return groups_in(schema) >= 1 || push.wait_for(std::chrono::milliseconds(0)) != -1; }));
    push.send(SIGINT);
    EXPECT_EQ(push.wait_for(std::chrono::seconds(60)), 130) << testing::read_file(dir.file("i.err"));
  }
  EXPECT_LT(groups_in(schema), kBigRigGroups);
  EXPECT_EQ(schema.query_int("SELECT count(*) FROM " + schema.name() + ".scans WHERE status = 'complete'"), 0)
      << "a scan says complete before its rows are in";
  const auto rerun = run_exe({"db", "push", "--db", rig, "--to", schema.uri()}, dir.file("rerun"),
                             std::chrono::seconds(120));
  ASSERT_EQ(rerun.code, 0) << rerun.err;
  expect_exact_copy(rig, schema.uri());
}

// The fixture's scan, its grid 18 rows high (180 points): several seconds of scanning.
std::string long_scan_config(const ScratchDir& dir) {
  std::string text = testing::read_fixture("test_kill_resume.toml");
  text = testing::replace_once(text, "[scan]\n", "[scan]\nrig = \"rig-live\"\n");
  text = testing::replace_once(text, "size_mm = [9, 5]", "size_mm = [9, 17]");
  const std::string path = dir.file("long.toml");
  testing::write_file(path, text);
  return path;
}

TEST(CliDbPush, FollowShowsARunningScanLiveAndEndsCleanlyOnSigterm) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  ScratchDir dir;
  const std::string rig = dir.file("rig.db");
  Child scan(::palp::testing::palpate_args(
                 {"scan", "--config", long_scan_config(dir), "--db", rig, "--no-map", "--quiet"}),
             dir.file("scan.out"), dir.file("scan.err"));
  ASSERT_TRUE(::palp::testing::wait_until([&] {
    return (testing::scan_status(rig, 1) == "running" && !testing::stored_samples(rig, 1).empty()) ||
           scan.wait_for(std::chrono::milliseconds(0)) != -1;
  })) << "the scan stored no sample";
  Child follow(::palp::testing::palpate_args(
                   {"db", "push", "--db", rig, "--to", schema.uri(), "--follow", "--interval", "0.05"}),
               dir.file("follow.out"), dir.file("follow.err"));

  // While the scan runs on the rig's file, the lab sees it running, with samples.
  std::int64_t live_samples = 0;
  ASSERT_TRUE(::palp::testing::wait_until([&] {
    const auto listed = run_exe({"scans", "--db", schema.uri(), "--json"}, dir.file("scans"));
    if (listed.code != 0) return false;
    const json scans = json::parse(listed.out)["scans"];
    if (scans.size() != 1 || scans[0]["status"] != "running") return false;
    live_samples = scans[0]["samples"].get<std::int64_t>();
    return live_samples > 0;
  })) << testing::read_file(dir.file("follow.err"));
  EXPECT_EQ(scan.wait_for(std::chrono::milliseconds(0)), -1) << "the scan ended before the lab saw it";
  EXPECT_LT(live_samples, 180);

  ASSERT_EQ(scan.wait_for(std::chrono::seconds(180)), 0) << testing::read_file(dir.file("scan.err"));
  ASSERT_TRUE(::palp::testing::wait_until([&] {
    const auto listed = run_exe({"scans", "--db", schema.uri(), "--json"}, dir.file("scans"));
    if (listed.code != 0) return false;
    const json scans = json::parse(listed.out)["scans"];
    return scans.size() == 1 && scans[0]["status"] == "complete" && scans[0]["samples"] == 180;
  })) << "the lab never saw the whole scan";
  follow.send(SIGTERM);
  EXPECT_EQ(follow.wait_for(std::chrono::seconds(60)), 0) << testing::read_file(dir.file("follow.err"));
  expect_exact_copy(rig, schema.uri());
}

TEST(CliDbPush, BadInputIsRefusedClearly) {
  ScratchDir dir;
  const std::string rig = dir.file("rig.db");
  {
    storage::Database db = storage::Database::open(rig);
    ::palp::testing::store_raster_scan(db, "rig-x", 3, 3, 2, storage::ScanStatus::kComplete);
  }
  const auto no_to = run_exe({"db", "push", "--db", rig}, dir.file("a"));
  EXPECT_EQ(no_to.code, 2);
  EXPECT_THAT(no_to.err, HasSubstr("--to"));

  const auto no_source =
      run_exe({"db", "push", "--db", dir.file("missing.db"), "--to", dir.file("lab.db")}, dir.file("b"));
  EXPECT_EQ(no_source.code, 2);
  EXPECT_THAT(no_source.err, HasSubstr("missing.db"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("lab.db"))) << "a target made for nothing";

  const auto itself = run_exe({"db", "push", "--db", rig, "--to", rig}, dir.file("c"));
  EXPECT_EQ(itself.code, 2);
  EXPECT_THAT(itself.err, HasSubstr("--to"));

  const auto no_scan =
      run_exe({"db", "push", "--db", rig, "--to", dir.file("lab.db"), "--scan", "99"}, dir.file("d"));
  EXPECT_EQ(no_scan.code, 2);
  EXPECT_THAT(no_scan.err, HasSubstr("99"));

  // Another file is a lab database too.
  const auto to_file = run_exe({"db", "push", "--db", rig, "--to", dir.file("lab.db")}, dir.file("e"));
  EXPECT_EQ(to_file.code, 0) << to_file.err;
  expect_exact_copy(rig, dir.file("lab.db"));
}

}  // namespace
}  // namespace palp::cli
