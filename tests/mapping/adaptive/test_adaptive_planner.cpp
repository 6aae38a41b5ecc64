// The adaptive planner on seeded synthetic phantoms: with at most 25% of the raster's probes,
// the posterior mean's peaks find every bump within 1 mm and no false peak.

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "palp/mapping/adaptive/adaptive_planner.hpp"
#include "palp/mapping/field/peaks.hpp"
#include "palp/mapping/field/scalar_field.hpp"

namespace palp::adaptive {
namespace {

struct Bump {
  double x_mm;
  double y_mm;
  double diameter_mm;
  double height_n_per_mm;
  bool gaussian;  // else a paraboloid dome of the given diameter
};

struct Phantom {
  double background_n_per_mm = 0.25;
  double noise_n_per_mm = 0.02;  // about 1 g of tip-force noise at 0.5 mm depth
  std::vector<Bump> bumps;

  [[nodiscard]] double stiffness(double x_mm, double y_mm) const {
    double k = background_n_per_mm;
    for (const Bump& b : bumps) {
      const double rho2 = (x_mm - b.x_mm) * (x_mm - b.x_mm) + (y_mm - b.y_mm) * (y_mm - b.y_mm);
      const double r = b.diameter_mm / 2.0;
      if (b.gaussian) {
        const double s = b.diameter_mm / 4.0;  // the diameter spans +-2 sigma
        k += b.height_n_per_mm * std::exp(-rho2 / (2.0 * s * s));
      } else if (rho2 < r * r) {
        k += b.height_n_per_mm * (1.0 - rho2 / (r * r));
      }
    }
    return k;
  }
};

// Two to four bumps of 5-13 mm, apart from each other and inside the 80 x 25 mm region.
Phantom random_phantom(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> count(2, 4);
  std::uniform_real_distribution<double> diameter(5.0, 13.0);
  std::uniform_real_distribution<double> height(0.3, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Phantom p;
  const int n = count(rng);
  for (int attempt = 0; static_cast<int>(p.bumps.size()) < n && attempt < 1000; ++attempt) {
    Bump b;
    b.diameter_mm = diameter(rng);
    const double r = b.diameter_mm / 2.0;
    b.x_mm = r + 1.0 + unit(rng) * (80.0 - 2.0 * (r + 1.0));
    b.y_mm = r + 1.0 + unit(rng) * (25.0 - 2.0 * (r + 1.0));
    b.height_n_per_mm = height(rng);
    b.gaussian = unit(rng) < 0.5;
    const bool apart = std::all_of(p.bumps.begin(), p.bumps.end(), [&](const Bump& o) {
      return std::hypot(o.x_mm - b.x_mm, o.y_mm - b.y_mm) > (o.diameter_mm + b.diameter_mm) / 2.0 + 4.0;
    });
    if (apart) {
      p.bumps.push_back(b);
    }
  }
  return p;
}

// The paper's strip: balls of 6.34, 9.51 and 12.69 mm, equal heights.
Phantom paper_like_phantom() {
  Phantom p;
  p.bumps = {{14.0, 12.5, 6.34, 0.8, true}, {38.0, 12.0, 9.51, 0.8, true}, {64.0, 13.0, 12.69, 0.8, true}};
  return p;
}

struct FoundPeak {
  double x_mm;
  double y_mm;
};

// Local maxima of an nx x ny map over a 5 x 5 neighbourhood, above median + 10% of the range
// and at least 25% above the median (inclusions are several times stiffer than the background;
// the map's peak finder uses the same relative floor),
// located below the grid spacing by a parabola through the neighbours along each axis.
std::vector<FoundPeak> local_peaks(const Eigen::MatrixXd& map, double step_mm) {
  std::vector<double> v(map.data(), map.data() + map.size());
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  const double median = v[v.size() / 2];
  const double threshold = median + std::max(0.1 * (map.maxCoeff() - median), 0.25 * std::abs(median));
  std::vector<FoundPeak> peaks;
  const auto parabola = [](double l, double c, double r) {
    const double den = l - 2.0 * c + r;
    return den < 0.0 ? 0.5 * (l - r) / den : 0.0;
  };
  for (Eigen::Index ix = 0; ix < map.rows(); ++ix) {
    for (Eigen::Index iy = 0; iy < map.cols(); ++iy) {
      const double c = map(ix, iy);
      if (c <= threshold) continue;
      bool is_max = true;
      for (Eigen::Index dx = -2; dx <= 2 && is_max; ++dx) {
        for (Eigen::Index dy = -2; dy <= 2; ++dy) {
          const Eigen::Index jx = ix + dx;
          const Eigen::Index jy = iy + dy;
          if ((dx == 0 && dy == 0) || jx < 0 || jy < 0 || jx >= map.rows() || jy >= map.cols()) continue;
          // Strictly higher than earlier neighbours, not lower than later ones: one max per plateau.
          const bool earlier = dx < 0 || (dx == 0 && dy < 0);
          if (map(jx, jy) > c || (earlier && map(jx, jy) == c)) {
            is_max = false;
            break;
          }
        }
      }
      if (!is_max) continue;
      double fx = 0.0;
      double fy = 0.0;
      if (ix > 0 && ix + 1 < map.rows()) fx = parabola(map(ix - 1, iy), c, map(ix + 1, iy));
      if (iy > 0 && iy + 1 < map.cols()) fy = parabola(map(ix, iy - 1), c, map(ix, iy + 1));
      peaks.push_back({(static_cast<double>(ix) + fx) * step_mm, (static_cast<double>(iy) + fy) * step_mm});
    }
  }
  return peaks;
}

// The map's own peak finder (peaks.hpp) on the posterior mean.
std::vector<FoundPeak> map_peaks(const Eigen::MatrixXd& map, double step_mm) {
  field::FieldGeometry geometry;
  geometry.nx = static_cast<int>(map.rows());
  geometry.ny = static_cast<int>(map.cols());
  geometry.step_mm = step_mm;
  field::ScalarField field(geometry);
  for (int iy = 0; iy < geometry.ny; ++iy) {
    for (int ix = 0; ix < geometry.nx; ++ix) {
      field.at(ix, iy) = map(ix, iy);
    }
  }
  std::vector<FoundPeak> out;
  for (const field::Peak& p : field::find_peaks(field)) {
    out.push_back({p.x_mm, p.y_mm});
  }
  return out;
}

struct Score {
  double max_error_mm = 0.0;
  int missed = 0;
  int false_peaks = 0;
};

Score score(const std::vector<Bump>& bumps, const std::vector<FoundPeak>& peaks) {
  Score r;
  std::vector<bool> used(peaks.size(), false);
  for (const Bump& b : bumps) {
    double best = 1e9;
    std::size_t best_k = peaks.size();
    for (std::size_t k = 0; k < peaks.size(); ++k) {
      const double e = std::hypot(peaks[k].x_mm - b.x_mm, peaks[k].y_mm - b.y_mm);
      if (!used[k] && e < best) {
        best = e;
        best_k = k;
      }
    }
    if (best_k == peaks.size() || best > 3.0) {
      ++r.missed;
      continue;
    }
    used[best_k] = true;
    r.max_error_mm = std::max(r.max_error_mm, best);
  }
  r.false_peaks = static_cast<int>(std::count(used.begin(), used.end(), false));
  return r;
}

struct RunResult {
  int probes = 0;
  int budget = 0;
  double max_error_mm = 0.0;
  int missed = 0;
  int false_peaks = 0;
  Score map_finder;  // the same with peaks.hpp
};

RunResult run_adaptive(const Phantom& phantom, unsigned noise_seed, AdaptivePlannerOptions options = {}) {
  const CandidateGrid grid{81, 26, 1.0};
  AdaptivePlanner planner(grid, options);
  std::mt19937 rng(noise_seed);
  std::normal_distribution<double> noise(0.0, phantom.noise_n_per_mm);
  RunResult r;
  for (int guard = 0; guard < grid.size(); ++guard) {
    const std::optional<field::GridIndex> next = planner.next();
    if (!next) break;
    EXPECT_FALSE(planner.probed(*next));
    planner.observe(*next, phantom.stiffness(next->ix * grid.step_mm, next->iy * grid.step_mm) + noise(rng));
  }
  r.probes = planner.probes();
  r.budget = planner.budget();
  const Eigen::MatrixXd mean = planner.posterior_mean_n_per_mm();
  const Score local = score(phantom.bumps, local_peaks(mean, grid.step_mm));
  r.max_error_mm = local.max_error_mm;
  r.missed = local.missed;
  r.false_peaks = local.false_peaks;
  r.map_finder = score(phantom.bumps, map_peaks(mean, grid.step_mm));
  return r;
}

void expect_found(const Phantom& phantom, const RunResult& r) {
  EXPECT_LE(r.probes, r.budget);
  EXPECT_LE(r.probes, 81 * 26 / 4);
  EXPECT_EQ(r.missed, 0);
  EXPECT_LE(r.max_error_mm, 1.0);
  EXPECT_EQ(r.false_peaks, 0);
  EXPECT_EQ(r.map_finder.missed, 0);
  EXPECT_LE(r.map_finder.max_error_mm, 1.0);
  EXPECT_EQ(r.map_finder.false_peaks, 0);
  std::printf(
      "  %zu bumps: %d probes, max error %.2f mm, %d missed, %d false; peaks.hpp: %.2f mm, %d missed, %d "
      "false\n",
      phantom.bumps.size(), r.probes, r.max_error_mm, r.missed, r.false_peaks, r.map_finder.max_error_mm,
      r.map_finder.missed, r.map_finder.false_peaks);
}

TEST(AdaptivePlanner, FindsThePaperLikeInclusionsWithAQuarterOfTheProbes) {
  const Phantom phantom = paper_like_phantom();
  expect_found(phantom, run_adaptive(phantom, 1));
}

class AdaptivePlannerRandomPhantom : public ::testing::TestWithParam<unsigned> {};

TEST_P(AdaptivePlannerRandomPhantom, FindsEveryBumpWithinOneMillimetreAndNoFalsePeak) {
  const Phantom phantom = random_phantom(GetParam());
  ASSERT_GE(phantom.bumps.size(), 2u);
  expect_found(phantom, run_adaptive(phantom, GetParam() + 100));
}

INSTANTIATE_TEST_SUITE_P(Seeded, AdaptivePlannerRandomPhantom, ::testing::Values(1u, 2u, 3u, 4u, 5u, 6u));

TEST(AdaptivePlanner, UniformPhantomGivesNoPeak) {
  const Phantom phantom;  // background and noise only
  const RunResult r = run_adaptive(phantom, 7);
  EXPECT_EQ(r.false_peaks, 0);
  EXPECT_EQ(r.map_finder.false_peaks, 0);
  EXPECT_LE(r.probes, r.budget);
}

TEST(AdaptivePlanner, TooFewProbesMissTheAccuracy) {
  // The acceptance above is not automatic: the seed lattice alone does not locate the bumps.
  const Phantom phantom = paper_like_phantom();
  AdaptivePlannerOptions options;
  options.budget_fraction = 0.05;  // fewer than the seeds
  const RunResult r = run_adaptive(phantom, 1, options);
  EXPECT_TRUE(r.missed > 0 || r.max_error_mm > 1.0 || r.false_peaks > 0);
}

}  // namespace
}  // namespace palp::adaptive
