// `palpate scans`, `show` and `export` on a database written through the repository.

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <SQLiteCpp/Database.h>

#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "test_cli_scan_support.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using testing::read_file;
using testing::run_cli;
using testing::ScratchDir;

// Two scans: #1 complete with 6 samples (one flagged, one with no contact), #2 interrupted, empty.
struct Fixture {
  ScratchDir dir;
  std::string db = dir.file("scans.db");
  std::int64_t first = 0;
  std::int64_t second = 0;
  std::string first_uuid;

  Fixture() {
    storage::Database database = storage::Database::open(db);
    storage::Repository repo(database);
    storage::NewScan s;
    s.rig = "bench-1";
    s.operator_name = "ada";
    s.sample_name = "strip A";
    s.config_text = "[region]\norigin_mm = [0, 0]\n";
    s.software_version = "0.1.0";
    s.planned_points = 6;
    first = repo.create_scan(s);
    const std::vector<double> k = {0.30, 0.10, 0.50, 0.20};  // valid: median 0.25
    int order = 0;
    for (int iy = 0; iy < 2; ++iy) {
      for (int ix = 0; ix < 3; ++ix, ++order) {
        storage::SampleRecord r;
        r.scan_id = first;
        r.ix = ix;
        r.iy = iy;
        r.x_mm = 10.0 + ix;
        r.y_mm = 20.0 + iy;
        r.depth_mm = 0.5;
        r.probe_order = order;
        if (order < 4) {
          r.stiffness_n_per_mm = k[static_cast<std::size_t>(order)];
          r.normal_force_n = r.stiffness_n_per_mm * 0.5;
        } else if (order == 4) {
          r.stiffness_n_per_mm = 9.0;  // flagged: not part of the summary
          r.flags = storage::sample_flags::kSafetyLimit;
        } else {
          r.flags = storage::sample_flags::kNoContact;  // no stiffness at all
        }
        repo.insert_sample(r);
      }
    }
    repo.set_status(first, storage::ScanStatus::kComplete);
    storage::MapRecord map;
    map.scan_id = first;
    map.image_path = "map.png";
    repo.store_map(map, {storage::PeakRecord{.rank = 1,
                                             .x_mm = 11.0,
                                             .y_mm = 20.5,
                                             .stiffness_n_per_mm = 0.5,
                                             .prominence_n_per_mm = 0.3,
                                             .area_mm2 = 3.0,
                                             .diameter_mm = 2.0}});
    s.sample_name = "strip B";
    s.rig = "bench-2";
    second = repo.create_scan(s);
    repo.set_status(second, storage::ScanStatus::kInterrupted);
    first_uuid = repo.get_scan(first)->uuid;
  }
};

