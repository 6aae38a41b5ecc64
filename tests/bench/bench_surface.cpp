// Speed of the surface registration's fit: a thin-plate spline through a 10 x 5 lattice of
// contact heights (10 mm over 90 x 40 mm, with noise, so cross-validation smooths), evaluated
// on the 81 x 26 points of a 1 mm scan grid; the fit of large lattices (the paper's phantom at
// 1 mm, 2,106 points, up to 10,000), whose time and memory must grow linearly; and the split
// of one 80 mm row into segments; and the surface through a raster scan's fitted contacts
// (contact_surface.hpp) for the paper phantom's 2,106 points.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "palp/mapping/field/contact_surface.hpp"
#include "palp/mapping/field/row_segments.hpp"
#include "palp/mapping/field/surface_fit.hpp"

namespace {

using namespace palp::field;

double curved_tilted(double x, double y) {
  const double dx = (x - 50.0) / 40.0;
  const double dy = (y - 20.0) / 20.0;
  return 24.0 + 0.035 * x - 0.026 * y - 0.8 * std::exp(-(dx * dx + dy * dy));
}

// nx x ny points over 90 x 40 mm.
std::vector<SurfacePoint> lattice(int nx = 10, int ny = 5) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<SurfacePoint> pts;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double x = 90.0 * i / (nx - 1);
      const double y = 40.0 * j / (ny - 1);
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

// The fit alone, and 100 heights, of an nx x ny lattice.
void BM_SurfaceFitLattice(benchmark::State& state) {
  const std::vector<SurfacePoint> pts =
      lattice(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  double sum = 0.0;
  for (auto _ : state) {
    const FittedSurface s = FittedSurface::fit(pts);
    for (int k = 0; k < 100; ++k) sum += s.height_mm(0.9 * k, 0.4 * k);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["points"] = static_cast<double>(pts.size());
}
BENCHMARK(BM_SurfaceFitLattice)
    ->Args({81, 26})
    ->Args({50, 50})
    ->Args({100, 100})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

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

// The polynomial surface a completed raster reads its points at: 81 x 26 contacts 1 mm apart
// with 0.025 mm of scatter and a few far off (every degree from 4 down is fitted and clipped).
void BM_ContactSurface(benchmark::State& state) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.025);
  std::vector<SurfacePoint> pts;
  for (int j = 0; j < 26; ++j)
    for (int i = 0; i < 81; ++i)
      pts.push_back({10.0 + i, 10.0 + j, 12.0 + 0.01 * i + noise(rng) + ((i * 7 + j) % 97 == 0 ? 0.2 : 0.0)});
  for (auto _ : state) {
    ContactSurface s = ContactSurface::fit(pts);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_ContactSurface)->Unit(benchmark::kMillisecond);

}  // namespace
