#include "palp/mapping/peaks.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "palp/mapping/opencv.hpp"

#include "palp/core/config_error.hpp"

namespace palp::mapping {

namespace {

constexpr double kMadToSigma = 1.4826;  // MAD of a normal distribution is 0.6745 sigma

double median_of(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  double m = *mid;
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), mid));
  return m;
}

void check_map(const ScalarField& map) {
  map.geometry.validate();
  if (map.values.size() != map.geometry.size()) throw std::invalid_argument("peak finder: map values do not match its geometry");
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
  void attach(int child_root, int parent_root) { parent_[static_cast<std::size_t>(child_root)] = parent_root; }

 private:
  std::vector<int> parent_;
  std::vector<int> peak_;
};

// The 8-connected region around `start` with values >= level (sample indices into region).
void collect_region(const ScalarField& map, int start, double level, std::vector<int>& region, std::vector<char>& seen) {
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

// Sub-sample location of a maximum: the stationary point of the least-squares quadratic surface
// a + b x + c y + d x^2 + e x y + f y^2 through the samples of its top (x, y in samples relative
// to the maximum). Fitting the whole top rather than the 3 x 3 neighbourhood averages out the
// noise of the measurement grid that the spline passes through, and handles flattened tops. If the
// fit has no maximum inside the top's bounding box, the top's (value - level)-weighted centroid.
struct Location {
  double x = 0.0, y = 0.0;  // samples, relative to the maximum sample
};

Location locate_top(const ScalarField& map, int peak, const std::vector<int>& top, double level) {
  const int nx = map.geometry.nx;
  const int px = peak % nx, py = peak / nx;
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  double wsum = 0.0, cx = 0.0, cy = 0.0;
  int min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  for (const int i : top) {
    const int x = i % nx - px, y = i / nx - py;
    const double v = map.values[static_cast<std::size_t>(i)];
    Eigen::Matrix<double, 6, 1> basis;
    basis << 1.0, x, y, double(x) * x, double(x) * y, double(y) * y;
    normal.selfadjointView<Eigen::Lower>().rankUpdate(basis);
    rhs += v * basis;
    const double w = v - level;
    wsum += w;
    cx += w * x;
    cy += w * y;
    min_x = std::min(min_x, x), max_x = std::max(max_x, x), min_y = std::min(min_y, y), max_y = std::max(max_y, y);
  }
  Location centroid;
  if (wsum > 0.0) centroid = {cx / wsum, cy / wsum};
  if (top.size() < 9) return centroid;
  const Eigen::Matrix<double, 6, 6> full = normal.selfadjointView<Eigen::Lower>();
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(full);
  if (ldlt.info() != Eigen::Success) return centroid;
  const Eigen::Matrix<double, 6, 1> q = ldlt.solve(rhs);
  const double b = q[1], c = q[2], d = q[3], e = q[4], f = q[5];
  // Stationary point: [2d e; e 2f] [x; y] = -[b; c]; a maximum needs a negative definite Hessian.
  const double det = 4.0 * d * f - e * e;
  if (!(d < 0.0 && det > 0.0)) return centroid;
  const Location fit{(-2.0 * f * b + e * c) / det, (-2.0 * d * c + e * b) / det};
  if (fit.x < min_x || fit.x > max_x || fit.y < min_y || fit.y > max_y) return centroid;
  return fit;
}

}  // namespace

void PeakOptions::validate() const {
  auto check = [](double v, const char* key) {
    if (!std::isfinite(v) || v < 0.0) throw core::ConfigError(key, "must be finite and >= 0, got " + std::to_string(v));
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
  bg.median_n_per_mm = median_of(map.values);
  std::vector<double> deviation(map.values.size());
  std::transform(map.values.begin(), map.values.end(), deviation.begin(),
                 [&](double v) { return std::abs(v - bg.median_n_per_mm); });
  bg.sigma_mad_n_per_mm = kMadToSigma * median_of(std::move(deviation));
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
      prominence[static_cast<std::size_t>(pk)] = v[static_cast<std::size_t>(pk)] - v[static_cast<std::size_t>(i)];
      comp.attach(roots[k], best);
    }
    comp.attach(i, best);
  }
  for (const int m : maxima) {
    // Never joined a higher maximum: measured against the background.
    if (comp.peak(comp.root(m)) == m) prominence[static_cast<std::size_t>(m)] = v[static_cast<std::size_t>(m)] - bg.median_n_per_mm;
  }

  const double min_prominence = std::max({options.min_prominence_k_mad * bg.sigma_mad_n_per_mm,
                                          options.min_prominence_fraction * std::abs(bg.median_n_per_mm),
                                          options.min_prominence_n_per_mm});
  const double sample_area_mm2 = g.step_mm * g.step_mm;
  std::vector<Peak> peaks;
  std::vector<int> region;
  std::vector<char> seen(v.size(), 0);
  for (const int m : maxima) {
    const double height = v[static_cast<std::size_t>(m)];
    const double prom = prominence[static_cast<std::size_t>(m)];
    const int ix = m % g.nx;
    const int iy = m / g.nx;
    if (height <= bg.threshold_n_per_mm || prom < min_prominence || prom <= 0.0) continue;
    if (options.exclude_edge_peaks && (g.nx > 1 && (ix == 0 || ix == g.nx - 1))) continue;
    if (options.exclude_edge_peaks && (g.ny > 1 && (iy == 0 || iy == g.ny - 1))) continue;
    const double top_level = height - 0.25 * prom;
    collect_region(map, m, top_level, region, seen);
    const Location at = locate_top(map, m, region, top_level);
    Peak p;
    p.x_mm = g.x_mm(ix) + at.x * g.step_mm;
    p.y_mm = g.y_mm(iy) + at.y * g.step_mm;
    const int lx = std::clamp(static_cast<int>(std::lround((p.x_mm - g.x0_mm) / g.step_mm)), 0, g.nx - 1);
    const int ly = std::clamp(static_cast<int>(std::lround((p.y_mm - g.y0_mm) / g.step_mm)), 0, g.ny - 1);
    p.stiffness_n_per_mm = measured.at(lx, ly);
    p.prominence_n_per_mm = prom;
    collect_region(map, m, height - 0.5 * prom, region, seen);
    p.area_mm2 = static_cast<double>(region.size()) * sample_area_mm2;
    p.diameter_mm = 2.0 * std::sqrt(p.area_mm2 / std::numbers::pi);
    peaks.push_back(p);
  }
  std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) {
    return a.prominence_n_per_mm > b.prominence_n_per_mm ||
           (a.prominence_n_per_mm == b.prominence_n_per_mm && a.stiffness_n_per_mm > b.stiffness_n_per_mm);
  });
  if (peaks.size() > static_cast<std::size_t>(options.max_peaks)) peaks.resize(static_cast<std::size_t>(options.max_peaks));
  return peaks;
}

}  // namespace palp::mapping
