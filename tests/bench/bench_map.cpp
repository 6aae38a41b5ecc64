// Speed of the stiffness map: spline upsampling of a scan-sized grid (target under 0.7 ms, twice
// as fast as SciPy's RectBivariateSpline on this machine) and heatmap rendering with colorbar,
// iso-lines and peaks (target under 20 ms).

#include <benchmark/benchmark.h>

#include "palp/mapping/field/bicubic_spline.hpp"
#include "palp/mapping/field/heatmap.hpp"
#include "palp/mapping/field/peaks.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "synthetic_fields.hpp"

namespace {

using namespace palp::field;

// Fit and evaluate: 81 x 26 grid (1 mm) to 801 x 251 values (0.1 mm). The upsampler (per-axis
// weights and workspace) is built once, as for every map of one scan region.
void BM_SplineUpsample(benchmark::State& state) {
  const ScalarField grid = testing::make_field(testing::three_bumps());
  SplineUpsampler up(grid.geometry, 0.1);
  ScalarField out;
  up.upsample(grid, out);
  for (auto _ : state) {
    up.upsample(grid, out);
    benchmark::DoNotOptimize(out.values.data());
    benchmark::ClobberMemory();
  }
  state.counters["values"] = static_cast<double>(out.values.size());
}
BENCHMARK(BM_SplineUpsample)->Unit(benchmark::kMicrosecond);

// The same including the construction of the upsampler (weights, factorisation, workspace).
void BM_SplineUpsampleCold(benchmark::State& state) {
  const ScalarField grid = testing::make_field(testing::three_bumps());
  for (auto _ : state) {
    ScalarField out = upsample_bicubic(grid, 0.1);
    benchmark::DoNotOptimize(out.values.data());
  }
}
BENCHMARK(BM_SplineUpsampleCold)->Unit(benchmark::kMicrosecond);

StiffnessMap realistic_map() {
  const ScalarField raw = testing::make_field(testing::three_bumps());
  std::vector<GridRecord> records;
  for (int iy = 0; iy < raw.geometry.ny; ++iy) {
    for (int ix = 0; ix < raw.geometry.nx; ++ix)
      records.push_back({ix, iy, raw.at(ix, iy), ix == 30 && iy == 5});
  }
  return build_stiffness_map(StiffnessGrid::from_records(raw.geometry, records));
}

// Render (no PNG encoding): field through the colormap, axes, colorbar, iso-lines, 3 peaks.
void BM_RenderHeatmap(benchmark::State& state) {
  const StiffnessMap map = realistic_map();
  HeatmapOptions options = heatmap_options_for(map, HeatmapOptions{});
  options.title = map_title("paper phantom", "1", "2024-05-01");
  const HeatmapOverlay overlay = overlay_of(map);
  for (auto _ : state) {
    cv::Mat img = render_heatmap(map.field, overlay, options);
    benchmark::DoNotOptimize(img.data);
  }
  state.counters["peaks"] = static_cast<double>(map.peaks.size());
}
BENCHMARK(BM_RenderHeatmap)->Unit(benchmark::kMillisecond);

// For scale: the peak finder on the 801 x 251 map, and PNG encoding of the rendered image.
void BM_FindPeaks(benchmark::State& state) {
  const StiffnessMap map = realistic_map();
  for (auto _ : state) {
    auto peaks = find_peaks(map.field);
    benchmark::DoNotOptimize(peaks.data());
  }
}
BENCHMARK(BM_FindPeaks)->Unit(benchmark::kMillisecond);

void BM_EncodeHeatmapPng(benchmark::State& state) {
  const StiffnessMap map = realistic_map();
  const cv::Mat img = render_heatmap(map.field, overlay_of(map), heatmap_options_for(map, HeatmapOptions{}));
  std::vector<unsigned char> bytes;
  for (auto _ : state) {
    cv::imencode(".png", img, bytes);
    benchmark::DoNotOptimize(bytes.data());
  }
}
BENCHMARK(BM_EncodeHeatmapPng)->Unit(benchmark::kMillisecond);

}  // namespace
