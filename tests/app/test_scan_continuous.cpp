// `palpate scan` with scan.strategy = "continuous": the readings stored line by line, the maps
// (stiffness and friction ratio) at the end, show/scans/export of a continuous scan, and the
// real executable killed with kill -9 mid-scan and resumed until it completes, losing no stored
// line and sliding none twice.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"

namespace palp::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::Child;
using ::testing::HasSubstr;
using testing::read_fixture;
using testing::replace_once;
using testing::run_cli;
using testing::scan_status;
using testing::ScratchDir;
using testing::write_file;

// The one-ball strip widened to 11 x 7 points at 2 mm (enough background for the peak finder),
// as a continuous scan.
std::string continuous_wide_one_ball() {
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "strategy = \"raster\"", "strategy = \"continuous\"");
  text = replace_once(text, "origin_mm = [71, 18.5]", "origin_mm = [65, 16.5]");
  text = replace_once(text, "size_mm = [10, 6]", "size_mm = [20, 12]");
  return text;
}

struct StoredLine {
  std::int64_t id = 0;
  int index = 0;
  std::int64_t readings = 0;
};

// The lines of scan 1 as stored, read with the repository (each with its reading count).
std::vector<StoredLine> stored_lines(const std::string& db_path) {
  storage::Database db = storage::Database::open(db_path, {storage::OpenOptions::Mode::kRead});
  storage::Repository repo(db);
  std::vector<StoredLine> out;
  for (const auto& l : repo.list_lines(1)) out.push_back({l.id, l.line_index, l.reading_count});
  return out;
}

