// How a scan session ends and how it is taken up again, with the real executable as a
// child: SIGHUP ends it like SIGTERM; a running scan holds a run lock that refuses a second
// driver and dies with its process; a database failure mid-scan marks the scan
// interrupted when it can and names the resume; a resume can point at devices that moved;
// a scan that found no contact anywhere says so.

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>

#include "palp/devices/sim/simulator.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"
#include "wait_until.hpp"

namespace palp::cli {
namespace {

using testing::Child;
using ::testing::HasSubstr;
using testing::read_fixture;
using testing::replace_once;
using testing::run_cli;
using testing::run_exe;
using testing::scan_status;
using testing::ScratchDir;
using testing::stored_samples;
using testing::write_file;

const std::string kFixtures = PALP_FIXTURES_DIR;

// A `palpate scan` child of fixtures/test_kill_resume.toml (a few seconds of wall time),
// waited for until it has committed `samples` samples.
class RunningScan {
 public:
  RunningScan(const ScratchDir& dir, const std::string& db, const std::vector<std::string>& extra = {})
      : child_(args(db, extra), dir.file("child.out"), dir.file("child.err")),
        err_path_(dir.file("child.err")) {}

  static std::vector<std::string> args(const std::string& db, const std::vector<std::string>& extra) {
    std::vector<std::string> a{PALP_PALPATE_EXE, "scan", "--db", db, "--no-map", "--quiet"};
    if (extra.empty()) {
      a.insert(a.end(), {"--config", kFixtures + "/test_kill_resume.toml"});
    } else {
      a.insert(a.end(), extra.begin(), extra.end());
    }
    return a;
  }

  // True once `samples` samples of scan 1 are stored; false if the child ended first or they
  // never were.
  bool wait_for_samples(const std::string& db, std::size_t samples) {
    bool stored = false;
    ::palp::testing::wait_until([&] {
      try {
        stored = !scan_status(db, 1).empty() && stored_samples(db, 1).size() >= samples;
      } catch (const SQLite::Exception&) {
        // the database is being created
      }
      return stored || child_.wait_for(std::chrono::milliseconds(0)) != -1;
    });
    return stored;
  }
  Child& child() { return child_; }
  std::string err() const { return testing::read_file(err_path_); }

 private:
  Child child_;
  std::string err_path_;
};

TEST(ScanSessions, SighupEndsAScanLikeSigterm) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  RunningScan scan(dir, db);
  ASSERT_TRUE(scan.wait_for_samples(db, 2)) << scan.err();
  ::kill(scan.child().pid(), SIGHUP);
  const int code = scan.child().wait_for(std::chrono::seconds(60));
  EXPECT_EQ(code, 130) << scan.err();
  EXPECT_EQ(scan_status(db, 1), "interrupted");
  EXPECT_THAT(scan.err(), HasSubstr("palpate scan --resume 1"));
}

TEST(ScanSessions, ASecondDriverOfARunningScanIsRefusedNamingThePid) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  // Three times the fixture's rows, so that the scan is still running while refused.
  const std::string config = dir.file("long.toml");
  write_file(config,
             replace_once(read_fixture("test_kill_resume.toml"), "size_mm = [9, 5]", "size_mm = [9, 17]"));
  RunningScan scan(dir, db, {"--config", config});
  ASSERT_TRUE(scan.wait_for_samples(db, 2)) << scan.err();
  const std::size_t before = stored_samples(db, 1).size();
  const auto second = run_exe({"scan", "--resume", "1", "--db", db, "--no-map", "--quiet"},
                              dir.file("second"), std::chrono::seconds(30));
  EXPECT_EQ(second.code, 2) << second.err;
  EXPECT_THAT(second.err,
              HasSubstr("scan 1 is being run by pid " + std::to_string(scan.child().pid()) + " since "))
      << second.err;
  // The running scan shows as running while its process lives.
  const auto listed = run_cli({"scans", "--db", db});
  EXPECT_THAT(listed.out, HasSubstr("running"));
  EXPECT_GE(stored_samples(db, 1).size(), before);
  EXPECT_EQ(scan.child().wait_for(std::chrono::seconds(60)), 0) << scan.err();
  EXPECT_EQ(scan_status(db, 1), "complete");
}

