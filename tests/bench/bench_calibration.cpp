// Speed of the calibration fits (target under 10 ms each): Eq. (32) over the default plan's 28
// poses, and over 10,000 measured poses; the sample registration from 3 and 1,000 marks.

#include <vector>

#include <benchmark/benchmark.h>

#include "palp/core/kinematic_calibration.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/sample_registration.hpp"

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

// The sample registration from N marks on a half-turned sample (3: the default corners).
void BM_RegistrationFit(benchmark::State& state) {
  const auto n = static_cast<int>(state.range(0));
  std::vector<Eigen::Vector2d> p_K_m, p_S_m;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d k(0.09 * (i % 3) / 2.0 + 0.001 * i, 0.035 * ((i / 3) % 2) + 0.0005 * i);
    p_K_m.push_back(k);
    p_S_m.push_back(Eigen::Vector2d(0.095, 0.040) - k + Eigen::Vector2d(1e-5 * ((i * 7919) % 13 - 6), 0.0));
  }
  for (auto _ : state) {
    RegistrationFit fit = fit_sample_registration(p_K_m, p_S_m);
    benchmark::DoNotOptimize(fit);
  }
}
BENCHMARK(BM_RegistrationFit)->Arg(3)->Arg(1000)->Unit(benchmark::kMicrosecond);

}  // namespace
