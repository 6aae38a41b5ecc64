// One process drives a rig: the real palpate binary, twice on one `palpate sim`, and every
// command that drives devices against devices another process holds the rig lock of.

#include <unistd.h>

#include <chrono>
#include <map>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/devices/rig_lock.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "scoped_lock_dir.hpp"
#include "silent_tcp_device.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"

namespace palp::cli {
namespace {

using palp::testing::SilentDevice;
using testing::Child;
using ::testing::HasSubstr;
using testing::read_fixture;
using testing::replace_once;
using testing::ScratchDir;
using testing::stored_samples;
using testing::write_file;

// The three devices of test_one_ball.toml pointed at `uris`.
std::string config_on(const std::map<std::string, std::string>& uris, const std::string& size) {
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "stage = \"sim\"", "stage = \"" + uris.at("stage") + "\"");
  text = replace_once(text, "actuators = \"sim\"", "actuators = \"" + uris.at("actuators") + "\"");
  text = replace_once(text, "loadcells = \"sim\"", "loadcells = \"" + uris.at("loadcells") + "\"");
  text = replace_once(text, "size_mm = [10, 6]", "size_mm = " + size);
  text = replace_once(text, "[simulator.clock]\nmode = \"instant\"",
                      "[simulator.clock]\nmode = \"scaled\"\nfactor = 4");
  return text + "\n[simulator.load_cells]\nrate_hz = 250\n";
}

// Two real palpate processes on one `palpate sim`: the second scan, of another config on the
// same devices, is refused with exit 3 naming the first's pid, and the first goes on.
TEST(RigLockCli, ASecondScanOnTheSameDevicesExits3NamingTheFirst) {
  ScratchDir dir;
  const palp::testing::ScopedLockDir locks(dir.file("locks"));
  std::string world = read_fixture("test_one_ball.toml");
  world = replace_once(world, "[simulator.clock]\nmode = \"instant\"",
                       "[simulator.clock]\nmode = \"scaled\"\nfactor = 4");
  world += "\n[simulator.load_cells]\nrate_hz = 250\n";
  write_file(dir.file("world.toml"), world);
  Child sim({PALP_PALPATE_EXE, "sim", "--config", dir.file("world.toml"), "--max-seconds", "120"},
            dir.file("sim.out"), dir.file("sim.err"));
  std::map<std::string, std::string> uris;
  const std::regex line(R"((stage|actuators|loadcells) (tcp://127\.0\.0\.1:[0-9]+))");
  while (uris.size() < 3 && sim.wait_for(std::chrono::milliseconds(20)) == -1) {
    const std::string out = testing::read_file(dir.file("sim.out"));
    for (std::sregex_iterator it(out.begin(), out.end(), line), end; it != end; ++it)
      uris[(*it)[1]] = (*it)[2];
  }
  ASSERT_EQ(uris.size(), 3u) << testing::read_file(dir.file("sim.err"));
  write_file(dir.file("first.toml"), config_on(uris, "[10, 6]"));
  write_file(dir.file("second.toml"), config_on(uris, "[4, 2]"));

  const std::string first_db = dir.file("first.db");
  Child first(
      {PALP_PALPATE_EXE, "scan", "--config", dir.file("first.toml"), "--db", first_db, "--no-map", "--quiet"},
      dir.file("first.out"), dir.file("first.err"));
  // It drives the rig once its scan is recorded (the devices are opened first).
  while (first.wait_for(std::chrono::milliseconds(10)) == -1 && testing::scan_status(first_db, 1).empty()) {
  }
  ASSERT_TRUE(first.running()) << testing::read_file(dir.file("first.err"));

  const auto second = testing::run_exe(
      {"scan", "--config", dir.file("second.toml"), "--db", dir.file("second.db"), "--no-map", "--quiet"},
      dir.file("second"));
  EXPECT_EQ(second.code, 3) << second.err;
  EXPECT_THAT(second.err, HasSubstr("in use"));
  EXPECT_THAT(second.err, HasSubstr("pid " + std::to_string(first.pid())));
  EXPECT_THAT(second.err, HasSubstr("palpate scan"));
  EXPECT_EQ(testing::scan_status(dir.file("second.db"), 1), "");  // nothing recorded

  // The first goes on probing: one more sample after the refusal.
  const std::size_t before = stored_samples(first_db, 1).size();
  while (first.wait_for(std::chrono::milliseconds(10)) == -1 &&
         stored_samples(first_db, 1).size() <= before) {
  }
  EXPECT_GT(stored_samples(first_db, 1).size(), before) << testing::read_file(dir.file("first.err"));
  first.stop();
  sim.stop();
}

// Every command that drives devices takes their rig locks: while another process holds them,
// each exits 3 naming the holder's pid, and none so much as connects to a device. (`register`
// and `calibrate kinematics` on real devices need an operator at a terminal, which is asked for
// before any device; they open the rig as the scan does.)
TEST(RigLockCli, EveryDeviceCommandIsRefusedWhileAnotherProcessDrivesTheRig) {
  ScratchDir dir;
  const palp::testing::ScopedLockDir locks(dir.file("locks"));
  SilentDevice stage, actuators, loadcells, weights;
  ASSERT_NE(stage.port(), 0);
  std::vector<devices::RigLock> held;
  for (SilentDevice* d : {&stage, &actuators, &loadcells, &weights}) {
    auto lock =
        devices::RigLock::acquire(devices::RigLock::tcp_key("127.0.0.1", d->port()), "test", d->uri());
    ASSERT_TRUE(lock);
    held.push_back(std::move(*lock));
  }
  write_file(
      dir.file("rig.toml"),
      config_on({{"stage", stage.uri()}, {"actuators", actuators.uri()}, {"loadcells", loadcells.uri()}},
                "[4, 2]"));
  const std::string rig = dir.file("rig.toml");
  const std::string db = dir.file("rig.db");
  const std::vector<std::vector<std::string>> commands{
      {"scan", "--config", rig, "--db", db, "--no-map", "--quiet"},
      {"stage", "status", "--stage", stage.uri()},
      {"stage", "move", "--stage", stage.uri(), "--x", "60", "--y", "30"},
      {"stage", "home", "--stage", stage.uri()},
      {"robot", "status", "--actuators", actuators.uri(), "--loadcells", loadcells.uri()},
      {"robot", "tare", "--actuators", actuators.uri(), "--loadcells", loadcells.uri()},
      {"calibrate", "loadcells", "--config", rig, "--db", db, "--weights", weights.uri(), "--mass-g", "500"},
      {"validate", "--config", rig, "--db", db, "--weights", weights.uri()},
  };
  testing::ChildSetup no_terminal;
  no_terminal.null_stdin = true;
  for (const auto& args : commands) {
    const std::string name = args[0] + (args[1].rfind("--", 0) == 0 ? "" : " " + args[1]);
    const auto r = testing::run_exe(args, dir.file("cmd"), std::chrono::seconds(60), no_terminal);
    EXPECT_EQ(r.code, 3) << name << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr("in use")) << name;
    EXPECT_THAT(r.err, HasSubstr("pid " + std::to_string(::getpid()))) << name;
    for (SilentDevice* d : {&stage, &actuators, &loadcells, &weights})
      EXPECT_FALSE(d->connected()) << name << " connected to " << d->uri();
  }
}

