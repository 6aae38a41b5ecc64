// `palpate sim`: the simulated stage, actuators and load cells on loopback TCP ports.

#include <atomic>
#include <chrono>
#include <csignal>
#include <optional>
#include <ostream>
#include <string>
#include <thread>

#include <fmt/format.h>

#include "commands.hpp"
#include "palp/core/config_error.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "stop_signals.hpp"

namespace palp::cli {
namespace {

namespace sim = palp::devices::sim;

// "realtime" or "scaled:F" (F simulated seconds per wall second, in the range a config's
// simulator.clock.factor has). "instant" is refused (below).
sim::ClockConfig parse_clock_flag(const std::string& text) {
  sim::ClockConfig c;
  if (text.rfind("scaled:", 0) == 0) {
    const std::string f = text.substr(7);
    std::size_t used = 0;
    double factor = 0;
    try {
      factor = std::stod(f, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != f.size() || !(factor >= sim::kMinClockFactor && factor <= sim::kMaxClockFactor)) {
      throw UsageError(fmt::format("--clock: bad factor in '{}' (expected scaled:F with {:g} <= F <= {:g})",
                                   text, sim::kMinClockFactor, sim::kMaxClockFactor));
    }
    c.mode = sim::ClockMode::kScaled;
    c.factor = factor;
    return c;
  }
  if (text == "realtime") {
    c.mode = sim::ClockMode::kRealtime;
    return c;
  }
  if (text == "instant") {
    // An instant clock moves only when its host sleeps on it; the hosts of a served world are
    // other processes, which cannot, so its load cells would give one reading and then none.
    throw UsageError(
        "--clock instant: not for a served simulator: hosts in other processes cannot advance an instant "
        "clock, so its load cells would go stale after one reading; use realtime or scaled:F");
  }
  throw UsageError("--clock: '" + text + "' is not realtime or scaled:F");
}

std::string clock_name(const sim::ClockConfig& c) {
  switch (c.mode) {
    case sim::ClockMode::kRealtime: return "realtime";
    case sim::ClockMode::kInstant: return "instant";
    case sim::ClockMode::kScaled: return fmt::format("scaled:{}", c.factor);
  }
  return "unknown";
}

struct SimFlags {
  std::string config;
  std::optional<double> max_seconds;
  std::optional<std::string> clock;
};

int run_sim(const SimFlags& f, CommandContext& ctx) {
  if (f.max_seconds && !(*f.max_seconds >= 0)) throw UsageError("--max-seconds: must be >= 0");
  std::optional<sim::ClockConfig> clock;
  if (f.clock) clock = parse_clock_flag(*f.clock);
  sim::SimulatorConfig config;
  try {
    config = sim::simulator_config_from_file(f.config);
  } catch (const core::ConfigError& e) {
    throw UsageError("--config " + f.config + ": " + e.what());
  }
  if (clock) {
    config.world.clock = *clock;
  } else if (config.world.clock.mode == sim::ClockMode::kInstant) {
    // An instant clock moves only when a host sleeps on it, which a host in another process
    // cannot do: its load cells would never deliver a reading. Served, the world runs in
    // real time unless --clock asks for instant explicitly.
    config.world.clock = sim::ClockConfig{};
    config.world.clock.mode = sim::ClockMode::kRealtime;
  }

  StopSignalScope signals;
  sim::Simulator simulator(config);
  try {
    simulator.start_tcp();
  } catch (const std::runtime_error& e) {
    ctx.err << "palpate sim: " << e.what() << "\n";
    return kExitDevice;
  }
  for (const char* device : {sim::kStage, sim::kActuators, sim::kLoadCells, sim::kWeights}) {
    ctx.out << device << " " << simulator.tcp_uri(device) << std::endl;  // flushed: scripts wait for it
  }
  ctx.out << "clock " << clock_name(config.world.clock) << std::endl;
  const auto start = std::chrono::steady_clock::now();
  const auto limit = f.max_seconds
                         ? std::optional(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                               std::chrono::duration<double>(*f.max_seconds)))
                         : std::nullopt;
  while (!StopSignalScope::requested().load()) {
    if (limit && std::chrono::steady_clock::now() - start >= *limit) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  simulator.stop_tcp();
  return StopSignalScope::signal_number() == SIGINT ? kExitInterrupted : kExitOk;
}

}  // namespace

void register_sim_command(CLI::App& app, CommandContext& ctx) {
  auto flags = std::make_shared<SimFlags>();
  CLI::App* cmd = app.add_subcommand(
      "sim",
      "Run the simulated stage, actuators, load cells and weights pulley on 127.0.0.1 TCP ports "
      "(OS-chosen); prints one line per device ('stage tcp://127.0.0.1:PORT') and serves until "
      "SIGINT/SIGTERM/SIGHUP or --max-seconds");
  cmd->add_option("--config", flags->config, "TOML file with a [simulator] table (and [simulator.faults])")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--max-seconds", flags->max_seconds, "stop by itself after this many wall-clock seconds");
  cmd->add_option(
      "--clock", flags->clock,
      "realtime | scaled:F (overrides [simulator.clock]; an instant clock in the config is served as "
      "realtime, and --clock instant is refused, since hosts in other processes cannot advance it)");
  cmd->callback([flags, &ctx] { ctx.exit_code = run_sim(*flags, ctx); });
}

}  // namespace palp::cli
