#include "palp/mapping/field/peaks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

#include "palp/mapping/field/median.hpp"
#include "palp/mapping/field/opencv.hpp"

#include "palp/core/config_error.hpp"

namespace palp::field {

namespace {

constexpr double kMadToSigma = 1.4826;  // MAD of a normal distribution is 0.6745 sigma

void check_map(const ScalarField& map) {
  map.geometry.validate();
  if (map.values.size() != map.geometry.size())
    throw std::invalid_argument("peak finder: map values do not match its geometry");
  for (const double v : map.values) {
    if (!std::isfinite(v)) throw std::invalid_argument("peak finder: map has a non-finite value");
  }
}

// Union-find over sample indices; each root remembers its component's highest sample.
class Components {
 public:
  explicit Components(std::size_t n) : parent_(n, -1), peak_(n, -1) {}
  [[nodiscard]] bool added(int i) const { return parent_[static_cast<std::size_t>(i)] >= 0; }
  void add(int i) {
    parent_[static_cast<std::size_t>(i)] = i;
    peak_[static_cast<std::size_t>(i)] = i;
  }
  int root(int i) {
    while (parent_[static_cast<std::size_t>(i)] != i) {
      auto& p = parent_[static_cast<std::size_t>(i)];
      p = parent_[static_cast<std::size_t>(p)];  // path halving
      i = p;
    }
    return i;
  }
  [[nodiscard]] int peak(int root) const { return peak_[static_cast<std::size_t>(root)]; }
  void attach(int child_root, int parent_root) {
    parent_[static_cast<std::size_t>(child_root)] = parent_root;
  }

 private:
  std::vector<int> parent_;
  std::vector<int> peak_;
};

// The 8-connected region around `start` with values >= level (sample indices into region).
void collect_region(const ScalarField& map, int start, double level, std::vector<int>& region,
                    std::vector<char>& seen) {
  const FieldGeometry& g = map.geometry;
  region.clear();
  region.push_back(start);
  seen[static_cast<std::size_t>(start)] = 1;
  for (std::size_t next = 0; next < region.size(); ++next) {
    const int i = region[next];
    const int ix = i % g.nx;
    const int iy = i / g.nx;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int jx = ix + dx;
        const int jy = iy + dy;
        if ((dx == 0 && dy == 0) || !g.contains(jx, jy)) continue;
        const auto j = map.index(jx, jy);
        if (seen[j] || map.values[j] < level) continue;
        seen[j] = 1;
        region.push_back(static_cast<int>(j));
      }
    }
  }
  for (const int i : region) seen[static_cast<std::size_t>(i)] = 0;  // ready for the next region
}

// Sub-sample location of a peak: the centroid of its region (the connected region above half
// prominence that also gives its size). Every sample of the region counts alike, so the location
// depends on the region's outline only, not on the shape of its top: a plateau (a thin layer over
// a large inclusion saturates the contact stiffness) or a top sloping across it moves a maximum or
// a fitted quadratic's vertex by millimetres but leaves the outline where it was, and the outline
// at half height sits on the steep flanks, where noise moves it least.
struct Location {
  double x_mm = 0.0, y_mm = 0.0;
};

Location region_centroid(const ScalarField& map, const std::vector<int>& region) {
  const FieldGeometry& g = map.geometry;
  double sx = 0.0, sy = 0.0;
  for (const int i : region) {
    const int column = i % g.nx;
    const int row = i / g.nx;
    sx += column;
    sy += row;
  }
  const double n = static_cast<double>(region.size());
  return {g.x0_mm + sx / n * g.step_mm, g.y0_mm + sy / n * g.step_mm};
}

}  // namespace

