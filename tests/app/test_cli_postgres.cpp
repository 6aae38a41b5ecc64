// Every --db also takes a PostgreSQL URI: a scan of a small simulated phantom stored on the test
// cluster, then scans / show / map / export from the same URI; a scan killed with kill -9 and
// resumed loses and duplicates nothing; a second driver of a running scan is refused by the
// server's advisory lock; and each bad database (malformed URI, wrong password, unreachable
// server, another application's tables, a newer schema) ends the command with exit 4, a clear
// message and nothing written. The password never appears in any output.

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "listening_socket.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/storage_error.hpp"
#include "pg_test_server.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"
#include "wait_until.hpp"

namespace palp::cli {
namespace {

using ::palp::testing::PgScratchSchema;
using testing::Child;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::run_exe;
using testing::ScratchDir;

const std::string kConfig = std::string(PALP_FIXTURES_DIR) + "/test_kill_resume.toml";
constexpr std::size_t kPoints = 60;  // fixtures/test_kill_resume.toml: 10 x 6 points

// Scan 1's samples as (ix, iy) -> id, read through the storage seam; empty before it exists.
std::vector<storage::SampleRecord> samples_of(const std::string& uri) {
  try {
    storage::Database db = storage::Database::open(uri, {.mode = storage::OpenOptions::Mode::kRead});
    storage::Repository repo(db);
    if (!repo.get_scan(1)) return {};
    return repo.list_samples(1);
  } catch (const storage::StorageError&) {
    return {};  // not created yet
  }
}

std::string status_of(const std::string& uri) {
  try {
    storage::Database db = storage::Database::open(uri, {.mode = storage::OpenOptions::Mode::kRead});
    storage::Repository repo(db);
    const auto scan = repo.get_scan(1);
    return scan ? storage::to_string(scan->status) : "";
  } catch (const storage::StorageError&) {
    return "";
  }
}

std::vector<std::string> scan_args(const std::string& uri) {
  return {PALP_PALPATE_EXE, "scan", "--db", uri, "--config", kConfig, "--no-map", "--quiet"};
}

TEST(CliPostgres, AScanStoredOnTheServerIsListedShownMappedAndExported) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  ScratchDir dir;
  const std::string& uri = schema.uri();
  const auto scan = run_exe({"scan", "--db", uri, "--config", kConfig, "--no-map", "--quiet"},
                            dir.file("scan"), std::chrono::seconds(120));
  ASSERT_EQ(scan.code, 0) << scan.err;
  EXPECT_EQ(status_of(uri), "complete");
  EXPECT_EQ(samples_of(uri).size(), kPoints);

  const auto listed = run_exe({"scans", "--db", uri}, dir.file("scans"));
  ASSERT_EQ(listed.code, 0) << listed.err;
  EXPECT_THAT(listed.out, HasSubstr("complete"));
  const auto shown = run_exe({"show", "1", "--db", uri}, dir.file("show"));
  ASSERT_EQ(shown.code, 0) << shown.err;
  EXPECT_THAT(shown.out, HasSubstr(std::to_string(kPoints)));
  const std::string image = dir.file("scan_1.png");
  const auto mapped = run_exe({"map", "1", "--db", uri, "--out", image}, dir.file("map"));
  ASSERT_EQ(mapped.code, 0) << mapped.err;
  EXPECT_TRUE(std::filesystem::exists(image));
  const auto exported = run_exe({"export", "1", "--db", uri, "--format", "csv"}, dir.file("export"));
  ASSERT_EQ(exported.code, 0) << exported.err;
  std::size_t lines = 0;
  for (const char c : exported.out) lines += c == '\n' ? 1 : 0;
  EXPECT_EQ(lines, kPoints + 1) << "a header and one row per sample";
  // The map's record is stored on the server with the scan.
  storage::Database db = storage::Database::open(uri, {.mode = storage::OpenOptions::Mode::kRead});
  storage::Repository repo(db);
  const auto maps = repo.list_maps(1);
  ASSERT_FALSE(maps.empty());
  EXPECT_EQ(maps.front().kind, "stiffness");
  EXPECT_EQ(std::filesystem::path(maps.front().image_path).filename(), "scan_1.png");
}

TEST(CliPostgres, KilledMidScanAndResumedLosesAndDuplicatesNothing) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  ScratchDir dir;
  const std::string& uri = schema.uri();
  std::set<std::int64_t> committed_before_kill;
  {
    Child child(scan_args(uri), dir.file("run.out"), dir.file("run.err"));
    // Killed once some samples are committed and before the scan ends.
    ASSERT_TRUE(::palp::testing::wait_until(
        [&] { return samples_of(uri).size() >= 5 || child.wait_for(std::chrono::milliseconds(0)) != -1; }));
    ASSERT_EQ(child.kill9(), 128 + SIGKILL) << testing::read_file(dir.file("run.err"));
    for (const auto& s : samples_of(uri)) committed_before_kill.insert(s.id);
  }
  ASSERT_GE(committed_before_kill.size(), 5u);
  ASSERT_LT(committed_before_kill.size(), kPoints) << "the kill came after the scan ended";
  // Nobody holds the scan's lock: it shows as interrupted.
  const auto listed = run_exe({"scans", "--db", uri}, dir.file("scans"));
  EXPECT_THAT(listed.out, HasSubstr("interrupted")) << listed.out;
  const auto resumed = run_exe({"scan", "--resume", "1", "--db", uri, "--no-map", "--quiet"},
                               dir.file("resume"), std::chrono::seconds(120));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(status_of(uri), "complete");
  const auto samples = samples_of(uri);
  std::set<std::pair<int, int>> points;
  std::set<std::int64_t> ids;
  for (const auto& s : samples) {
    EXPECT_TRUE(points.insert({s.ix, s.iy}).second) << "duplicate sample at " << s.ix << ", " << s.iy;
    ids.insert(s.id);
  }
  EXPECT_EQ(points.size(), kPoints);
  for (const std::int64_t id : committed_before_kill)
    EXPECT_EQ(ids.count(id), 1u) << "sample " << id << " lost";
}

