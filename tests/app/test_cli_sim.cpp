// `palpate sim`: the real executable as a child process (it installs signal handlers and
// serves until a deadline or a signal), checked from the outside: the three device lines,
// a stage that answers `palpate stage status` while it runs, and how it ends.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "scratch_dir.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"

namespace palp::cli {
namespace {

using nlohmann::json;
using testing::CliResult;
using testing::run_cli;
using WallClock = std::chrono::steady_clock;

const std::string kWorld = std::string(PALP_FIXTURES_DIR) + "/sim_world.toml";

// The palpate executable with a pipe on its stdout; killed (SIGKILL) and reaped when
// destroyed if it is still running, so a failing test leaks no process.
class PalpateChild {
 public:
  explicit PalpateChild(std::vector<std::string> args) : args_(std::move(args)) {
    // Everything the child needs is prepared before fork: only exec-safe calls after it.
    args_.insert(args_.begin(), PALP_PALPATE_EXE);
    std::vector<char*> argv;
    argv.reserve(args_.size() + 1);
    for (auto& a : args_) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int null_fd = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    int fds[2];
    if (null_fd < 0 || ::pipe2(fds, O_CLOEXEC) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);  // dup2 clears close-on-exec on the copy
      ::dup2(null_fd, STDERR_FILENO);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(null_fd);
    ::close(fds[1]);
    out_fd_ = fds[0];
  }
  ~PalpateChild() {
    if (pid_ > 0 && !exit_status_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
  }
  PalpateChild(const PalpateChild&) = delete;
  PalpateChild& operator=(const PalpateChild&) = delete;

  bool started() const { return pid_ > 0 && out_fd_ >= 0; }

  // One stdout line (without '\n'), or nullopt at end of file or after `timeout`.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) {
    const auto deadline = WallClock::now() + timeout;
    while (true) {
      if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - WallClock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{out_fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[256];
      const ssize_t n = ::read(out_fd_, chunk, sizeof chunk);
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  void send(int signal_number) { ::kill(pid_, signal_number); }

  // The exit code (or 128 + signal if killed by one), or nullopt if still running after `timeout`.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = WallClock::now() + timeout;
    while (!exit_status_) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (WallClock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return exit_status_;
  }

 private:
  std::vector<std::string> args_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string buffer_;
  std::optional<int> exit_status_;
};

struct DeviceLines {
  std::string clock;  // "realtime", "instant" or "scaled:F"
  std::string stage, actuators, loadcells, weights;
};

// Reads and checks the four device lines `palpate sim` prints first, and the clock line.
DeviceLines read_device_lines(PalpateChild& child) {
  DeviceLines d;
  const std::regex line_re(R"(^(stage|actuators|loadcells|weights) (tcp://127\.0\.0\.1:([0-9]{1,5}))$)");
  const std::vector<std::string> names{"stage", "actuators", "loadcells", "weights"};
  for (const std::string& expected : names) {
    const auto line = child.read_line(std::chrono::seconds(5));
    EXPECT_TRUE(line.has_value()) << "no '" << expected << "' line";
    if (!line) return d;
    std::smatch m;
    EXPECT_TRUE(std::regex_match(*line, m, line_re)) << *line;
    if (m.empty()) return d;
    EXPECT_EQ(m[1].str(), expected);
    const int port = std::stoi(m[3].str());
    EXPECT_GT(port, 0);
    EXPECT_LT(port, 65536);
    (expected == "stage"       ? d.stage
     : expected == "actuators" ? d.actuators
     : expected == "loadcells" ? d.loadcells
                               : d.weights) = m[2].str();
  }
  const auto clock = child.read_line(std::chrono::seconds(5));
  EXPECT_TRUE(clock.has_value()) << "no 'clock' line";
  if (clock && clock->rfind("clock ", 0) == 0) d.clock = clock->substr(6);
  return d;
}

TEST(CliSim, ServesTheThreeDevicesAndStopsByItself) {
  const auto t0 = WallClock::now();
  PalpateChild child({"sim", "--config", kWorld, "--max-seconds", "3", "--clock", "realtime"});
  ASSERT_TRUE(child.started());
  const DeviceLines d = read_device_lines(child);
  ASSERT_FALSE(d.stage.empty());
  EXPECT_NE(d.stage, d.actuators);
  EXPECT_NE(d.actuators, d.loadcells);

  const CliResult st = run_cli({"stage", "status", "--stage", d.stage, "--json"});
  ASSERT_EQ(st.code, 0) << st.err;
  const json j = json::parse(st.out);
  EXPECT_EQ(j.at("state"), "Idle");
  ASSERT_EQ(j.at("mpos_mm").size(), 3u);
  EXPECT_NEAR(j["mpos_mm"][0].get<double>(), 50.0, 1e-3);  // initial_mm of sim_world.toml
  const CliResult rd =
      run_cli({"robot", "read", "--actuators", d.actuators, "--loadcells", d.loadcells, "--json"});
  ASSERT_EQ(rd.code, 0) << rd.err;
  EXPECT_EQ(json::parse(rd.out).at("tau_g").size(), 3u);

  const auto code = child.wait_exit(std::chrono::seconds(8));
  ASSERT_TRUE(code.has_value()) << "palpate sim did not stop after --max-seconds 3";
  EXPECT_EQ(*code, 0);
  EXPECT_GE(std::chrono::duration<double>(WallClock::now() - t0).count(), 2.9);
  EXPECT_FALSE(child.read_line(std::chrono::milliseconds(100)).has_value());  // nothing more on stdout
  // The servers are gone with it.
  EXPECT_EQ(run_cli({"stage", "status", "--stage", d.stage}).code, 3);
}

// The README's example: a world whose clock is instant, served without --clock. Its hosts are
// other processes, which cannot advance an instant clock, so it is served in real time and
// says so; the load cells then deliver readings.
TEST(CliSim, AnInstantWorldIsServedInRealTimeSoOtherProcessesGetReadings) {
  PalpateChild child({"sim", "--config", kWorld, "--max-seconds", "20"});
  ASSERT_TRUE(child.started());
  const DeviceLines d = read_device_lines(child);
  ASSERT_FALSE(d.loadcells.empty());
  EXPECT_EQ(d.clock, "realtime");
  const CliResult rd =
      run_cli({"robot", "read", "--actuators", d.actuators, "--loadcells", d.loadcells, "--json"});
  ASSERT_EQ(rd.code, 0) << rd.err;
  EXPECT_EQ(json::parse(rd.out).at("tau_g").size(), 3u);
  child.send(SIGTERM);
  EXPECT_TRUE(child.wait_exit(std::chrono::seconds(5)).has_value());
}

TEST(CliSim, AnExplicitClockIsServedAsAsked) {
  PalpateChild child({"sim", "--config", kWorld, "--max-seconds", "20", "--clock", "scaled:4"});
  ASSERT_TRUE(child.started());
  const DeviceLines d = read_device_lines(child);
  ASSERT_FALSE(d.stage.empty());
  EXPECT_EQ(d.clock, "scaled:4");
  child.send(SIGTERM);
  EXPECT_TRUE(child.wait_exit(std::chrono::seconds(5)).has_value());
}

void expect_signal_stops_it(int signal_number, int expected_code) {
  PalpateChild child({"sim", "--config", kWorld, "--max-seconds", "30", "--clock", "realtime"});
  ASSERT_TRUE(child.started());
  const DeviceLines d = read_device_lines(child);
  ASSERT_FALSE(d.stage.empty());
  EXPECT_EQ(run_cli({"stage", "status", "--stage", d.stage}).code, 0);
  const auto t0 = WallClock::now();
  child.send(signal_number);
  const auto code = child.wait_exit(std::chrono::seconds(5));
  ASSERT_TRUE(code.has_value()) << "palpate sim ignored signal " << signal_number;
  EXPECT_EQ(*code, expected_code);
  EXPECT_LT(std::chrono::duration<double>(WallClock::now() - t0).count(), 5.0);
}

TEST(CliSim, SigtermStopsItEarlyWithExit0) { expect_signal_stops_it(SIGTERM, 0); }

TEST(CliSim, SigintStopsItWithExit130) { expect_signal_stops_it(SIGINT, 130); }

// Ctrl-C during `palpate stage move` (a long one, served in real time): the move is held,
// the rest cancelled at Hold:0 (no alarm, position kept), the command exits 130 with where it
// stopped, and the stage answers afterwards with that position.
TEST(CliSim, SigintDuringAStageMoveHoldsItAndKeepsThePosition) {
  PalpateChild sim({"sim", "--config", kWorld, "--max-seconds", "60", "--clock", "realtime"});
  ASSERT_TRUE(sim.started());
  const DeviceLines d = read_device_lines(sim);
  ASSERT_FALSE(d.stage.empty());
  // 30 mm at 300 mm/min: six seconds.
  PalpateChild move({"stage", "move", "--stage", d.stage, "--x", "80", "--feed", "300", "--json"});
  ASSERT_TRUE(move.started());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  move.send(SIGINT);
  const auto code = move.wait_exit(std::chrono::seconds(5));
  ASSERT_TRUE(code.has_value()) << "stage move ignored SIGINT";
  EXPECT_EQ(*code, 130);
  const auto line = move.read_line(std::chrono::seconds(1));
  ASSERT_TRUE(line.has_value()) << "no status after the stop";
  const json stopped = json::parse(*line);
  EXPECT_EQ(stopped.at("state"), "Idle");
  EXPECT_FALSE(stopped.at("position_lost").get<bool>());
  const double x_mm = stopped["mpos_mm"][0].get<double>();
  EXPECT_GT(x_mm, 50.5);
  EXPECT_LT(x_mm, 79.0);
  const CliResult st = run_cli({"stage", "status", "--stage", d.stage, "--json"});
  ASSERT_EQ(st.code, 0) << st.err;
  const json after = json::parse(st.out);
  EXPECT_EQ(after.at("state"), "Idle");
  EXPECT_FALSE(after.at("position_lost").get<bool>());
  EXPECT_NEAR(after["mpos_mm"][0].get<double>(), x_mm, 1e-3);
}

// `calibrate loadcells` against the TCP devices of `palpate sim`: its pulley hangs the masses
// (--weights), and the gains come out as the simulated board's true ones.
TEST(CliSim, CalibrateLoadCellsOverTcpHasThePulleyHangTheMasses) {
  const std::string rig = std::string(PALP_FIXTURES_DIR) + "/paper_rig.toml";
  PalpateChild sim({"sim", "--config", rig, "--max-seconds", "60", "--clock", "realtime"});
  ASSERT_TRUE(sim.started());
  const DeviceLines d = read_device_lines(sim);
  ASSERT_FALSE(d.weights.empty());
  testing::ScratchDir dir;
  const CliResult r = run_cli({"calibrate", "loadcells", "--config", rig, "--db", dir.file("c.db"),
                               "--actuators", d.actuators, "--loadcells", d.loadcells, "--weights", d.weights,
                               "--mass-g", "500", "--readings", "80", "--settle-s", "0.2", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  const double truth[3] = {0.52, 0.47, 0.61};  // [simulator.loadcells] of paper_rig.toml
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(j["gain_g_per_count"][i].get<double>(), truth[i], 0.01 * truth[i]) << i;
  // Without the pulley and without a terminal, nobody hangs the masses: refused, naming --weights.
  testing::ChildSetup no_terminal;
  no_terminal.null_stdin = true;
  const auto no_one =
      testing::run_exe({"calibrate", "loadcells", "--config", rig, "--db", dir.file("c.db"), "--actuators",
                        d.actuators, "--loadcells", d.loadcells, "--mass-g", "500"},
                       dir.file("n"), std::chrono::seconds(30), no_terminal);
  EXPECT_EQ(no_one.code, 2);
  EXPECT_NE(no_one.err.find("--weights"), std::string::npos) << no_one.err;
}

TEST(CliSim, BadArgumentsExit2WithNothingOnStdout) {
  const std::vector<std::vector<std::string>> cases{
      {"sim"},
      {"sim", "--config", "/nonexistent/world.toml"},
      {"sim", "--config", kWorld, "--max-seconds", "-1"},
      {"sim", "--config", kWorld, "--clock", "fast"},
      {"sim", "--config", kWorld, "--clock", "scaled:0"},
      {"sim", "--config", kWorld, "--clock", "scaled:x"},
      {"sim", "--config", std::string(PALP_FIXTURES_DIR) + "/bad_configs/simulator_unknown_key.toml"},
  };
  for (const auto& args : cases) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.code, 2) << args.back() << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << args.back() << "\n" << r.out;
    EXPECT_FALSE(r.err.empty()) << args.back();
  }
  EXPECT_NE(run_cli({"sim", "--config", kWorld, "--clock", "scaled:0"}).err.find("--clock"),
            std::string::npos);
}

// A clock that would take years of wall time per simulated second is refused, as in a config.
TEST(CliSim, AbsurdClockFactorsExit2) {
  const std::vector<std::vector<std::string>> cases{
      {"sim", "--config", kWorld, "--max-seconds", "1", "--clock", "scaled:1e-300"},
      {"sim", "--config", kWorld, "--max-seconds", "1", "--clock", "scaled:0.0009"},
      {"sim", "--config", std::string(PALP_FIXTURES_DIR) + "/bad_configs/clock_factor_tiny.toml",
       "--max-seconds", "1"},
  };
  for (const auto& args : cases) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.code, 2) << args[2] << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  EXPECT_NE(run_cli(cases[0]).err.find("--clock"), std::string::npos);
  EXPECT_NE(run_cli(cases[2]).err.find("simulator.clock.factor"), std::string::npos);
}

TEST(CliSim, HelpDescribesTheDeviceLines) {
  const CliResult r = run_cli({"sim", "--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("stage tcp://127.0.0.1:PORT"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--max-seconds"), std::string::npos);
}

}  // namespace
}  // namespace palp::cli
