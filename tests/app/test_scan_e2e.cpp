// `palpate scan` end to end: in-process through palp::cli::run on the built-in simulator,
// every bad config, resume rules, an injected disconnect, and the real executable against
// simulated servers over loopback TCP.

#include <csignal>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "sim_truth.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"
#include "wait_until.hpp"

namespace palp::cli {
namespace {

using ::testing::HasSubstr;

// probe.contact_threshold_g of fixtures/test_one_ball.toml.
constexpr double kOneBallThresholdG = 3.0;

namespace fs = std::filesystem;
using testing::read_fixture;
using testing::replace_once;
using testing::run_cli;
using testing::run_exe;
using testing::scan_status;
using testing::ScratchDir;
using testing::stored_samples;
using testing::write_file;

const std::string kFixtures = PALP_FIXTURES_DIR;

void expect_one_per_point(const std::vector<testing::StoredSample>& samples, int nx, int ny) {
  std::set<std::pair<int, int>> seen;
  for (const auto& s : samples) EXPECT_TRUE(seen.insert({s.ix, s.iy}).second) << s.ix << ", " << s.iy;
  EXPECT_EQ(samples.size(), static_cast<std::size_t>(nx * ny));
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) EXPECT_EQ(seen.count({ix, iy}), 1u) << ix << ", " << iy;
  }
}

TEST(ScanE2E, SmallFixtureScansAndMaps) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  const std::string png = dir.file("map.png");
  const auto r =
      run_cli({"scan", "--config", kFixtures + "/test_one_ball.toml", "--db", db, "--map-out", png});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("scan 1 started (24 points, raster)"));
  EXPECT_THAT(r.out, HasSubstr("scan 1 complete: 24 samples"));
  EXPECT_THAT(r.out, HasSubstr("map " + png));
  EXPECT_GT(fs::file_size(png), 1000u);
  EXPECT_EQ(scan_status(db, 1), "complete");
  expect_one_per_point(stored_samples(db, 1), 6, 4);
}

TEST(ScanE2E, MapOfAWiderGridFindsTheBall) {
  // 11 x 7 points at 2 mm around the 6.34 mm ball (stage (75, 22.5)): enough background
  // for the map's peak finder (on the 6 x 4 grid the ball is a third of the points).
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "origin_mm = [71, 18.5]", "origin_mm = [65, 16.5]");
  text = replace_once(text, "size_mm = [10, 6]", "size_mm = [20, 12]");
  ScratchDir dir;
  write_file(dir.file("wide.toml"), text);
  const auto r = run_cli({"scan", "--config", dir.file("wide.toml"), "--db", dir.file("scan.db"), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir.file("scan_1.png"))) << "default map path beside the database";
  const std::regex peak(R"(\n\s+1\s+([0-9.]+)\s+([0-9.]+)\s)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, peak)) << r.out;
  EXPECT_NEAR(std::stod(m[1]), 75.0, 1.0);
  EXPECT_NEAR(std::stod(m[2]), 22.5, 1.0);
}

TEST(ScanE2E, NoMapWritesOnlyTheDatabase) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  const auto r =
      run_cli({"scan", "--config", kFixtures + "/test_one_ball.toml", "--db", db, "--no-map", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("map ")));
  EXPECT_FALSE(fs::exists(dir.file("scan_1.png")));
  EXPECT_EQ(stored_samples(db, 1).size(), 24u);
}

// "# expect: KEY | REASON" on the first line of every bad config.
std::string expected_key(const std::string& text) {
  const std::regex expect(R"(^# expect: ([^ |]+) \|)");
  std::smatch m;
  if (!std::regex_search(text, m, expect)) return "";
  return m[1];
}

TEST(ScanE2E, EveryBadConfigExitsTwoNamesTheKeyAndWritesNothing) {
  int cases = 0;
  for (const auto& entry : fs::directory_iterator(kFixtures + "/bad_configs")) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().filename().string());
    ++cases;
    const std::string key = expected_key(testing::read_file(entry.path().string()));
    ASSERT_FALSE(key.empty()) << "no '# expect:' line";
    ScratchDir dir;
    const std::string db = dir.file("scan.db");
    const auto r = run_cli({"scan", "--config", entry.path().string(), "--db", db, "--quiet"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr(key)) << "stderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(db)) << "a bad config must not create the database";
    EXPECT_TRUE(fs::is_empty(fs::path(db).parent_path())) << "nothing written beside it either";
  }
  EXPECT_GE(cases, 30);
}

