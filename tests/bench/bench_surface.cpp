// Speed of the surface registration's fit: a thin-plate spline through a 10 x 5 lattice of
// contact heights (10 mm over 90 x 40 mm, with noise, so cross-validation smooths), evaluated
// on the 81 x 26 points of a 1 mm scan grid; and the split of one 80 mm row into segments.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/field/surface_fit.hpp"

namespace {

using namespace palp::mapping;

double curved_tilted(double x, double y) {
  const double dx = (x - 50.0) / 40.0;
  const double dy = (y - 20.0) / 20.0;
  return 24.0 + 0.035 * x - 0.026 * y - 0.8 * std::exp(-(dx * dx + dy * dy));
}

std::vector<SurfacePoint> lattice() {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<SurfacePoint> pts;
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 10; ++i) {
      const double x = 10.0 * i;
      const double y = 10.0 * j;
      pts.push_back({x, y, curved_tilted(x, y) + noise(rng)});
    }
  }
  return pts;
}

void BM_SurfaceFit(benchmark::State& state) {
  const std::vector<SurfacePoint> pts = lattice();
  double sum = 0.0;
  for (auto _ : state) {
    const FittedSurface s = FittedSurface::fit(pts);
    for (int iy = 0; iy < 26; ++iy) {
      for (int ix = 0; ix < 81; ++ix) sum += s.height_mm(5.0 + ix, 5.0 + iy);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["points"] = static_cast<double>(pts.size());
  state.counters["evaluations"] = 81.0 * 26.0;
}
BENCHMARK(BM_SurfaceFit)->Unit(benchmark::kMicrosecond);

void BM_SegmentRow(benchmark::State& state) {
  const FittedSurface s = FittedSurface::fit(lattice());
  std::size_t waypoints = 0;
  for (auto _ : state) {
    const auto w = segment_row(s, 5.0, 85.0, 20.0, 0.5);
    waypoints = w.size();
    benchmark::DoNotOptimize(w.data());
  }
  state.counters["waypoints"] = static_cast<double>(waypoints);
}
BENCHMARK(BM_SegmentRow)->Unit(benchmark::kMicrosecond);

}  // namespace