void PeakOptions::validate() const {
  auto check = [](double v, const char* key) {
    if (!std::isfinite(v) || v < 0.0)
      throw core::ConfigError(key, "must be finite and >= 0, got " + std::to_string(v));
  };
  check(smoothing_mm, "smoothing_mm");
  check(background_k_mad, "background_k_mad");
  check(min_prominence_k_mad, "min_prominence_k_mad");
  check(min_prominence_fraction, "min_prominence_fraction");
  check(min_prominence_n_per_mm, "min_prominence_n_per_mm");
  if (max_peaks < 0) throw core::ConfigError("max_peaks", "must be >= 0, got " + std::to_string(max_peaks));
}

Background estimate_background(const ScalarField& map, double k_mad) {
  check_map(map);
  Background bg;
  bg.median_n_per_mm = median(map.values);
  std::vector<double> deviation(map.values.size());
  std::transform(map.values.begin(), map.values.end(), deviation.begin(),
                 [&](double v) { return std::abs(v - bg.median_n_per_mm); });
  bg.sigma_mad_n_per_mm = kMadToSigma * median(std::move(deviation));
  bg.threshold_n_per_mm = bg.median_n_per_mm + k_mad * bg.sigma_mad_n_per_mm;
  return bg;
}

ScalarField smoothed(const ScalarField& map, double sigma_mm) {
  ScalarField out = map;
  if (sigma_mm <= 0.0) return out;
  const FieldGeometry& g = map.geometry;
  const double sigma_px = sigma_mm / g.step_mm;
  const cv::Mat src(g.ny, g.nx, CV_64F, const_cast<double*>(map.values.data()));
  cv::Mat dst(g.ny, g.nx, CV_64F, out.values.data());
  cv::GaussianBlur(src, dst, cv::Size(0, 0), sigma_px, sigma_px, cv::BORDER_REPLICATE);
  return out;
}

