// Speed of the intrinsic force sensor's hot path (target: under 1 microsecond per estimate) and
// of a probe curve's contact fit (under 50 microseconds per curve).

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "palp/core/contact_fit.hpp"
#include "palp/core/force_sensor.hpp"
#include "palp/core/indentation.hpp"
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

// One probe's force-indentation curve (40 readings, paper-level noise) fitted for its contact
// point and modulus (target: under 50 microseconds per curve).
void BM_ContactFit(benchmark::State& state) {
  IndentedSample sample;
  sample.tip_radius_m = 1.5e-3;
  sample.thickness_m = 15e-3;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.004, 0.004);
  std::vector<CurvePoint> curve;
  for (int i = 0; i < 40; ++i) {
    const double z = 9.3e-3 + 1.4e-3 * i / 39;
    curve.push_back({z, indentation_force_n(sample, 90e3, z - 10.0e-3) + noise(rng)});
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(curve.data());
    ContactFit fit = fit_contact(curve, sample);
    benchmark::DoNotOptimize(fit);
  }
}
BENCHMARK(BM_ContactFit);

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