// The threshold method's registration (the curve's is ACurveScanRegistersFittedContacts...).
TEST(ContinuousScanE2E, ScansStoresTheReadingsAndMakesBothMaps) {
  ScratchDir dir;
  write_file(dir.file("c.toml"), ::palp::testing::with_threshold_method(continuous_wide_one_ball()));
  const std::string db = dir.file("scan.db");
  const auto r = run_cli({"scan", "--config", dir.file("c.toml"), "--db", db, "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("scan 1 started (77 points, continuous)"));
  const std::regex done(R"(scan 1 complete: (\d+) readings, 11 lines slid this run)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, done)) << r.out;
  const long readings = std::stol(m[1]);
  EXPECT_GT(readings, 11 * 40) << "12 mm at 38 mm/s and 80 Hz: about 25 a line, more with the ramps";
  EXPECT_TRUE(fs::exists(dir.file("scan_1.png")));
  EXPECT_TRUE(fs::exists(dir.file("scan_1_friction.png")));
  EXPECT_TRUE(fs::exists(dir.file("scan_1_bins.csv")));
  EXPECT_THAT(r.out, HasSubstr("friction ratio " + dir.file("scan_1_friction.png")));
  const std::regex peak(R"(\n\s+1\s+([0-9.]+)\s+([0-9.]+)\s)");
  ASSERT_TRUE(std::regex_search(r.out, m, peak)) << r.out;
  EXPECT_NEAR(std::stod(m[1]), 75.0, 0.5);
  EXPECT_NEAR(std::stod(m[2]), 22.5, 0.5);
  EXPECT_EQ(scan_status(db, 1), "complete");

  const auto show = run_cli({"show", "1", "--db", db, "--json"});
  ASSERT_EQ(show.code, 0) << show.err;
  const json j = json::parse(show.out);
  EXPECT_EQ(j["lines"], 11);
  EXPECT_EQ(j["readings"], readings);
  EXPECT_EQ(j["scan"]["strategy"], "continuous");
  ASSERT_EQ(j["maps"].size(), 3u);
  EXPECT_EQ(j["maps"][1]["kind"], "friction_ratio");
  EXPECT_EQ(j["maps"][2]["kind"], "modulus");  // from each bin's force at the known depth
  // The registration: the threshold method's crossings, refitted from the stored contacts.
  const json& reg = j["registration"];
  EXPECT_EQ(reg["contact"], "threshold") << show.out;
  EXPECT_EQ(reg["lattice_points_stored"], 9);
  EXPECT_EQ(reg["contacts"], 9);
  ASSERT_TRUE(reg["residual_rms_mm"].is_number()) << show.out;
  EXPECT_LT(reg["residual_rms_mm"].get<double>(), 0.1);
  EXPECT_TRUE(reg["contact_sigma_median_mm"].is_null()) << "a crossing states no sigma";
  const auto text = run_cli({"show", "1", "--db", db});
  EXPECT_THAT(text.out,
              HasSubstr("lines       11 slid along y (0 flagged), " + std::to_string(readings) + " readings"))
      << text.out;
  const auto list = run_cli({"scans", "--db", db, "--json"});
  EXPECT_EQ(json::parse(list.out)["scans"][0]["readings"], readings) << list.out;

  // The map made again, elsewhere: both images and the bins.
  const auto again = run_cli({"map", "1", "--db", db, "--out", dir.file("again.png"), "--json"});
  ASSERT_EQ(again.code, 0) << again.err;
  const json remade = json::parse(again.out);
  EXPECT_EQ(remade["friction_ratio_image"], dir.file("again_friction.png"));
  EXPECT_TRUE(fs::exists(dir.file("again_friction.png")));
  EXPECT_TRUE(fs::exists(dir.file("again_bins.csv")));
  EXPECT_EQ(remade["peaks"].size(), 1u);

  // The export is the readings, a row each.
  const auto csv = run_cli({"export", "1", "--format", "csv", "--db", db});
  ASSERT_EQ(csv.code, 0) << csv.err;
  EXPECT_EQ(csv.out.rfind("line_index,time_s,x_mm,y_mm,", 0), 0u) << csv.out.substr(0, 200);
  EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), readings + 1);
  EXPECT_THAT(csv.out, HasSubstr("friction_force_n,friction_ratio,residual,flags"));
}

// With curves the registration fits each contact: the event and `show --json` say so, with the
// contacts' stated sigma and their residual to the surface.
TEST(ContinuousScanE2E, ACurveScanRegistersFittedContactsAndReportsTheirAccuracy) {
  ScratchDir dir;
  write_file(dir.file("c.toml"),
             replace_once(continuous_wide_one_ball(), "[probe]\n", "[probe]\nmethod = \"curve\"\n"));
  const std::string db = dir.file("scan.db");
  const auto r = run_cli({"scan", "--config", dir.file("c.toml"), "--db", db, "--quiet", "--no-map"});
  ASSERT_EQ(r.code, 0) << r.err;
  {
    storage::Database database = storage::Database::open(db, {storage::OpenOptions::Mode::kRead});
    storage::Repository repo(database);
    const auto events = repo.list_events(1);
    const auto reg =
        std::find_if(events.begin(), events.end(), [](const auto& e) { return e.kind == "registration"; });
    ASSERT_NE(reg, events.end());
    EXPECT_THAT(reg->message,
                HasSubstr("contacts fitted to force-indentation curves (probe.method = \"curve\")"));
    EXPECT_THAT(reg->message, HasSubstr("their stated sigma median "));
    EXPECT_THAT(reg->message, HasSubstr("the contacts' residual to it rms "));
    for (const auto& c : repo.list_surface_contacts(1)) EXPECT_TRUE(std::isfinite(c.contact_sigma_mm));
  }
  const auto show = run_cli({"show", "1", "--db", db, "--json"});
  ASSERT_EQ(show.code, 0) << show.err;
  const json reg = json::parse(show.out)["registration"];
  EXPECT_EQ(reg["contact"], "fit") << show.out;
  EXPECT_EQ(reg["contacts"], 9);
  ASSERT_TRUE(reg["contact_sigma_median_mm"].is_number()) << show.out;
  EXPECT_GT(reg["contact_sigma_median_mm"].get<double>(), 0.0);
  EXPECT_LT(reg["contact_sigma_median_mm"].get<double>(), 0.1);
  EXPECT_GE(reg["contact_sigma_max_mm"].get<double>(), reg["contact_sigma_median_mm"].get<double>());
  ASSERT_TRUE(reg["residual_rms_mm"].is_number());
  EXPECT_LT(reg["residual_rms_mm"].get<double>(), 0.1);
  EXPECT_THAT(reg["residual_of"].get<std::string>(), HasSubstr("refitted"));
}

TEST(ContinuousScanE2E, PlanEstimatesTheSlidingAgainstTheRaster) {
  ScratchDir dir;
  write_file(dir.file("c.toml"), continuous_wide_one_ball());
  const auto r = run_cli({"plan", "--config", dir.file("c.toml"), "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["strategy"], "continuous");
  EXPECT_EQ(j["continuous"]["lines"], 11);
  EXPECT_EQ(j["continuous"]["row_axis"], "y");
  EXPECT_EQ(j["continuous"]["lattice_points"], 9) << "20 x 12 mm at 10 mm: 3 x 3, edges included";
  EXPECT_DOUBLE_EQ(j["estimated_seconds"].get<double>(), j["continuous"]["estimated_seconds"].get<double>());
  std::string raster_text = read_fixture("test_one_ball.toml");
  raster_text = replace_once(raster_text, "origin_mm = [71, 18.5]", "origin_mm = [65, 16.5]");
  raster_text = replace_once(raster_text, "size_mm = [10, 6]", "size_mm = [20, 12]");
  write_file(dir.file("r.toml"), raster_text);
  const json raster = json::parse(run_cli({"plan", "--config", dir.file("r.toml"), "--json"}).out);
  EXPECT_LT(j["estimated_seconds"].get<double>(), 0.5 * raster["estimated_seconds"].get<double>());
  const auto text = run_cli({"plan", "--config", dir.file("c.toml")});
  EXPECT_THAT(text.out, HasSubstr("sliding    11 lines along y at 38 mm/s, registration on 9 lattice points"))
      << text.out;
}

TEST(ContinuousScanE2E, AStageDisconnectMidLinesInterruptsAndResumeSlidesOnlyTheRest) {
  // The registration takes about 200 of the stage's lines and each slid line about 4: a drop
  // after 225 lands a few lines in. The fault is part of the stored config, so the resumed run's
  // fresh simulator would drop again after as many lines, more than the rest needs.
  std::string text = ::palp::testing::with_threshold_method(continuous_wide_one_ball());  // its lines counted
  text += "\n[simulator.faults.stage]\ndrop_after_lines = 225\n";
  ScratchDir dir;
  write_file(dir.file("c.toml"), text);
  const std::string db = dir.file("scan.db");
  const auto first = run_cli({"scan", "--config", dir.file("c.toml"), "--db", db, "--quiet"});
  ASSERT_EQ(first.code, 3) << first.out << first.err;
  EXPECT_THAT(first.err, HasSubstr("stage"));
  EXPECT_THAT(first.err, HasSubstr("--resume 1"));
  EXPECT_EQ(scan_status(db, 1), "interrupted");
  const auto before = stored_lines(db);
  ASSERT_GE(before.size(), 1u) << "the drop came after the registration and a line";
  ASSERT_LT(before.size(), 11u);

  const auto second = run_cli({"scan", "--resume", "1", "--db", db, "--quiet"});
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_THAT(second.out, HasSubstr(std::to_string(11 - before.size()) + " lines slid this run"))
      << second.out;
  EXPECT_EQ(scan_status(db, 1), "complete");
  const auto after = stored_lines(db);
  std::set<int> indices;
  for (const auto& l : after) EXPECT_TRUE(indices.insert(l.index).second) << "line " << l.index;
  EXPECT_EQ(indices.size(), 11u);
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_EQ(after[i].id, before[i].id);
  const auto show = run_cli({"show", "1", "--db", db, "--json"});
  EXPECT_EQ(json::parse(show.out)["maps"].size(), 3u) << "the maps are made once the resume completes";
  storage::Database d = storage::Database::open(db, {storage::OpenOptions::Mode::kRead});
  storage::Repository repo(d);
  EXPECT_EQ(repo.list_surface_contacts(1).size(), 9u) << "registered once";
  const auto events = repo.list_events(1);
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const auto& e) {
    return e.kind == "resume" && e.message.find("stored registration") != std::string::npos;
  }));
}