std::vector<Peak> find_peaks(const ScalarField& measured, const PeakOptions& options) {
  options.validate();
  check_map(measured);
  const ScalarField map = smoothed(measured, options.smoothing_mm);
  const Background bg = estimate_background(map, options.background_k_mad);
  const FieldGeometry& g = map.geometry;
  const std::vector<double>& v = map.values;

  const double min_prominence = std::max({options.min_prominence_k_mad * bg.sigma_mad_n_per_mm,
                                          options.min_prominence_fraction * std::abs(bg.median_n_per_mm),
                                          options.min_prominence_n_per_mm});
  auto reported = [&](int m, double prom) {
    const int ix = m % g.nx;
    const int iy = m / g.nx;
    if (v[static_cast<std::size_t>(m)] <= bg.threshold_n_per_mm || prom < min_prominence || prom <= 0.0)
      return false;
    if (options.exclude_edge_peaks && (g.nx > 1 && (ix == 0 || ix == g.nx - 1))) return false;
    if (options.exclude_edge_peaks && (g.ny > 1 && (iy == 0 || iy == g.ny - 1))) return false;
    return true;
  };

  // Flood from the top down over the samples above the background level.
  std::vector<int> order;
  order.reserve(v.size() / 2 + 1);
  for (int i = 0; i < static_cast<int>(v.size()); ++i) {
    if (v[static_cast<std::size_t>(i)] > bg.median_n_per_mm) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const double va = v[static_cast<std::size_t>(a)], vb = v[static_cast<std::size_t>(b)];
    return va > vb || (va == vb && a < b);
  });
  Components comp(v.size());
  std::vector<int> maxima;
  std::vector<double> prominence(v.size(), 0.0);
  // Per maximum: the highest saddle at which its component swallowed one holding a reported
  // peak; its own region must stay above it or it would take in that peak. Per root: whether
  // its component holds a reported peak (other than its own top, whose prominence is not final).
  std::vector<double> absorbed_at(v.size(), -std::numeric_limits<double>::infinity());
  std::vector<char> holds_reported(v.size(), 0);
  int roots[8];
  for (const int i : order) {
    const int ix = i % g.nx;
    const int iy = i / g.nx;
    int n_roots = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int jx = ix + dx;
        const int jy = iy + dy;
        if ((dx == 0 && dy == 0) || !g.contains(jx, jy)) continue;
        const int j = static_cast<int>(map.index(jx, jy));
        if (!comp.added(j)) continue;
        const int r = comp.root(j);
        if (std::find(roots, roots + n_roots, r) == roots + n_roots) roots[n_roots++] = r;
      }
    }
    comp.add(i);
    if (n_roots == 0) {
      maxima.push_back(i);  // all neighbours lower (or later among equals): a local maximum
      continue;
    }
    // Keep the component with the highest maximum; the others end here, at this saddle level.
    int best = roots[0];
    for (int k = 1; k < n_roots; ++k) {
      const int pk = comp.peak(roots[k]), pb = comp.peak(best);
      if (v[static_cast<std::size_t>(pk)] > v[static_cast<std::size_t>(pb)] ||
          (v[static_cast<std::size_t>(pk)] == v[static_cast<std::size_t>(pb)] && pk < pb)) {
        best = roots[k];
      }
    }
    for (int k = 0; k < n_roots; ++k) {
      if (roots[k] == best) continue;
      const int pk = comp.peak(roots[k]);
      prominence[static_cast<std::size_t>(pk)] =
          v[static_cast<std::size_t>(pk)] - v[static_cast<std::size_t>(i)];
      if (holds_reported[static_cast<std::size_t>(roots[k])] ||
          reported(pk, prominence[static_cast<std::size_t>(pk)])) {
        auto& level = absorbed_at[static_cast<std::size_t>(comp.peak(best))];
        level = std::max(level, v[static_cast<std::size_t>(i)]);
        holds_reported[static_cast<std::size_t>(best)] = 1;
      }
      comp.attach(roots[k], best);
    }
    comp.attach(i, best);
  }
  for (const int m : maxima) {
    // Never joined a higher maximum: measured against the background.
    if (comp.peak(comp.root(m)) == m)
      prominence[static_cast<std::size_t>(m)] = v[static_cast<std::size_t>(m)] - bg.median_n_per_mm;
  }

  const double sample_area_mm2 = g.step_mm * g.step_mm;
  std::vector<Peak> peaks;
  std::vector<int> region;
  std::vector<char> seen(v.size(), 0);
  for (const int m : maxima) {
    const double height = v[static_cast<std::size_t>(m)];
    const double prom = prominence[static_cast<std::size_t>(m)];
    if (!reported(m, prom)) continue;
    // Half prominence, but above any saddle to another reported peak (an isolated maximum's
    // prominence reaches down to the background, past the saddles to its lower neighbours).
    const double level = std::max(
        height - 0.5 * prom,
        std::nextafter(absorbed_at[static_cast<std::size_t>(m)], std::numeric_limits<double>::infinity()));
    collect_region(map, m, level, region, seen);
    const Location at = region_centroid(map, region);
    Peak p;
    p.x_mm = at.x_mm;
    p.y_mm = at.y_mm;
    const int lx = std::clamp(static_cast<int>(std::lround((p.x_mm - g.x0_mm) / g.step_mm)), 0, g.nx - 1);
    const int ly = std::clamp(static_cast<int>(std::lround((p.y_mm - g.y0_mm) / g.step_mm)), 0, g.ny - 1);
    p.stiffness_n_per_mm = measured.at(lx, ly);
    p.prominence_n_per_mm = prom;
    p.area_mm2 = static_cast<double>(region.size()) * sample_area_mm2;
    p.diameter_mm = 2.0 * std::sqrt(p.area_mm2 / std::numbers::pi);
    peaks.push_back(p);
  }
  std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) {
    return a.prominence_n_per_mm > b.prominence_n_per_mm ||
           (a.prominence_n_per_mm == b.prominence_n_per_mm && a.stiffness_n_per_mm > b.stiffness_n_per_mm);
  });
  if (peaks.size() > static_cast<std::size_t>(options.max_peaks))
    peaks.resize(static_cast<std::size_t>(options.max_peaks));
  return peaks;
}

}  // namespace palp::field
