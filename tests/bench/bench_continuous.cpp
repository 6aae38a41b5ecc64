// Sliding palpation's per-row work: every reading of one 80 mm row at 10 mm/s and 80 Hz (640
// readings) sensed with the point-contact-with-friction prior, Eq. (21), its stiffness binned
// onto the grid's points (0.5 mm bins, 1 mm step). Target: under 1 ms a row, so that the host
// keeps up with the board by a wide margin.

#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "palp/core/force_sensor.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"
#include "palp/mapping/field/reading_bins.hpp"

namespace {

using namespace palp::core;
using palp::field::FieldGeometry;
using palp::field::ReadingBins;

constexpr int kReadings = 640;
constexpr double kRowMm = 80.0;

void BM_ContinuousRow(benchmark::State& state) {
  const RobotParameters params = table_ii_parameters();
  const IntrinsicForceSensor sensor(params);
  const Configuration psi{deg_to_rad(60.0), 0.0};
  const Vector3 n_n_B = Vector3::UnitX();
  const Vector3 n_t_B = Vector3::UnitY();
  const WrenchPrior prior = WrenchPrior::point_contact_with_friction(n_n_B, n_t_B);
  const Vector3 tare = actuation_forces(params, psi, Vector6::Zero());
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<Vector3> tau(kReadings);
  std::vector<double> x_mm(kReadings);
  for (int i = 0; i < kReadings; ++i) {
    Vector6 W = Vector6::Zero();
    W.head<3>() = 0.22 * n_n_B + 0.066 * n_t_B;
    tau[i] = actuation_forces(params, psi, W) + Vector3(noise(rng), noise(rng), noise(rng));
    x_mm[i] = 5.0 + kRowMm * i / (kReadings - 1);
  }
  const FieldGeometry grid{81, 26, 5.0, 5.0, 1.0};
  const double depth_mm = 0.5;
  for (auto _ : state) {
    ReadingBins bins(grid, 0.5);
    for (int i = 0; i < kReadings; ++i) {
      const SensedWrench w = sensor.sense(psi, tau[i], prior, tare);
      bins.add(x_mm[i], 17.0, w.force_B().dot(n_n_B) / depth_mm);
    }
    benchmark::DoNotOptimize(bins.mean(40, 12));
  }
  state.counters["readings"] = kReadings;
}
BENCHMARK(BM_ContinuousRow)->Unit(benchmark::kMillisecond);

}  // namespace