TEST(ScanE2E, ResumeOfACompleteScanExitsTwo) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  ASSERT_EQ(
      run_cli({"scan", "--config", kFixtures + "/test_one_ball.toml", "--db", db, "--no-map", "--quiet"})
          .code,
      0);
  const std::string before = testing::read_file(db);
  const auto r = run_cli({"scan", "--resume", "1", "--db", db});
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--resume"));
  EXPECT_THAT(r.err, HasSubstr("complete"));
  EXPECT_EQ(stored_samples(db, 1).size(), 24u);
  const auto unknown = run_cli({"scan", "--resume", "7", "--db", db});
  EXPECT_EQ(unknown.code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("--resume"));
  const auto both =
      run_cli({"scan", "--resume", "1", "--config", kFixtures + "/test_one_ball.toml", "--db", db});
  EXPECT_EQ(both.code, 2) << "--config and --resume exclude each other";
}

TEST(ScanE2E, InjectedStageDisconnectExitsThreeAndResumeCompletes) {
  // The fault is part of the stored config, so every resumed run (a fresh simulator)
  // drops again after as many lines: each run makes progress, the scan still completes.
  const std::string text =
      read_fixture("test_one_ball.toml") + "\n[simulator.faults.stage]\ndrop_after_lines = 150\n";
  ScratchDir dir;
  const std::string config = dir.file("drop.toml");
  write_file(config, text);
  const std::string db = dir.file("scan.db");
  const auto first = run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"});
  ASSERT_EQ(first.code, 3) << first.err;
  EXPECT_THAT(first.err, HasSubstr("stage"));
  EXPECT_THAT(first.err, HasSubstr("--resume 1"));
  EXPECT_EQ(scan_status(db, 1), "interrupted");
  std::size_t done = stored_samples(db, 1).size();
  ASSERT_GT(done, 0u);
  ASSERT_LT(done, 24u);
  int code = 3;
  for (int attempt = 0; attempt < 24 && code == 3; ++attempt) {
    const auto r = run_cli({"scan", "--resume", "1", "--db", db, "--no-map", "--quiet"});
    code = r.code;
    const std::size_t now = stored_samples(db, 1).size();
    EXPECT_GT(now, done) << "each resumed run makes progress";
    done = now;
  }
  EXPECT_EQ(code, 0);
  EXPECT_EQ(scan_status(db, 1), "complete");
  expect_one_per_point(stored_samples(db, 1), 6, 4);
}

// A scan config for devices reached over TCP: the one-ball world (so the [simulator]
// table supplies the stage, load-cell and mount defaults), a 3 x 2 grid, and faster load
// cells so that wall-clock waits stay short.
std::string tcp_config(const devices::sim::Simulator& sim) {
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "stage = \"sim\"", "stage = \"" + sim.tcp_uri(devices::sim::kStage) + "\"");
  text = replace_once(text, "actuators = \"sim\"",
                      "actuators = \"" + sim.tcp_uri(devices::sim::kActuators) + "\"");
  text = replace_once(text, "loadcells = \"sim\"",
                      "loadcells = \"" + sim.tcp_uri(devices::sim::kLoadCells) + "\"");
  text = replace_once(text, "size_mm = [10, 6]", "size_mm = [4, 2]");  // 3 x 2 points
  // The served world runs 4 times faster than the child's wall clock: its load cells' 20 ms
  // of latency are 5 ms of the child's time, which stamps each reading by it (a curve's
  // readings 15 ms early would sit 0.07 mm shallow on the stroke).
  text += "\n[simulator.load_cells]\nrate_hz = 250\n\n[loadcells]\nlatency_ms = 5\n";
  return text;
}

// The world for a simulator served over TCP to another process: a scaled clock (the
// child's drivers use the wall clock) and 250 Hz load cells.
devices::sim::SimulatorConfig tcp_world() {
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "[simulator.clock]\nmode = \"instant\"",
                      "[simulator.clock]\nmode = \"scaled\"\nfactor = 4");
  text += "\n[simulator.load_cells]\nrate_hz = 250\n";
  const toml::table table = toml::parse(text);
  return devices::sim::simulator_config_from_toml(*table["simulator"].as_table(), "simulator");
}