TEST(ScanSessions, AScanLeftRunningByADeadProcessShowsInterruptedAndResumes) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  {
    RunningScan scan(dir, db);
    ASSERT_TRUE(scan.wait_for_samples(db, 2)) << scan.err();
    ASSERT_EQ(scan.child().kill9(), 128 + SIGKILL);
  }
  ASSERT_EQ(scan_status(db, 1), "running");  // nothing could mark it
  const auto listed = run_cli({"scans", "--db", db});
  ASSERT_EQ(listed.code, 0) << listed.err;
  EXPECT_THAT(listed.out, HasSubstr("interrupted"));
  EXPECT_THAT(listed.out, ::testing::Not(HasSubstr("running")));
  const auto json = run_cli({"scans", "--db", db, "--json"});
  EXPECT_THAT(json.out, HasSubstr("\"status\":\"interrupted\""));
  const auto shown = run_cli({"show", "1", "--db", db});
  EXPECT_THAT(shown.out, HasSubstr("status      interrupted"));
  const auto resumed = run_exe({"scan", "--resume", "1", "--db", db, "--no-map", "--quiet"},
                               dir.file("resume"), std::chrono::seconds(60));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(scan_status(db, 1), "complete");
  EXPECT_EQ(stored_samples(db, 1).size(), 60u);
}

// Holds SQLite's write lock on `db` (as another program would) until destroyed.
class WriteLockHolder {
 public:
  explicit WriteLockHolder(const std::string& db) : db_(db, SQLite::OPEN_READWRITE) {
    db_.setBusyTimeout(10000);
    db_.exec("BEGIN EXCLUSIVE");
  }
  ~WriteLockHolder() { db_.exec("ROLLBACK"); }

 private:
  SQLite::Database db_;
};

TEST(ScanSessions, ADatabaseFailureMidScanMarksItInterruptedWhenTheDatabaseAllows) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  RunningScan scan(dir, db);
  ASSERT_TRUE(scan.wait_for_samples(db, 2)) << scan.err();
  int code = -1;
  {
    // Held until the scan's write has failed (past its busy timeout; it says so on stderr,
    // after what it printed before the lock, before it tries to mark the scan), released
    // while it tries.
    WriteLockHolder lock(db);
    const std::size_t said_before = scan.err().size();
    ASSERT_TRUE(::palp::testing::wait_until([&] {
      return scan.err().size() > said_before || scan.child().wait_for(std::chrono::milliseconds(0)) != -1;
    })) << "the scan neither failed nor ended while the database was locked";
  }
  code = scan.child().wait_for(std::chrono::seconds(60));
  EXPECT_EQ(code, 4) << scan.err();
  EXPECT_EQ(scan_status(db, 1), "interrupted") << scan.err();
  EXPECT_THAT(scan.err(), HasSubstr("palpate scan --resume 1"));
}

TEST(ScanSessions, ADatabaseThatStaysLockedLeavesAScanThatShowsInterrupted) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  RunningScan scan(dir, db);
  ASSERT_TRUE(scan.wait_for_samples(db, 2)) << scan.err();
  int code = -1;
  {
    WriteLockHolder lock(db);
    code = scan.child().wait_for(std::chrono::seconds(60));
  }
  EXPECT_EQ(code, 4) << scan.err();
  EXPECT_THAT(scan.err(), HasSubstr("could not be marked interrupted"));
  EXPECT_THAT(scan.err(), HasSubstr("palpate scan --resume 1"));
  EXPECT_EQ(scan_status(db, 1), "running");
  const auto listed = run_cli({"scans", "--db", db});
  EXPECT_THAT(listed.out, HasSubstr("interrupted"));
  const auto resumed = run_exe({"scan", "--resume", "1", "--db", db, "--no-map", "--quiet"},
                               dir.file("resume"), std::chrono::seconds(60));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(stored_samples(db, 1).size(), 60u);
}

