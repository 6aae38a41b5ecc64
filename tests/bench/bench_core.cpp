// Speed of the intrinsic force sensor's hot path (target: under 1 microsecond per estimate).

#include <benchmark/benchmark.h>

#include "palp/core/force_sensor.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/screw_analysis.hpp"
#include "palp/core/statics.hpp"

namespace {

using namespace palp::core;

// One full estimate from psi and tau with the point-contact prior, Table II parameters.
void BM_SenseWrench(benchmark::State& state) {
  const RobotParameters params = table_ii_parameters();
  const IntrinsicForceSensor sensor(params);
  const WrenchPrior prior = WrenchPrior::point_contact_with_friction(Vector3::UnitX(), Vector3::UnitY());
  Configuration psi{deg_to_rad(45.0), deg_to_rad(135.0)};
  Vector6 W = Vector6::Zero();
  W.head<3>() << 0.2, 0.15, 0.0;
  Vector3 tau = actuation_forces(params, psi, W);
  for (auto _ : state) {
    benchmark::DoNotOptimize(psi);
    benchmark::DoNotOptimize(tau);
    SensedWrench w = sensor.sense(psi, tau, prior);
    benchmark::DoNotOptimize(w);
  }
}
BENCHMARK(BM_SenseWrench);

void BM_TwistJacobian(benchmark::State& state) {
  const RobotParameters params = table_ii_parameters();
  Configuration psi{deg_to_rad(30.0), deg_to_rad(45.0)};
  for (auto _ : state) {
    benchmark::DoNotOptimize(psi);
    Matrix62 J = twist_jacobian(params, psi);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_TwistJacobian);

void BM_AnalyzeScrews(benchmark::State& state) {
  const RobotParameters params = table_ii_parameters();
  Configuration psi{deg_to_rad(30.0), deg_to_rad(45.0)};
  for (auto _ : state) {
    benchmark::DoNotOptimize(psi);
    ScrewAnalysis a = analyze_screws(params, psi);
    benchmark::DoNotOptimize(a);
  }
}
BENCHMARK(BM_AnalyzeScrews);

}  // namespace