TEST(ScanE2E, ExecutableScansSimulatedServersOverLoopbackTcp) {
  devices::sim::Simulator sim(tcp_world());
  sim.start_tcp();
  ScratchDir dir;
  const std::string config = dir.file("tcp.toml");
  write_file(config, tcp_config(sim));
  const std::string db = dir.file("scan.db");
  const auto r = run_exe({"scan", "--config", config, "--db", db, "--no-map", "--quiet"}, dir.file("scan"),
                         std::chrono::seconds(60));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("built-in simulator")));
  EXPECT_EQ(scan_status(db, 1), "complete");
  expect_one_per_point(stored_samples(db, 1), 3, 2);
  // The samples are the simulator's: contact heights at its surface.
  storage::Database database = storage::Database::open(db, {storage::OpenOptions::Mode::kReadOnly});
  storage::Repository repo(database);
  for (const auto& s : repo.list_samples(1)) {
    EXPECT_EQ(s.flags, 0u);
    // Contact is the fitted contact point: at the untouched surface, and never as deep as the
    // threshold crossing's indentation of the soft background.
    const Eigen::Vector2d xy(s.x_mm, s.y_mm);
    EXPECT_GE(s.contact_z_mm, sim.world().contact_stage_z_mm(xy) - 0.05);
    EXPECT_LE(s.contact_z_mm,
              palp::testing::expected_contact_z_mm(sim.world(), xy, kOneBallThresholdG) + 0.08);
    EXPECT_GT(s.stiffness_n_per_mm, 0.05);
  }
}

TEST(ScanE2E, TcpDisconnectExitsThreeThenResumeReconnects) {
  devices::sim::Simulator sim(tcp_world());
  sim.start_tcp();
  ScratchDir dir;
  const std::string config = dir.file("tcp.toml");
  write_file(config, tcp_config(sim));
  const std::string db = dir.file("scan.db");
  devices::sim::LoadCellFaults drop;
  drop.drop_after_lines = 150;  // a few points into the scan
  sim.set_load_cell_faults(drop);
  const auto first = run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"});
  ASSERT_EQ(first.code, 3) << first.err;
  EXPECT_THAT(first.err, HasSubstr("loadcells"));
  EXPECT_EQ(scan_status(db, 1), "interrupted");
  const std::size_t done = stored_samples(db, 1).size();
  EXPECT_LT(done, 6u);
  sim.clear_faults();
  const auto second = run_cli({"scan", "--resume", "1", "--db", db, "--no-map", "--quiet"});
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_THAT(second.out, HasSubstr("scan 1 resumed"));
  EXPECT_EQ(scan_status(db, 1), "complete");
  expect_one_per_point(stored_samples(db, 1), 3, 2);
}

// `palpate sim` as a separate process serving the world, `palpate scan` against it.
TEST(ScanE2E, ScanAgainstAPalpateSimChild) {
  ScratchDir dir;
  std::string world = read_fixture("test_one_ball.toml");
  world = replace_once(world, "[simulator.clock]\nmode = \"instant\"",
                       "[simulator.clock]\nmode = \"scaled\"\nfactor = 4");
  world += "\n[simulator.load_cells]\nrate_hz = 250\n";
  write_file(dir.file("world.toml"), world);
  testing::Child sim({PALP_PALPATE_EXE, "sim", "--config", dir.file("world.toml"), "--max-seconds", "60"},
                     dir.file("sim.out"), dir.file("sim.err"));
  // Its three "<device> tcp://..." lines (or its end).
  std::map<std::string, std::string> uris;
  const std::regex line(R"((stage|actuators|loadcells) (tcp://127\.0\.0\.1:[0-9]+))");
  ::palp::testing::wait_until([&] {
    const std::string out = testing::read_file(dir.file("sim.out"));
    for (std::sregex_iterator it(out.begin(), out.end(), line), end; it != end; ++it)
      uris[(*it)[1]] = (*it)[2];
    return uris.size() >= 3 || sim.wait_for(std::chrono::milliseconds(0)) != -1;
  });
  ASSERT_EQ(uris.size(), 3u) << testing::read_file(dir.file("sim.err"));
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "stage = \"sim\"", "stage = \"" + uris["stage"] + "\"");
  text = replace_once(text, "actuators = \"sim\"", "actuators = \"" + uris["actuators"] + "\"");
  text = replace_once(text, "loadcells = \"sim\"", "loadcells = \"" + uris["loadcells"] + "\"");
  text = replace_once(text, "size_mm = [10, 6]", "size_mm = [4, 2]");
  text = replace_once(text, "[simulator.clock]\nmode = \"instant\"",
                      "[simulator.clock]\nmode = \"scaled\"\nfactor = 4");
  text += "\n[simulator.load_cells]\nrate_hz = 250\n";
  write_file(dir.file("scan.toml"), text);
  const auto r =
      run_exe({"scan", "--config", dir.file("scan.toml"), "--db", dir.file("scan.db"), "--no-map", "--quiet"},
              dir.file("scan"), std::chrono::seconds(60));
  EXPECT_EQ(r.code, 0) << r.err;
  expect_one_per_point(stored_samples(dir.file("scan.db"), 1), 3, 2);
  const int sim_code = sim.stop();
  EXPECT_TRUE(sim_code == 0 || sim_code == 130 || sim_code == 128 + SIGTERM) << sim_code;
}

}  // namespace
}  // namespace palp::cli
