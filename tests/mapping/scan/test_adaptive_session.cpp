// Adaptive scans through the ordinary session on the simulator: storage (strategy, probe order,
// one sample per point), interrupt and resume (the replayed strategy continues exactly where the
// live one stopped), and the maps of the stored scan (posterior mean with peaks, posterior std
// with the probed points marked).

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/scan/maps/adaptive_map.hpp"
#include "palp/mapping/scan/plan/adaptive_sequence.hpp"
#include "test_adaptive_session_support.hpp"

namespace palp::scan {
namespace {

using adaptive_testing::read_fixture;
using adaptive_testing::SimulatedScan;

void expect_one_sample_per_point_in_order(const std::vector<storage::SampleRecord>& samples) {
  std::set<field::GridIndex> points;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(samples[i].probe_order, static_cast<std::int64_t>(i));
    EXPECT_EQ(samples[i].strategy, "adaptive");
    points.insert({samples[i].ix, samples[i].iy});
  }
  EXPECT_EQ(points.size(), samples.size());
}

std::vector<adaptive::ProbeRecord> probes_of(const std::vector<storage::SampleRecord>& samples) {
  std::vector<adaptive::ProbeRecord> out;
  out.reserve(samples.size());
  for (const auto& s : samples) out.push_back({s.ix, s.iy, s.stiffness_n_per_mm});
  return out;
}

TEST(AdaptiveSession, StoresTheBudgetWithStrategyAndProbeOrder) {
  SimulatedScan scan(read_fixture("adaptive_small_phantom.toml"));
  ASSERT_EQ(scan.sequence().planned_points(), 403 / 4);
  const ScanResult r = scan.run();
  EXPECT_EQ(r.end, ScanEnd::kComplete);
  EXPECT_EQ(r.total_samples, 100);
  EXPECT_GT(r.physical_duration_s, 0.0);
  const auto samples = scan.repo().list_samples(scan.scan_id());
  ASSERT_EQ(samples.size(), 100u);
  expect_one_sample_per_point_in_order(samples);
  EXPECT_EQ(scan.repo().get_scan(scan.scan_id())->status, storage::ScanStatus::kComplete);
  // The stored order is the strategy's own.
  const std::vector<field::GridIndex>& order = scan.sequence().planner().order();
  for (std::size_t i = 0; i < samples.size(); ++i)
    EXPECT_EQ((field::GridIndex{samples[i].ix, samples[i].iy}), order[i]);
}

TEST(AdaptiveSession, ResumeContinuesWhereTheInterruptedStrategyStopped) {
  SimulatedScan scan(read_fixture("adaptive_small_phantom.toml"));
  const int seeds = scan.sequence().planner().seed_count();
  const int stop_at = seeds + 17;  // inside the model-driven part, after a refit
  const ScanResult first = scan.run(stop_at);
  AdaptiveSequence* live = &scan.sequence();
  ASSERT_EQ(first.end, ScanEnd::kInterrupted);
  ASSERT_EQ(first.total_samples, stop_at);
  EXPECT_EQ(scan.repo().get_scan(scan.scan_id())->status, storage::ScanStatus::kInterrupted);
  const field::GridIndex live_next = *live->next();

  // A new process: fresh simulator, fresh strategy fed from the database by the session.
  scan.open();
  const auto resumed = make_adaptive_sequence(scan.config());
  const auto stored = scan.repo().list_samples(scan.scan_id());
  for (const auto& s : stored) resumed->observe({s.ix, s.iy}, s.stiffness_n_per_mm);
  EXPECT_EQ(*resumed->next(), live_next);
  EXPECT_LT((resumed->planner().posterior_mean_n_per_mm() - live->planner().posterior_mean_n_per_mm())
                .cwiseAbs()
                .maxCoeff(),
            1e-9);

  const ScanResult second = scan.run();  // the session replays the stored samples itself
  EXPECT_EQ(second.end, ScanEnd::kComplete);
  EXPECT_EQ(second.probed_this_run, 100 - stop_at);
  const auto samples = scan.repo().list_samples(scan.scan_id());
  ASSERT_EQ(samples.size(), 100u);
  expect_one_sample_per_point_in_order(samples);
  EXPECT_EQ((field::GridIndex{samples[static_cast<std::size_t>(stop_at)].ix,
                              samples[static_cast<std::size_t>(stop_at)].iy}),
            live_next);
}

// With probe.method = "threshold", whose numbers stay as probed: a curve scan's are read again at
// the surface through its contacts as it completes (stiffness_surface.hpp), and its map is the
// posterior of those, no longer the live planner's.
TEST(AdaptiveSession, MapsOfTheStoredScanAreThePosterior) {
  SimulatedScan scan(testing::edit(read_fixture("adaptive_small_phantom.toml"), "[probe]\n",
                                   "[probe]\nmethod = \"threshold\"\n"));
  ASSERT_EQ(scan.run().end, ScanEnd::kComplete);
  const auto balls = scan.world().inclusion_stage_xy_mm();
  const auto samples = scan.repo().list_samples(scan.scan_id());

  const ScanMaps maps = build_scan_maps(scan.config(), map_input(scan.config(), samples));
  ASSERT_TRUE(maps.posterior.has_value());
  // The replayed posterior equals the live strategy's.
  const adaptive::AdaptivePosterior live = adaptive::posterior_of(
      scan.sequence().planner(), region_geometry(scan.config().region), probes_of(samples));
  for (std::size_t i = 0; i < live.mean_n_per_mm.values.size(); ++i) {
    ASSERT_NEAR(maps.posterior->mean_n_per_mm.values[i], live.mean_n_per_mm.values[i], 1e-9);
    ASSERT_NEAR(maps.posterior->std_n_per_mm.values[i], live.std_n_per_mm.values[i], 1e-9);
  }
  // Model output everywhere: nothing masked, on the scan's own grid.
  EXPECT_EQ(maps.stiffness.grid.masked_count(), 0);
  EXPECT_EQ(maps.stiffness.grid.geometry().nx, 31);
  EXPECT_EQ(maps.stiffness.grid.geometry().ny, 13);
  EXPECT_DOUBLE_EQ(maps.stiffness.grid.geometry().x0_mm, 60.0);
  // Both balls found within 1 mm, no other peak.
  ASSERT_EQ(maps.stiffness.peaks.size(), balls.size());
  for (const auto& b : balls) {
    double best = 1e9;
    for (const auto& p : maps.stiffness.peaks)
      best = std::min(best, std::hypot(p.x_mm - b.x(), p.y_mm - b.y()));
    EXPECT_LT(best, 1.0) << "ball at " << b.transpose();
  }
  // The std is small where probed and larger in the gaps between probes.
  const field::ScalarField& sd = maps.posterior->std_n_per_mm;
  std::set<field::GridIndex> probed;
  for (const auto& s : samples) probed.insert({s.ix, s.iy});
  double probed_max = 0.0, unprobed_max = 0.0;
  for (int iy = 0; iy < sd.geometry.ny; ++iy) {
    for (int ix = 0; ix < sd.geometry.nx; ++ix) {
      EXPECT_GE(sd.at(ix, iy), 0.0);
      (probed.count({ix, iy}) ? probed_max : unprobed_max) =
          std::max(probed.count({ix, iy}) ? probed_max : unprobed_max, sd.at(ix, iy));
    }
  }
  EXPECT_LT(probed_max, unprobed_max);
}

TEST(AdaptiveSession, StdImageMarksTheProbedPoints) {
  SimulatedScan scan(read_fixture("adaptive_small_phantom.toml"));
  ASSERT_EQ(scan.run().end, ScanEnd::kComplete);
  const auto samples = scan.repo().list_samples(scan.scan_id());
  const adaptive::AdaptivePosterior posterior = adaptive::posterior_of(
      scan.sequence().planner(), region_geometry(scan.config().region), probes_of(samples));
  field::HeatmapOptions options;
  options.title = "Posterior std: test";
  const cv::Mat img = adaptive::render_posterior_std(posterior, 0.1, options);
  const field::ScalarField up = adaptive::posterior_std_field(posterior, 0.1);
  const field::HeatmapLayout layout = field::heatmap_layout(up.geometry, options);
  ASSERT_EQ(img.size(), layout.image);
  // A probed point's pixel is the marker's white; the std colormap (viridis) never is.
  const field::FieldGeometry& g = posterior.std_n_per_mm.geometry;
  const double y_top_mm = up.geometry.y0_mm + layout.map.height / layout.px_per_mm_y;
  auto pixel = [&](int ix, int iy) {
    const int px = static_cast<int>(layout.map.x + (g.x_mm(ix) - g.x0_mm) * layout.px_per_mm_x);
    const int py = static_cast<int>(layout.map.y + (y_top_mm - g.y_mm(iy)) * layout.px_per_mm_y);
    return img.at<cv::Vec3b>(py, px);
  };
  std::set<field::GridIndex> probed;
  for (const auto& s : samples) probed.insert({s.ix, s.iy});
  int white_probed = 0, white_unprobed = 0, unprobed = 0;
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      const cv::Vec3b c = pixel(ix, iy);
      const bool white = c[0] > 240 && c[1] > 240 && c[2] > 240;
      if (probed.count({ix, iy})) {
        white_probed += white;
      } else {
        ++unprobed;
        white_unprobed += white;
      }
    }
  }
  EXPECT_EQ(white_probed, static_cast<int>(probed.size()));
  EXPECT_EQ(white_unprobed, 0) << "of " << unprobed;
}

}  // namespace
}  // namespace palp::scan
