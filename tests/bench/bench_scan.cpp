// BM_ScanPaperPhantom: the whole 1 mm raster of the paper phantom (81 x 26 = 2106 points)
// against the instant-clock simulator over loopback TCP, drivers on the simulator's clock,
// every sample committed to a scan database in a temporary file. Reports host time per
// point and the simulated physical duration of the scan, for each probe method: the
// threshold (target < 1 ms a point) and the curve, whose stroke streams about 80 readings a
// point through the load cells' socket.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>

#include <benchmark/benchmark.h>

#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/rig/simulator_setup.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/plan/sequence_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"

namespace {

using namespace palp;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("not found: " + from);
  return text.replace(at, from.size(), to);
}

void BM_ScanPaperPhantom(benchmark::State& state, const char* method) {
  const std::string fixture = read_file(std::string(PALP_FIXTURES_DIR) + "/paper_phantom.toml");
  const scan::ScanConfig world_config = scan::parse_scan_config(fixture, "paper_phantom.toml");
  const auto folder =
      std::filesystem::temp_directory_path() / ("palp_bench_scan_" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  double physical_s = 0.0;
  int points = 0;
  int runs = 0;
  double host_s = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    auto sim = std::make_unique<devices::sim::Simulator>(rig::simulator_config(world_config));
    sim->start_tcp();
    std::string text = fixture;
    text = replace_once(text, "method = \"curve\"", "method = \"" + std::string(method) + "\"");
    text = replace_once(text, "stage = \"sim\"", "stage = \"" + sim->tcp_uri(devices::sim::kStage) + "\"");
    text = replace_once(text, "actuators = \"sim\"",
                        "actuators = \"" + sim->tcp_uri(devices::sim::kActuators) + "\"");
    text = replace_once(text, "loadcells = \"sim\"",
                        "loadcells = \"" + sim->tcp_uri(devices::sim::kLoadCells) + "\"");
    const scan::ScanConfig config = scan::parse_scan_config(text, "bench");
    const scan::ScanPlan plan = scan::plan_scan(config);
    const auto db_path = folder / ("scan_" + std::to_string(runs) + ".db");
    std::filesystem::remove(db_path);
    state.ResumeTiming();

    const auto t0 = std::chrono::steady_clock::now();
    auto rig = rig::open_rig(config, sim->clock());
    if (!rig) {
      state.SkipWithError(rig.error().describe().c_str());
      break;
    }
    std::optional<rig::OpenedRig> opened(std::move(*rig));
    storage::Database db = storage::Database::open(db_path);
    storage::Repository repo(db);
    storage::NewScan scan;
    scan.config_text = config.text;
    scan.planned_points = static_cast<std::int64_t>(plan.points.size());
    const std::int64_t id = repo.create_scan(scan);
    scan::ScanStart start = scan::prepare_scan(config);
    const std::atomic<bool> stop{false};
    const scan::ScanResult result = scan::make_session(config, opened->rig(), repo, id)->run(start, stop);
    host_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (result.end != scan::ScanEnd::kComplete ||
        result.total_samples != static_cast<int>(plan.points.size())) {
      const std::string why = std::string("scan did not complete: ") + scan::to_string(result.end) +
                              (result.error ? ": " + result.error->describe() : std::string());
      state.SkipWithError(why.c_str());
      break;
    }
    physical_s = result.physical_duration_s;
    points = result.total_samples;
    ++runs;

    state.PauseTiming();
    opened.reset();  // drivers before the simulator that serves them
    sim.reset();
    state.ResumeTiming();
  }
  std::filesystem::remove_all(folder);
  if (runs > 0) {
    state.counters["points"] = points;
    state.counters["us_per_point"] = 1e6 * host_s / (runs * static_cast<double>(points));
    state.counters["physical_s"] = physical_s;
    state.counters["physical_s_per_point"] = physical_s / points;
  }
}
BENCHMARK_CAPTURE(BM_ScanPaperPhantom, threshold, "threshold")->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_ScanPaperPhantom, curve, "curve")->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