// A resume onto devices another process drives is refused at their rig locks, and the scan's
// log says only that: no `devices` move and no take-over is recorded for a resume that did
// not happen.
TEST(RigLockCli, AResumeRefusedAtTheRigLockRecordsNoDeviceMove) {
  ScratchDir dir;
  const palp::testing::ScopedLockDir locks(dir.file("locks"));
  const std::string config = dir.file("drop.toml");
  write_file(config,
             read_fixture("test_one_ball.toml") + "\n[simulator.faults.stage]\ndrop_after_lines = 150\n");
  const std::string db = dir.file("scan.db");
  ASSERT_EQ(testing::run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"}).code, 3);
  const auto event_kinds = [&] {
    storage::Database d = storage::Database::open(db, {storage::OpenOptions::Mode::kRead});
    std::vector<std::string> kinds;
    for (const auto& e : storage::Repository(d).list_events(1)) kinds.push_back(e.kind);
    return kinds;
  };
  const std::size_t before = event_kinds().size();
  // This test process stands for the other one: it holds the three devices' locks.
  std::vector<devices::RigLock> held;
  for (const auto& [device, port] : {std::pair{"stage", 1}, {"actuators", 2}, {"loadcells", 3}}) {
    const std::string address = "tcp://127.0.0.1:" + std::to_string(port);
    auto lock = devices::RigLock::acquire(
        devices::RigLock::tcp_key("127.0.0.1", static_cast<std::uint16_t>(port)), device, address);
    ASSERT_TRUE(lock.has_value()) << lock.error().describe();
    held.push_back(std::move(*lock));
  }
  const auto r = testing::run_exe({"scan", "--resume", "1", "--db", db, "--stage", "tcp://127.0.0.1:1",
                                   "--actuators", "tcp://127.0.0.1:2", "--loadcells", "tcp://127.0.0.1:3"},
                                  dir.file("resume"));
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_THAT(r.err, HasSubstr("pid " + std::to_string(::getpid())));
  const auto kinds = event_kinds();
  ASSERT_GE(kinds.size(), before);
  for (std::size_t i = before; i < kinds.size(); ++i) {
    EXPECT_NE(kinds[i], "devices") << "a refused resume moved no device";
    EXPECT_NE(kinds[i], "resume");
  }
  EXPECT_EQ(testing::scan_status(db, 1), "interrupted");
}

}  // namespace
}  // namespace palp::cli
