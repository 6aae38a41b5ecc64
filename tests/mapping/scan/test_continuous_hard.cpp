// Continuous scans of samples that are hard to follow, generated from the paper phantom: soft,
// noisy with drift, tilted in both axes, a thin layer over its tray, balls deeper under the
// surface, and all of the soft, noisy, tilted and deep at once. With the default settings every
// ball comes out within 0.5 mm and there is no false peak. (Turned and curved samples:
// test_continuous_shapes.cpp.) And where a location error along the sliding axis would come
// from: the readings' placement on the stage's track at the time their force acted, measured by
// the lines that cross a ball in opposite directions.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "palp/mapping/compare/compare.hpp"
#include "palp/mapping/field/stiffness_map.hpp"
#include "palp/mapping/scan/maps/adaptive_map.hpp"
#include "palp/mapping/scan/maps/continuous_map.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using testing::read_fixture;
using testing::ScanHarness;

// The paper phantom's fixture as a continuous scan, every ball's top `ball_depth_mm` deep.
std::string paper_continuous(double ball_depth_mm = 0.5) {
  std::string text =
      edit(read_fixture("paper_phantom.toml"), "strategy = \"raster\"", "strategy = \"continuous\"");
  if (ball_depth_mm != 0.5) {
    const std::string depth = "depth_mm = " + std::to_string(ball_depth_mm);
    for (const char* d : {"diameter_mm = 6.34\ndepth_mm = 0.5", "diameter_mm = 9.51\ndepth_mm = 0.5",
                          "diameter_mm = 12.69\ndepth_mm = 0.5"}) {
      const std::string from = d;
      std::string to = from.substr(0, from.find('\n') + 1);
      to += depth;
      text = edit(text, from, to);
    }
  }
  return text;
}

std::string soft(const std::string& text) {
  return edit(text, "youngs_modulus_kpa = 90", "youngs_modulus_kpa = 30");
}
std::string noisy(const std::string& text) {
  return edit(text, "[simulator.noise]\nload_cell_g = 10",
              "[simulator.noise]\nload_cell_g = 15\ndrift_g = 4");
}
std::string tilted(const std::string& text) {
  return edit(text, "poisson_ratio = 0.5\n", "poisson_ratio = 0.5\ntilt_x_deg = 3\ntilt_y_deg = 3\n");
}
// A 7.5 mm layer (its top where the 15 mm block's was) with balls that fit in it.
std::string thin(std::string text) {
  text = edit(text, "origin_mm = [0, 0, 0]", "origin_mm = [0, 0, 7.5]");
  text = edit(text, "thickness_mm = 15 ", "thickness_mm = 7.5 ");
  text = edit(text, "thickness_mm  = 15", "thickness_mm  = 7.5");  // [sample]
  text = edit(text, "diameter_mm = 9.51", "diameter_mm = 6.34");
  return edit(text, "diameter_mm = 12.69", "diameter_mm = 5");
}

struct HardCase {
  const char* name;
  std::string (*config)();
};

// The ball errors of one continuous scan with its rig time.
struct Found {
  compare::PeakScore score;
  double rig_s = 0.0;
};

Found scan_and_score(const std::string& text) {
  ScanHarness h(text);
  const ScanResult r = h.run();
  EXPECT_EQ(r.end, ScanEnd::kComplete) << r.failure;
  const field::FieldGeometry grid = region_geometry(h.config().region);
  const ContinuousBins bins = bin_stored(h.config(), load_continuous(h.repo(), h.scan_id()));
  const field::StiffnessMap map =
      field::build_stiffness_map(field::StiffnessGrid::from_records(grid, bins.stiffness.records()));
  return {compare::score_peaks(map.peaks, h.world().inclusion_stage_xy_mm(),
                               {.found_within_mm = 0.5, .false_beyond_mm = 3.0}),
          r.physical_duration_s};
}

class ContinuousHardSample : public ::testing::TestWithParam<HardCase> {};

// Over the 10 seeds of the simulator (noise, drift, texture), every ball of every seed within
// 0.5 mm and no false peak. Measured, the largest error over the seeds and the rig times:
//   soft 0.24 mm, 139-151 s (its registration's strokes slowed to 0.03 mm contacts);
//   noisy with drift 0.12 mm, 117-119 s; tilted 0.22 mm, 118-126 s; thin layer 0.10 mm,
//   116-117 s; balls 1 mm deep 0.24 mm, 116-117 s; all at once, sliding at 19 mm/s: 0.49 mm,
//   206-246 s.
// All at once at the default 38 mm/s (one reading a 0.5 mm bin) finds every ball of 9 seeds in
// 10, but 4 of them with one beyond 0.5 mm (up to 0.66): on 30 kPa with 1.5 times the paper's
// noise a line's bump over a ball 1 mm deep is a few readings of about its noise, and sliding at
// half the speed gives each bin two. Before the registration's contact target and the
// refusals that count a curve's readings (contact_fit.hpp), the same sample lost 18 of its 39
// registration contacts as too noisy, fell back to the full lattice, and found every ball
// within 0.5 mm in 2 seeds of 10.
TEST_P(ContinuousHardSample, FindsEveryBallWithinHalfAMillimetreAndNoFalsePeak) {
  const HardCase c = GetParam();
  double worst_mm = 0.0;
  for (const int seed : testing::kSeeds) {
    const Found f = scan_and_score(testing::with_seed(c.config(), seed));
    std::printf("%s, seed %2d: %d of %d balls, max error %.2f mm, %d false peaks, %.1f s\n", c.name, seed,
                f.score.found, f.score.balls, f.score.max_error_mm, f.score.false_peaks, f.rig_s);
    EXPECT_EQ(f.score.found, 3) << "seed " << seed;
    EXPECT_EQ(f.score.missed, 0) << "seed " << seed;
    EXPECT_EQ(f.score.false_peaks, 0) << "seed " << seed;
    EXPECT_LE(f.score.max_error_mm, 0.5) << "seed " << seed;
    worst_mm = std::max(worst_mm, f.score.max_error_mm);
  }
  std::printf("%s: the largest ball error over the seeds %.2f mm\n", c.name, worst_mm);
}