struct StoredContact {
  std::int64_t id = 0;
  int order = 0;
  double contact_z_mm = 0.0;
};

std::vector<StoredContact> stored_contacts(const std::string& db_path) {
  storage::Database db = storage::Database::open(db_path, {storage::OpenOptions::Mode::kRead});
  storage::Repository repo(db);
  std::vector<StoredContact> out;
  for (const auto& c : repo.list_surface_contacts(1)) out.push_back({c.id, c.point_order, c.contact_z_mm});
  return out;
}

TEST(ContinuousScanE2E, KilledDuringTheRegistrationResumesItWithoutSearchingAStoredContactAgain) {
  // The one-ball strip with a 2 mm registration lattice, the full one (11 x 7 = 77 contact
  // searches; an adaptive registration's plane needs 8), on a
  // clock scaled to 35 times real time: each search takes tens of milliseconds of wall time.
  // The threshold method's searches: on a wall-driven clock a loaded machine can delay the
  // curve's readings enough to refuse a fitted contact, and this test counts every point.
  std::string text = ::palp::testing::with_threshold_method(continuous_wide_one_ball());
  text = replace_once(text, "mode = \"instant\"", "mode = \"scaled\"\nfactor = 35");
  text += "\n[continuous]\nregistration_step_mm = 2\nregistration = \"lattice\"\n";
  ScratchDir dir;
  write_file(dir.file("c.toml"), text);
  const std::string db = dir.file("scan.db");
  {
    Child first({PALP_PALPATE_EXE, "scan", "--config", dir.file("c.toml"), "--db", db, "--quiet"},
                dir.file("first.out"), dir.file("first.err"));
    // Killed once a few contacts are stored (each row is committed as its search ends).
    int code = -1;
    while ((code = first.wait_for(std::chrono::milliseconds(5))) == -1) {
      if (!scan_status(db, 1).empty() && stored_contacts(db).size() >= 5) break;
    }
    ASSERT_EQ(code, -1) << "the first run ended by itself: " << testing::read_file(dir.file("first.err"));
    ASSERT_EQ(first.kill9(), 128 + SIGKILL);
  }
  const auto before = stored_contacts(db);
  ASSERT_GE(before.size(), 5u);
  ASSERT_LT(before.size(), 77u) << "the kill came during the registration";
  EXPECT_TRUE(stored_lines(db).empty());

  Child second({PALP_PALPATE_EXE, "scan", "--resume", "1", "--db", db}, dir.file("second.out"),
               dir.file("second.err"));
  ASSERT_EQ(second.wait_for(std::chrono::seconds(300)), 0) << testing::read_file(dir.file("second.err"));
  EXPECT_EQ(scan_status(db, 1), "complete");
  const auto after = stored_contacts(db);
  ASSERT_EQ(after.size(), 77u);
  for (std::size_t i = 0; i < after.size(); ++i) EXPECT_EQ(after[i].order, static_cast<int>(i));
  for (std::size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(after[i].id, before[i].id) << "contact " << i << " stored again";
    EXPECT_EQ(after[i].contact_z_mm, before[i].contact_z_mm) << "contact " << i << " changed";
  }
  // The resumed run says what it searched: only the points without a row.
  const std::size_t rest = 77 - before.size();
  storage::Database d = storage::Database::open(db, {storage::OpenOptions::Mode::kRead});
  storage::Repository repo(d);
  const auto events = repo.list_events(1);
  const auto has = [&](const std::string& kind, const std::string& text) {
    return std::any_of(events.begin(), events.end(), [&](const auto& e) {
      return e.kind == kind && e.message.find(text) != std::string::npos;
    });
  };
  EXPECT_TRUE(has("resume", std::to_string(before.size()) +
                                " of 77 lattice contacts stored, searching the other " +
                                std::to_string(rest)));
  EXPECT_TRUE(has("registration",
                  "77 of 77 lattice points found contact (" + std::to_string(rest) + " searched this run)"));
  EXPECT_EQ(
      std::count_if(events.begin(), events.end(), [](const auto& e) { return e.kind == "registration"; }), 1)
      << "the surface is fitted once, when the lattice is complete";
  EXPECT_EQ(stored_lines(db).size(), 11u);
  // The map of the resumed scan finds the ball where the uninterrupted scan does.
  const std::string out = testing::read_file(dir.file("second.out"));
  const std::regex peak(R"(\n\s+1\s+([0-9.]+)\s+([0-9.]+)\s)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, peak)) << out;
  EXPECT_NEAR(std::stod(m[1]), 75.0, 0.5);
  EXPECT_NEAR(std::stod(m[2]), 22.5, 0.5);
}

TEST(ContinuousScanE2E, KilledAtRandomMomentsLosesNoStoredLineAndSlidesNoneTwice) {
  // fixtures/test_kill_resume.toml (10 x 6 points at 1 mm) as a continuous scan sliding at
  // 0.5 mm/s: the registration takes about 0.3 s of wall time, each of the 10 lines about 0.3 s.
  std::string text = read_fixture("test_kill_resume.toml");
  text = replace_once(text, "strategy = \"raster\"", "strategy = \"continuous\"");
  text += "\n[continuous]\nspeed_mm_per_s = 0.5\n";
  ScratchDir dir;
  write_file(dir.file("c.toml"), text);
  const std::string db = dir.file("scan.db");
  std::mt19937 rng(20261218);
  std::uniform_int_distribution<int> delay_ms(100, 1200);

  std::map<std::int64_t, StoredLine> seen;  // every line stored before a kill, by id
  int kills = 0;
  int killed_with_lines = 0;
  int final_code = -1;
  for (int run = 0; run < 16 && final_code != 0; ++run) {
    const bool resume = !scan_status(db, 1).empty();
    std::vector<std::string> args{PALP_PALPATE_EXE, "scan", "--db", db, "--no-map", "--quiet"};
    if (resume) {
      args.insert(args.end(), {"--resume", "1"});
    } else {
      args.insert(args.end(), {"--config", dir.file("c.toml")});
    }
    Child child(args, dir.file("run.out"), dir.file("run.err"));
    const bool kill_this_run = run < 8;
    // Every other killed run is first let store a line, so that kills land among the lines even
    // when a loaded machine takes longer than the random delays to start a process.
    if (kill_this_run && run % 2 == 1) {
      const std::size_t lines_before = scan_status(db, 1).empty() ? 0 : stored_lines(db).size();
      for (int waited = 0; waited < 1500 && child.wait_for(std::chrono::milliseconds(20)) == -1; ++waited) {
        if (!scan_status(db, 1).empty() && stored_lines(db).size() > lines_before) break;
      }
    }
    int code =
        child.wait_for(kill_this_run ? std::chrono::milliseconds(delay_ms(rng) / (run % 2 == 1 ? 3 : 1))
                                     : std::chrono::seconds(120));
    // The run may end by itself between the wait and the kill: then it is not a kill.
    if (code == -1 && kill_this_run) code = child.kill9();
    if (code == 128 + SIGKILL) {
      ++kills;
      if (scan_status(db, 1).empty()) continue;
      const auto lines = stored_lines(db);
      std::set<int> indices;
      for (const auto& l : lines) {
        EXPECT_TRUE(indices.insert(l.index).second) << "line " << l.index << " twice after kill " << kills;
        EXPECT_GT(l.readings, 0) << "a stored line has its readings";
        seen[l.id] = l;
      }
      if (!lines.empty()) ++killed_with_lines;
      if (scan_status(db, 1) == "complete") {
        final_code = 0;
        break;
      }
      continue;
    }
    final_code = code;
    ASSERT_EQ(code, 0) << testing::read_file(dir.file("run.err"));
  }
  EXPECT_EQ(final_code, 0);
  EXPECT_GE(kills, 3);
  EXPECT_GT(seen.size(), 0u) << "some kills came after lines were stored";
  EXPECT_EQ(scan_status(db, 1), "complete");
  const auto lines = stored_lines(db);
  std::map<std::int64_t, StoredLine> final_lines;
  std::set<int> indices;
  for (const auto& l : lines) {
    final_lines[l.id] = l;
    EXPECT_TRUE(indices.insert(l.index).second) << "line " << l.index << " twice";
  }
  EXPECT_EQ(indices.size(), 10u) << "one line per grid column";
  for (const auto& [id, l] : seen) {
    ASSERT_EQ(final_lines.count(id), 1u) << "line " << l.index << " (id " << id << ") lost";
    EXPECT_EQ(final_lines[id].readings, l.readings) << "line " << l.index << " changed";
  }
  std::printf("kill -9 (continuous): %d kills, %d with lines stored, %zu lines seen before them\n", kills,
              killed_with_lines, seen.size());
}

}  // namespace
}  // namespace palp::cli
