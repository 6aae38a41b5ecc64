// --db on every command that takes it: an empty value is named; a database on a read-only
// medium can be read, and writing to it says the medium is read-only; an empty file is an
// empty palpate database to every command. And counts read "1 point", not "1 points".

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"
#include "unprivileged.hpp"

namespace palp::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::palp::testing::names_in;
using testing::ChildSetup;
using testing::CliResult;
using testing::ExeResult;
using ::testing::HasSubstr;
using testing::run_cli;
using testing::ScratchDir;

const std::string kFixtures = PALP_FIXTURES_DIR;
const std::string kOneBall = kFixtures + "/test_one_ball.toml";

TEST(CliDb, AnEmptyDbValueIsNamedByEveryCommand) {
  const std::vector<std::vector<std::string>> commands{
      {"scans", "--db", ""},
      {"scans", "--db", "", "--json"},
      {"show", "1", "--db", ""},
      {"export", "1", "--format", "csv", "--db", ""},
      {"map", "1", "--db", ""},
      {"scan", "--config", kOneBall, "--db", "", "--quiet", "--no-map"},
      {"scan", "--resume", "1", "--db", ""},
      {"compare", "--config", kOneBall, "--db", ""},
  };
  for (const auto& args : commands) {
    SCOPED_TRACE(args.front());
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr("--db: must not be empty"));
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

TEST(CliDb, AnEmptyFileIsAnEmptyDatabaseToEveryCommand) {
  ScratchDir dir;
  const std::string empty = dir.file("empty.db");
  testing::write_file(empty, "");
  CliResult r = run_cli({"scans", "--db", empty});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "no scans in " + empty + "\n");
  r = run_cli({"scans", "--db", empty, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(json::parse(r.out).at("scans").empty()) << r.out;
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"show", "1", "--db", empty},
                                             {"export", "1", "--format", "csv", "--db", empty},
                                             {"map", "1", "--db", empty},
                                             {"scan", "--resume", "1", "--db", empty}}) {
    SCOPED_TRACE(args.front());
    r = run_cli(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr("no scan"));
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  EXPECT_EQ(fs::file_size(empty), 0u) << "looking at an empty file does not write it";
  EXPECT_EQ(names_in(dir.path()), std::set<std::string>{"empty.db"});
  // A scan makes it a palpate database.
  r = run_cli({"scan", "--config", kOneBall, "--db", empty, "--quiet", "--no-map"});
  EXPECT_EQ(r.code, 0) << r.err;
  r = run_cli({"scans", "--db", empty, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out).at("scans").size(), 1u);
}

// A closed database (one complete scan) in a folder the palpate under test cannot write.
class ReadOnlyMedia : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::permissions(dir_.path(), fs::perms::all);  // the scratch folder: writable by anyone
    fs::create_directory(media_);
    const CliResult r = run_cli({"scan", "--config", kOneBall, "--db", db(), "--quiet", "--no-map"});
    ASSERT_EQ(r.code, 0) << r.err;
    // The scan leaves the database alone: its run lock lives in the lock folder.
    ASSERT_EQ(names_in(media_), (std::set<std::string>{"scan.db"}));
    before_ = testing::read_file(db());
    ::palp::testing::make_read_only(media_);
  }
  ExeResult run(const std::vector<std::string>& args) {
    return testing::run_exe(args, dir_.file("run"), std::chrono::seconds(60),
                            ChildSetup{.uid = ::palp::testing::unprivileged_user()});
  }
  std::string db() const { return (media_ / "scan.db").string(); }
  void expect_untouched() {
    EXPECT_EQ(names_in(media_), (std::set<std::string>{"scan.db"}));
    EXPECT_EQ(testing::read_file(db()), before_);
  }

  ScratchDir dir_;
  fs::path media_ = dir_ / "media";
  std::string before_;
};

TEST_F(ReadOnlyMedia, ReadingCommandsWork) {
  ExeResult r = run({"scans", "--db", db()});
  if (r.code == testing::kChildSetupFailed) GTEST_SKIP() << "cannot run palpate as an unprivileged user here";
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("24/24"));
  r = run({"scans", "--db", db(), "--json"});
  EXPECT_EQ(r.code, 0) << r.err;
  r = run({"show", "1", "--db", db()});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("24 of 24 planned"));
  r = run({"export", "1", "--format", "csv", "--db", db()});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 25) << r.out;
  expect_untouched();
}

TEST_F(ReadOnlyMedia, WritingCommandsSayTheMediumIsReadOnly) {
  const std::string out_folder = dir_.file("maps");
  fs::create_directory(out_folder);
  fs::permissions(out_folder, fs::perms::all);
  const std::vector<std::vector<std::string>> commands{
      {"scan", "--config", kOneBall, "--db", db(), "--quiet"},
      {"scan", "--config", kOneBall, "--db", (media_ / "new.db").string(), "--quiet"},
      {"map", "1", "--db", db(), "--out", out_folder + "/m.png"},
  };
  for (const auto& args : commands) {
    SCOPED_TRACE(args.front() + " " + args[3]);
    const ExeResult r = run(args);
    if (r.code == testing::kChildSetupFailed)
      GTEST_SKIP() << "cannot run palpate as an unprivileged user here";
    EXPECT_EQ(r.code, 4) << r.err;
    EXPECT_THAT(r.err, HasSubstr("read-only"));
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  EXPECT_TRUE(fs::is_empty(out_folder));
  expect_untouched();
}

TEST(CliPlurals, OneOfAnythingIsSingular) {
  ScratchDir dir;
  const std::string config = dir.file("one_point.toml");
  testing::write_file(config, testing::replace_once(testing::read_fixture("test_one_ball.toml"),
                                                    "size_mm = [10, 6]", "size_mm = [0, 0]"));
  CliResult r = run_cli({"plan", "--config", config});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("1 x 1 = 1 point at"));
  EXPECT_THAT(r.out, HasSubstr("(1 tare)"));
  const std::string db = dir.file("scan.db");
  r = run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("(1 point, raster)"));
  EXPECT_THAT(r.out, HasSubstr("1 sample, 1 this run"));
  r = run_cli({"export", "1", "--format", "csv", "--db", db, "--out", dir.file("one.csv")});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("wrote 1 sample of scan 1"));
  for (const std::string& text : {r.out, r.err}) {
    EXPECT_THAT(text, ::testing::Not(HasSubstr("1 points")));
    EXPECT_THAT(text, ::testing::Not(HasSubstr("1 samples")));
  }
}

}  // namespace
}  // namespace palp::cli