std::string slower(const std::string& text) { return text + "\n[continuous]\nspeed_mm_per_s = 19\n"; }

INSTANTIATE_TEST_SUITE_P(
    Samples, ContinuousHardSample,
    ::testing::Values(HardCase{"soft", [] { return soft(paper_continuous()); }},
                      HardCase{"noisy", [] { return noisy(paper_continuous()); }},
                      HardCase{"tilted", [] { return tilted(paper_continuous()); }},
                      HardCase{"thin", [] { return thin(paper_continuous()); }},
                      HardCase{"deep", [] { return paper_continuous(1.0); }},
                      HardCase{"all", [] { return slower(noisy(tilted(soft(paper_continuous(1.0))))); }}),
    [](const auto& info) { return std::string(info.param.name); });

// Where each line's force peaks as it crosses a ball's centre (a parabola through the readings
// within 1.5 mm of its largest), averaged over the lines within 2 mm of the ball that slid in +y
// and in -y: readings placed on the track late or early by dt put the two dt x speed apart.
struct CrossingPeaks {
  double plus_y_mm = 0.0;
  double minus_y_mm = 0.0;
  [[nodiscard]] double apart_mm() const { return plus_y_mm - minus_y_mm; }
};

double parabola_peak_mm(const std::vector<storage::ReadingRecord>& line) {
  std::size_t top = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i].normal_force_n > line[top].normal_force_n) top = i;
  }
  const double y0 = line[top].stage_y_mm;
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const auto& r : line) {
    const double u = r.stage_y_mm - y0;
    if (std::abs(u) > 1.5) continue;
    const Eigen::Vector3d b(1.0, u, u * u);
    normal += b * b.transpose();
    rhs += b * r.normal_force_n;
  }
  const Eigen::Vector3d c = normal.ldlt().solve(rhs);
  return y0 - c(1) / (2.0 * c(2));
}

std::vector<CrossingPeaks> crossing_peaks(const std::string& text) {
  ScanHarness h(text);
  const ScanResult r = h.run();
  EXPECT_EQ(r.end, ScanEnd::kComplete) << r.failure;
  const StoredContinuous stored = load_continuous(h.repo(), h.scan_id());
  EXPECT_EQ(stored.axis, field::RowAxis::kY);
  std::map<int, std::vector<storage::ReadingRecord>> lines;
  for (const auto& reading : stored.readings) {
    if (reading.flags == 0) lines[reading.line_index].push_back(reading);
  }
  std::vector<CrossingPeaks> out;
  for (const Eigen::Vector2d& ball : h.world().inclusion_stage_xy_mm()) {
    std::vector<double> plus, minus;
    for (const auto& [index, line] : lines) {
      if (line.size() < 10 || std::abs(line.front().stage_x_mm - ball.x()) > 2.01) continue;
      (line.back().stage_y_mm > line.front().stage_y_mm ? plus : minus).push_back(parabola_peak_mm(line));
    }
    EXPECT_FALSE(plus.empty());
    EXPECT_FALSE(minus.empty());
    CrossingPeaks p;
    for (const double y : plus) p.plus_y_mm += y / static_cast<double>(plus.size());
    for (const double y : minus) p.minus_y_mm += y / static_cast<double>(minus.size());
    out.push_back(p);
  }
  return out;
}

// A quiet tilted phantom (1 g of noise, no drift, so that one line's peak is sharp): the lines
// that cross a ball in +y and in -y put its peak within 0.1 mm of each other (measured 0.045 to
// 0.089 mm, the same on a level one), a placement good to about 1 ms at 38 mm/s. The location
// errors of the hard samples above are their noise's, not a placement's. Told that the load
// cells have no latency (the board's is 20 ms), the host places each reading where the stage
// was when it arrived, and the two directions fall 2 x 20 ms x 38 mm/s = 1.5 mm apart: the
// placement by the time the force acted is what this holds.
TEST(ContinuousPlacement, LinesCrossingABallEitherWayPutItsPeakInOnePlace) {
  const std::string quiet = edit(tilted(paper_continuous()), "[simulator.noise]\nload_cell_g = 10",
                                 "[simulator.noise]\nload_cell_g = 1\ndrift_g = 0");
  for (const CrossingPeaks& p : crossing_peaks(quiet)) {
    std::printf("+y lines %.3f mm, -y lines %.3f mm: %+.3f mm apart\n", p.plus_y_mm, p.minus_y_mm,
                p.apart_mm());
    EXPECT_LT(std::abs(p.apart_mm()), 0.1);
  }
  for (const CrossingPeaks& p : crossing_peaks(quiet + "\n[loadcells]\nlatency_ms = 0\n")) {
    std::printf("latency not modelled: %+.3f mm apart\n", p.apart_mm());
    EXPECT_GT(p.apart_mm(), 1.0);
    EXPECT_LT(p.apart_mm(), 2.0);
  }
}

}  // namespace
}  // namespace palp::scan