TEST(CliPostgres, ASecondDriverOfARunningScanIsRefusedByTheServersLock) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  ScratchDir dir;
  const std::string& uri = schema.uri();
  const std::string config = dir.file("long.toml");
  testing::write_file(config, testing::replace_once(testing::read_fixture("test_kill_resume.toml"),
                                                    "size_mm = [9, 5]", "size_mm = [9, 17]"));
  Child child({PALP_PALPATE_EXE, "scan", "--db", uri, "--config", config, "--no-map", "--quiet"},
              dir.file("run.out"), dir.file("run.err"));
  ASSERT_TRUE(::palp::testing::wait_until(
      [&] { return samples_of(uri).size() >= 2 || child.wait_for(std::chrono::milliseconds(0)) != -1; }));
  const auto second = run_exe({"scan", "--resume", "1", "--db", uri, "--no-map", "--quiet"},
                              dir.file("second"), std::chrono::seconds(30));
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_THAT(second.err, HasSubstr("scan 1 is being run by pid " + std::to_string(child.pid()) + " since "))
      << second.err;
  const auto listed = run_exe({"scans", "--db", uri}, dir.file("scans"));
  EXPECT_THAT(listed.out, HasSubstr("running"));
  EXPECT_EQ(child.wait_for(std::chrono::seconds(120)), 0) << testing::read_file(dir.file("run.err"));
  EXPECT_EQ(status_of(uri), "complete");
}

// Each bad database: exit 4 from scan (refused before the rig is opened) and from a reading command, a
// message with `expected`, and no table written.
void expect_refused(const std::string& uri, const std::string& expected, PgScratchSchema* schema) {
  ScratchDir dir;
  const std::int64_t tables_before = schema ? schema->tables() : 0;
  const auto scan =
      run_exe({"scan", "--db", uri, "--config", kConfig, "--no-map", "--quiet"}, dir.file("scan"));
  EXPECT_EQ(scan.code, 4) << scan.err;
  EXPECT_THAT(scan.err, HasSubstr(expected)) << scan.err;
  const auto listed = run_exe({"scans", "--db", uri}, dir.file("scans"));
  EXPECT_EQ(listed.code, 4) << listed.err;
  EXPECT_THAT(listed.err, HasSubstr(expected)) << listed.err;
  if (schema) EXPECT_EQ(schema->tables(), tables_before) << "something was written";
}

TEST(CliPostgres, AMalformedUriExitsFour) {
  expect_refused("postgresql://127.0.0.1:notaport/palpate_test", "not a valid PostgreSQL URI", nullptr);
}

TEST(CliPostgres, AnUnreachableServerExitsFourNamingTheHost) {
  std::uint16_t port = 0;
  {
    const ::palp::testing::ListeningSocket was_free;
    port = was_free.port();
  }
  expect_refused("postgresql://ada@127.0.0.1:" + std::to_string(port) + "/lab",
                 "cannot connect to the PostgreSQL server 127.0.0.1:" + std::to_string(port), nullptr);
}

TEST(CliPostgres, AWrongPasswordExitsFourAndIsNeverShown) {
  PALP_REQUIRE_PG_SERVER();
  const char* marker = "pw-marker-7c1e";
  ::setenv("PGPASSWORD", marker, 1);
  ScratchDir dir;
  const std::string uri = "postgresql://palpate_pw@127.0.0.1:" + ::palp::testing::pg_port() + "/palpate_test";
  const auto scan =
      run_exe({"scan", "--db", uri, "--config", kConfig, "--no-map", "--quiet"}, dir.file("scan"));
  const auto listed = run_exe({"scans", "--db", uri}, dir.file("scans"));
  const auto with_password_in_uri =
      run_exe({"scans", "--db", "postgresql://palpate_pw:" + std::string(marker) + "@127.0.0.1:1/x"},
              dir.file("inuri"));
  ::unsetenv("PGPASSWORD");
  EXPECT_EQ(scan.code, 4) << scan.err;
  EXPECT_THAT(scan.err, HasSubstr("password authentication failed")) << scan.err;
  EXPECT_EQ(listed.code, 4) << listed.err;
  EXPECT_EQ(with_password_in_uri.code, 4) << with_password_in_uri.err;
  EXPECT_THAT(with_password_in_uri.err, HasSubstr("a password in the URI is refused"));
  for (const auto* r : {&scan, &listed, &with_password_in_uri}) {
    EXPECT_THAT(r->out + r->err, Not(HasSubstr(marker))) << r->err;
  }
}

TEST(CliPostgres, ADatabaseOfAnotherApplicationExitsFourUntouched) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  schema.exec("CREATE TABLE " + schema.name() + ".orders (id INTEGER PRIMARY KEY)");
  expect_refused(schema.uri(), "a database of another application", &schema);
}

TEST(CliPostgres, ANewerSchemaExitsFourUntouched) {
  PALP_REQUIRE_PG_SERVER();
  PgScratchSchema schema;
  { storage::Database db = storage::Database::open(schema.uri()); }
  schema.exec("UPDATE " + schema.name() + ".palpate_schema SET version = 99");
  expect_refused(schema.uri(), "schema version 99 is newer", &schema);
  EXPECT_EQ(schema.query_int("SELECT version FROM " + schema.name() + ".palpate_schema"), 99);
  EXPECT_EQ(schema.query_int("SELECT count(*) FROM " + schema.name() + ".scans"), 0);
}

}  // namespace
}  // namespace palp::cli
