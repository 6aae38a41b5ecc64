// Device-path benchmarks against the simulator.

#include <benchmark/benchmark.h>

#include <stdexcept>

#include "palp/core/notation.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/sim/simulator.hpp"

namespace {

namespace sim = palp::devices::sim;

// One relative move plus its completion (G4 P0 dwell sync) through the real GrblStage driver
// over loopback TCP, against the instant-clock simulator. Target: > 5,000 moves/s.
void BM_StageMoveSync(benchmark::State& state) {
  sim::SimulatorConfig config;
  config.world.clock.mode = sim::ClockMode::kInstant;
  sim::Simulator simulator(config);
  simulator.start_tcp();
  palp::devices::grbl::GrblStageOptions options;
  options.grbl.sync = palp::devices::grbl::SyncMode::kDwell;
  auto stage =
      palp::devices::grbl::open_grbl_stage(simulator.tcp_uri(sim::kStage), options, simulator.clock());
  if (!stage) {
    state.SkipWithError(stage.error().describe().c_str());
    return;
  }
  double step = palp::core::mm_to_m(0.1);
  for (auto _ : state) {
    auto r = (*stage)->move_by(palp::core::Vector3(step, 0.0, 0.0), 3000.0);
    if (!r) {
      state.SkipWithError(r.error().describe().c_str());
      break;
    }
    step = -step;  // stay inside the travel
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["moves_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StageMoveSync)->Unit(benchmark::kMicrosecond)->MinTime(1.0)->UseRealTime();

}  // namespace