TEST(CliScans, JsonListsScansNewestFirstWithCounts) {
  Fixture f;
  const auto r = run_cli({"scans", "--db", f.db, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = json::parse(r.out);
  ASSERT_EQ(j["scans"].size(), 2u);
  EXPECT_EQ(j["scans"][0]["id"].get<std::int64_t>(), f.second);
  EXPECT_EQ(j["scans"][0]["status"], "interrupted");
  EXPECT_EQ(j["scans"][0]["samples"].get<int>(), 0);
  EXPECT_EQ(j["scans"][1]["id"].get<std::int64_t>(), f.first);
  EXPECT_EQ(j["scans"][1]["status"], "complete");
  EXPECT_EQ(j["scans"][1]["samples"].get<int>(), 6);
  EXPECT_EQ(j["scans"][1]["sample"], "strip A");
}

TEST(CliScans, TextTableHasOneRowPerScan) {
  Fixture f;
  const auto r = run_cli({"scans", "--db", f.db});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("STATUS"));
  EXPECT_THAT(r.out, HasSubstr("6/6"));
  EXPECT_THAT(r.out, HasSubstr("strip B"));
  EXPECT_THAT(r.out, HasSubstr("interrupted"));
}

TEST(CliScans, EachScanNamesItsRigAndRigFilters) {
  Fixture f;
  const auto all = run_cli({"scans", "--db", f.db});
  ASSERT_EQ(all.code, 0) << all.err;
  EXPECT_THAT(all.out, HasSubstr("RIG"));
  EXPECT_THAT(all.out, HasSubstr("bench-1"));
  EXPECT_THAT(all.out, HasSubstr("bench-2"));
  const auto text = run_cli({"scans", "--db", f.db, "--rig", "bench-2"});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("strip B"));
  EXPECT_THAT(text.out, ::testing::Not(HasSubstr("strip A")));
  const auto r = run_cli({"scans", "--db", f.db, "--rig", "bench-1", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = json::parse(r.out);
  ASSERT_EQ(j["scans"].size(), 1u);
  EXPECT_EQ(j["scans"][0]["id"].get<std::int64_t>(), f.first);
  EXPECT_EQ(j["scans"][0]["rig"], "bench-1");
  const auto none = run_cli({"scans", "--db", f.db, "--rig", "bench-9"});
  ASSERT_EQ(none.code, 0) << none.err;
  EXPECT_THAT(none.out, HasSubstr("no scans of rig bench-9"));
}

TEST(CliShow, SaysWhichRigRanTheScan) {
  Fixture f;
  const auto text = run_cli({"show", std::to_string(f.second), "--db", f.db});
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("rig         bench-2"));
  const auto r = run_cli({"show", std::to_string(f.first), "--db", f.db, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["scan"]["rig"], "bench-1") << r.out;
}

TEST(CliScans, MissingDatabaseIsAUsageErrorAndIsNotCreated) {
  ScratchDir dir;
  const std::string db = dir.file("none.db");
  const auto r = run_cli({"scans", "--db", db});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(r.out.empty());
  EXPECT_THAT(r.err, HasSubstr("--db"));
  EXPECT_FALSE(std::filesystem::exists(db));
}

TEST(CliScans, NewerOrForeignDatabaseExitsFourAndIsLeftByteIdentical) {
  Fixture f;
  {
    SQLite::Database raw(f.db, SQLite::OPEN_READWRITE);
    raw.exec("PRAGMA user_version = 42");
  }
  const std::string before = read_file(f.db);
  auto r = run_cli({"scans", "--db", f.db});
  EXPECT_EQ(r.code, 4);
  EXPECT_THAT(r.err, HasSubstr("newer"));
  EXPECT_TRUE(r.out.empty());
  EXPECT_EQ(read_file(f.db), before);

  const std::string text = f.dir.file("notes.txt");
  {
    std::ofstream out(text);
    out << "not a database\n";
  }
  r = run_cli({"show", "1", "--db", text});
  EXPECT_EQ(r.code, 4);
  EXPECT_THAT(r.err, HasSubstr(text));
  EXPECT_EQ(read_file(text), "not a database\n");
}

TEST(CliShow, JsonHasCountSummaryFlagsAndPeaks) {
  Fixture f;
  const auto r = run_cli({"show", std::to_string(f.first), "--db", f.db, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["scan"]["uuid"], f.first_uuid);
  EXPECT_EQ(j["samples"].get<int>(), 6);
  const auto& s = j["summary"];
  EXPECT_EQ(s["valid_samples"].get<int>(), 4);
  EXPECT_EQ(s["flagged_samples"].get<int>(), 2);
  EXPECT_DOUBLE_EQ(s["stiffness_n_per_mm"]["min"].get<double>(), 0.10);
  EXPECT_DOUBLE_EQ(s["stiffness_n_per_mm"]["median"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(s["stiffness_n_per_mm"]["max"].get<double>(), 0.50);
  EXPECT_EQ(s["flags"]["safety_limit"].get<int>(), 1);
  EXPECT_EQ(s["flags"]["no_contact"].get<int>(), 1);
  EXPECT_EQ(s["flags"]["device_error"].get<int>(), 0);
  ASSERT_EQ(j["maps"].size(), 1u);
  EXPECT_EQ(j["maps"][0]["image"], "map.png");
  ASSERT_EQ(j["maps"][0]["peaks"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["maps"][0]["peaks"][0]["diameter_mm"].get<double>(), 2.0);
}

TEST(CliShow, EmptyScanHasNullStiffnessSummary) {
  Fixture f;
  const auto r = run_cli({"show", std::to_string(f.second), "--db", f.db, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["samples"].get<int>(), 0);
  EXPECT_TRUE(j["summary"]["stiffness_n_per_mm"]["median"].is_null());
}

TEST(CliShow, ByUuidTextAndConfigText) {
  Fixture f;
  auto r = run_cli({"show", f.first_uuid, "--db", f.db});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("6 of 6 planned (4 valid, 2 flagged)"));
  EXPECT_THAT(r.out, HasSubstr("median 0.2500"));
  EXPECT_THAT(r.out, HasSubstr("safety_limit: 1"));
  r = run_cli({"show", "1", "--db", f.db, "--config-text"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "[region]\norigin_mm = [0, 0]\n");
}

TEST(CliShow, UnknownIdIsAUsageError) {
  Fixture f;
  for (const char* id : {"99", "not-a-uuid"}) {
    const auto r = run_cli({"show", id, "--db", f.db});
    EXPECT_EQ(r.code, 2) << id;
    EXPECT_TRUE(r.out.empty());
    EXPECT_THAT(r.err, HasSubstr(id));
  }
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, sep)) cells.push_back(cell);
  if (!line.empty() && line.back() == sep) cells.emplace_back();
  return cells;
}

TEST(CliExport, CsvHasUnitsInHeaderAndOneRowPerSample) {
  Fixture f;
  const auto r = run_cli({"export", std::to_string(f.first), "--format", "csv", "--db", f.db});
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream in(r.out);
  std::string header;
  std::getline(in, header);
  const auto cols = split(header, ',');
  for (const char* name :
       {"ix", "iy", "x_mm", "y_mm", "contact_z_mm", "depth_mm", "tau_before_1_g", "tau_contact_3_g",
        "force_x_n", "normal_force_n", "stiffness_n_per_mm", "flags", "probe_order"}) {
    EXPECT_NE(std::find(cols.begin(), cols.end(), name), cols.end()) << name;
  }
  const auto col = [&](const char* name) {
    return static_cast<std::size_t>(std::find(cols.begin(), cols.end(), name) - cols.begin());
  };
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) rows.push_back(split(line, ','));
  ASSERT_EQ(rows.size(), 6u);
  for (const auto& row : rows) ASSERT_EQ(row.size(), cols.size());
  EXPECT_EQ(rows[0][col("x_mm")], "10");
  EXPECT_DOUBLE_EQ(std::stod(rows[2][col("stiffness_n_per_mm")]), 0.50);
  EXPECT_EQ(rows[5][col("stiffness_n_per_mm")], "");  // no contact: missing, not zero
  EXPECT_EQ(rows[5][col("flags")], "2");
  EXPECT_EQ(rows[3][col("iy")], "1");
}

TEST(CliExport, JsonToFileMatchesTheSamples) {
  Fixture f;
  const std::string out = f.dir.file("export.json");
  const auto r = run_cli({"export", f.first_uuid, "--format", "json", "--out", out, "--db", f.db});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const auto j = json::parse(read_file(out));
  EXPECT_EQ(j["scan"]["id"].get<std::int64_t>(), f.first);
  ASSERT_EQ(j["samples"].size(), 6u);
  EXPECT_DOUBLE_EQ(j["samples"][0]["stiffness_n_per_mm"].get<double>(), 0.30);
  EXPECT_DOUBLE_EQ(j["samples"][0]["normal_force_n"].get<double>(), 0.15);
  EXPECT_TRUE(j["samples"][5]["stiffness_n_per_mm"].is_null());
  EXPECT_EQ(j["samples"][4]["flags"].get<int>(), 1);
  EXPECT_EQ(j["columns"].size(), j["samples"][0].size());
}

TEST(CliExport, BadFormatOrUnwritableOutIsAUsageError) {
  Fixture f;
  auto r = run_cli({"export", "1", "--format", "xml", "--db", f.db});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--format"));
  EXPECT_TRUE(r.out.empty());
  r = run_cli({"export", "1", "--format", "csv", "--out", "/nonexistent/dir/x.csv", "--db", f.db});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--out"));
}

}  // namespace
}  // namespace palp::cli