// The one-ball world served over TCP with a scaled clock (see test_scan_e2e.cpp).
devices::sim::SimulatorConfig tcp_world() {
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "[simulator.clock]\nmode = \"instant\"",
                      "[simulator.clock]\nmode = \"scaled\"\nfactor = 4");
  text += "\n[simulator.load_cells]\nrate_hz = 250\n";
  const toml::table table = toml::parse(text);
  return devices::sim::simulator_config_from_toml(*table["simulator"].as_table(), "simulator");
}

std::string tcp_config(const devices::sim::Simulator& sim) {
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "stage = \"sim\"", "stage = \"" + sim.tcp_uri(devices::sim::kStage) + "\"");
  text = replace_once(text, "actuators = \"sim\"",
                      "actuators = \"" + sim.tcp_uri(devices::sim::kActuators) + "\"");
  text = replace_once(text, "loadcells = \"sim\"",
                      "loadcells = \"" + sim.tcp_uri(devices::sim::kLoadCells) + "\"");
  text = replace_once(text, "size_mm = [10, 6]", "size_mm = [4, 2]");  // 3 x 2 points
  text += "\n[simulator.load_cells]\nrate_hz = 250\n";
  return text;
}

TEST(ScanSessions, AResumeCanPointAtDevicesThatMoved) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  {
    devices::sim::Simulator first(tcp_world());
    first.start_tcp();
    const std::string config = dir.file("tcp.toml");
    write_file(config, tcp_config(first));
    devices::sim::LoadCellFaults drop;
    drop.drop_after_lines = 150;  // a few points into the scan
    first.set_load_cell_faults(drop);
    const auto r = run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"});
    ASSERT_EQ(r.code, 3) << r.err;
    first.stop_tcp();
  }
  ASSERT_EQ(scan_status(db, 1), "interrupted");
  devices::sim::Simulator moved(tcp_world());  // a restarted `palpate sim`: new ports
  moved.start_tcp();
  const auto stale = run_cli({"scan", "--resume", "1", "--db", db, "--no-map", "--quiet"});
  EXPECT_EQ(stale.code, 3) << stale.err;
  const auto resumed =
      run_cli({"scan", "--resume", "1", "--db", db, "--no-map", "--quiet", "--stage",
               moved.tcp_uri(devices::sim::kStage), "--actuators", moved.tcp_uri(devices::sim::kActuators),
               "--loadcells", moved.tcp_uri(devices::sim::kLoadCells)});
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(scan_status(db, 1), "complete");
  EXPECT_EQ(stored_samples(db, 1).size(), 6u);
  storage::Database database = storage::Database::open(db, {storage::OpenOptions::Mode::kReadOnly});
  storage::Repository repo(database);
  int moves = 0;
  for (const auto& e : repo.list_events(1)) {
    if (e.kind == "devices" && e.message.find(moved.tcp_uri(devices::sim::kStage)) != std::string::npos)
      ++moves;
  }
  EXPECT_EQ(moves, 1);
  // Device URIs are for a resume only.
  const auto no_resume =
      run_cli({"scan", "--config", kFixtures + "/test_one_ball.toml", "--db", db, "--stage", "sim"});
  EXPECT_EQ(no_resume.code, 2) << no_resume.err;
}

