// Speed of the calibration fits (target under 10 ms each): Eq. (32) over the default plan's 28
// poses, and over 10,000 measured poses.

#include <vector>

#include <benchmark/benchmark.h>

#include "palp/core/kinematic_calibration.hpp"
#include "palp/core/notation.hpp"

namespace {

using namespace palp::core;

void BM_KinematicFit(benchmark::State& state) {
  const auto n = static_cast<int>(state.range(0));
  std::vector<double> desired, actual;
  for (int i = 0; i < n; ++i) {
    const double d = deg_to_rad(90.0 - 90.0 * (i % 10) / 9.0);
    desired.push_back(d);
    actual.push_back((d + deg_to_rad(15.21)) / 1.169 + deg_to_rad(0.2) * ((i * 7919) % 13 - 6) / 6.0);
  }
  for (auto _ : state) {
    KinematicFit fit = fit_kinematic_calibration(desired, actual);
    benchmark::DoNotOptimize(fit);
  }
}
BENCHMARK(BM_KinematicFit)->Arg(28)->Arg(10000)->Unit(benchmark::kMicrosecond);

}  // namespace