// A world whose stage boots locked in alarm (homing enabled, $22=1) or not.
devices::sim::SimulatorConfig homing_world(bool homing_enabled) {
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "[simulator.clock]\nmode = \"instant\"",
                      "[simulator.clock]\nmode = \"scaled\"\nfactor = 4");
  text = replace_once(
      text, "[simulator.stage]\n",
      std::string("[simulator.stage]\nhoming_enabled = ") + (homing_enabled ? "true" : "false") + "\n");
  text += "\n[simulator.load_cells]\nrate_hz = 250\n";
  const toml::table table = toml::parse(text);
  return devices::sim::simulator_config_from_toml(*table["simulator"].as_table(), "simulator");
}

// Scan 1 of `db`, interrupted a few points in against a stage that boots locked.
void interrupted_scan(const ScratchDir& dir, const std::string& db) {
  devices::sim::Simulator first(homing_world(true));
  first.start_tcp();
  const std::string config = dir.file("tcp.toml");
  write_file(config, tcp_config(first));
  devices::sim::LoadCellFaults drop;
  drop.drop_after_lines = 150;
  first.set_load_cell_faults(drop);
  const auto r = run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"});
  ASSERT_EQ(r.code, 3) << r.err;
  first.stop_tcp();
}

std::vector<std::string> resume_at(const devices::sim::Simulator& sim, const std::string& db) {
  return {"scan",
          "--resume",
          "1",
          "--db",
          db,
          "--no-map",
          "--quiet",
          "--stage",
          sim.tcp_uri(devices::sim::kStage),
          "--actuators",
          sim.tcp_uri(devices::sim::kActuators),
          "--loadcells",
          sim.tcp_uri(devices::sim::kLoadCells)};
}

TEST(ScanSessions, AResumeHomesAStageThatLostItsPosition) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  interrupted_scan(dir, db);
  devices::sim::Simulator restarted(homing_world(true));  // boots in alarm: position unknown
  restarted.start_tcp();
  const auto r = run_cli(resume_at(restarted, db));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(restarted.world().status(devices::sim::Unit::kStage).homed) << "resumed without homing";
  EXPECT_EQ(stored_samples(db, 1).size(), 6u);
}

TEST(ScanSessions, AResumeRefusesAStageThatLostItsPositionAndCannotHome) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  interrupted_scan(dir, db);
  devices::sim::Simulator restarted(homing_world(true));
  restarted.start_tcp();
  // Homing disabled after the boot: the controller is locked and $H is refused.
  restarted.stage().with_emulator([](devices::sim::GrblEmulator& e) { e.receive("$22=0\n"); });
  const std::size_t before = stored_samples(db, 1).size();
  const auto r = run_cli(resume_at(restarted, db));
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_THAT(r.err, HasSubstr("palpate stage home"));
  EXPECT_EQ(stored_samples(db, 1).size(), before);
}

TEST(ScanSessions, AScanThatFoundNoContactAnywhereSaysSoAndExitsOne) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "safe_z_mm = 22", "safe_z_mm = 10");
  text = replace_once(text, "search_range_mm = 15", "search_range_mm = 2");  // ends 12 mm below the surface
  const std::string config = dir.file("far.toml");
  write_file(config, text);
  const auto r = run_cli({"scan", "--config", config, "--db", db, "--map-out", dir.file("map.png")});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.out, HasSubstr("scan 1 complete"));
  EXPECT_THAT(r.err, HasSubstr("no contact found at any"));
  EXPECT_THAT(r.err, HasSubstr("safe_z_mm"));
  const auto map = run_cli({"map", "1", "--db", db});
  EXPECT_EQ(map.code, 1) << map.err;
  EXPECT_THAT(map.err, HasSubstr("no contact found at any"));
}

TEST(ScanSessions, ResumeOfACompleteScanWithoutAMapSuggestsPalpateMap) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  ASSERT_EQ(
      run_cli({"scan", "--config", kFixtures + "/test_one_ball.toml", "--db", db, "--no-map", "--quiet"})
          .code,
      0);
  const auto r = run_cli({"scan", "--resume", "1", "--db", db});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("palpate map 1"));
}

}  // namespace
}  // namespace palp::cli
