#include "palp/mapping/field/contact_surface.hpp"

#include "palp/mapping/field/median.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <boost/math/distributions/fisher_f.hpp>

namespace palp::field {
namespace {

constexpr int kSparePoints = 3;
constexpr int kMaxIterations = 30;
constexpr double kMadToSigma = 1.4826;

struct Design {
  Eigen::MatrixXd phi;  // n x terms
  Eigen::VectorXd z;
};

// Weighted least squares of the first `terms` columns; the residuals of every point.
Eigen::VectorXd solve_weighted(const Design& d, Eigen::Index terms, const Eigen::VectorXd& w,
                               Eigen::VectorXd* residuals) {
  const Eigen::VectorXd sw = w.cwiseSqrt();
  const Eigen::MatrixXd a = sw.asDiagonal() * d.phi.leftCols(terms);
  const Eigen::VectorXd b = sw.asDiagonal() * d.z;
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  *residuals = d.z - d.phi.leftCols(terms) * c;
  return c;
}

// The robust deviation of the residuals of every point: the median absolute residual stands up
// to half the points being off, and over the points kept it would shrink with each round that
// leaves the tails out.
double robust_scale(const Eigen::VectorXd& r) {
  std::vector<double> a(static_cast<std::size_t>(r.size()));
  for (Eigen::Index i = 0; i < r.size(); ++i) a[static_cast<std::size_t>(i)] = std::abs(r(i));
  return kMadToSigma * median(std::move(a));
}

// Least squares over the points within clip_sigmas robust deviations of the fit, from those in
// `w` (0 or 1, updated), refitted until the set holds still.
Eigen::VectorXd clipped_fit(const Design& d, Eigen::Index terms, double clip_sigmas, Eigen::VectorXd* w,
                            Eigen::VectorXd* residuals, double* scale) {
  Eigen::VectorXd c = solve_weighted(d, terms, *w, residuals);
  for (int it = 0; it < kMaxIterations; ++it) {
    *scale = robust_scale(*residuals);
    if (!(*scale > 0.0)) break;
    Eigen::VectorXd next(w->size());
    for (Eigen::Index i = 0; i < w->size(); ++i)
      next(i) = std::abs((*residuals)(i)) <= clip_sigmas * *scale ? 1.0 : 0.0;
    // Too few left to fit: keep the set as it was.
    if (next.sum() < static_cast<double>(terms) + kSparePoints || next == *w) break;
    *w = next;
    c = solve_weighted(d, terms, *w, residuals);
  }
  return c;
}

double weighted_rss(const Eigen::VectorXd& r, const Eigen::VectorXd& w) {
  return (w.array() * r.array().square()).sum();
}

int terms_of_degree(const std::vector<Eigen::Vector2i>& powers, int degree) {
  return static_cast<int>(std::count_if(powers.begin(), powers.end(),
                                        [&](const Eigen::Vector2i& p) { return p.sum() <= degree; }));
}

}  // namespace

void ContactSurfaceOptions::validate() const {
  if (max_degree < 1 || max_degree > 4)
    throw std::invalid_argument(
        fmt::format("contact surface: max_degree must be in [1, 4], got {}", max_degree));
  if (!(significance > 0.0 && significance < 0.5))
    throw std::invalid_argument(
        fmt::format("contact surface: significance must be in (0, 0.5), got {}", significance));
  if (!(clip_sigmas >= 2.0))
    throw std::invalid_argument(
        fmt::format("contact surface: clip_sigmas must be >= 2, got {}", clip_sigmas));
}

ContactSurface ContactSurface::fit(std::span<const SurfacePoint> points,
                                   const ContactSurfaceOptions& options) {
  options.validate();
  if (points.size() < 3)
    throw std::invalid_argument(
        fmt::format("contact surface: needs at least 3 points, got {}", points.size()));
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  std::set<double> xs, ys;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const SurfacePoint& p = points[i];
    for (const auto& [name, v] :
         {std::pair{"x_mm", p.x_mm}, std::pair{"y_mm", p.y_mm}, std::pair{"z_mm", p.z_mm}})
      if (!std::isfinite(v))
        throw std::invalid_argument(fmt::format("contact surface: point {} has {} = {}", i, name, v));
    lo = lo.cwiseMin(Eigen::Vector2d(p.x_mm, p.y_mm));
    hi = hi.cwiseMax(Eigen::Vector2d(p.x_mm, p.y_mm));
    xs.insert(p.x_mm);
    ys.insert(p.y_mm);
  }
  ContactSurface s;
  s.origin_mm_ = 0.5 * (lo + hi);
  s.half_extent_mm_ = (0.5 * (hi - lo)).cwiseMax(1e-9);
  const int n = static_cast<int>(points.size());
  // The most flexible degree the points allow; the terms, lowest degree first.
  const int max_u = static_cast<int>(xs.size()) - 1;
  const int max_v = static_cast<int>(ys.size()) - 1;
  int top = 0;
  for (int d = 1; d <= options.max_degree; ++d) {
    int terms = 0;
    for (int k = 0; k <= d; ++k)
      for (int j = 0; j <= k; ++j) terms += (k - j <= max_u && j <= max_v) ? 1 : 0;
    if (n >= 4 * terms + kSparePoints) top = d;
  }
  for (int k = 0; k <= std::max(top, 0); ++k)
    for (int j = 0; j <= k; ++j)
      if (k - j <= max_u && j <= max_v) s.powers_.emplace_back(k - j, j);

  Design d;
  d.phi.resize(n, static_cast<Eigen::Index>(s.powers_.size()));
  d.z.resize(n);
  for (int i = 0; i < n; ++i) {
    d.phi.row(i) =
        s.basis(points[static_cast<std::size_t>(i)].x_mm, points[static_cast<std::size_t>(i)].y_mm);
    d.z(i) = points[static_cast<std::size_t>(i)].z_mm;
  }

  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  Eigen::VectorXd r;
  double scale = 0.0;
  const int top_terms = terms_of_degree(s.powers_, top);
  clipped_fit(d, top_terms, options.clip_sigmas, &w, &r, &scale);
  const double rss_top = weighted_rss(r, w);
  const double n_eff = w.sum();
  int chosen = top;
  for (int deg = 1; deg < top; ++deg) {  // a plane at least: a scan's region is never one point
    const int terms = terms_of_degree(s.powers_, deg);
    Eigen::VectorXd rd;
    solve_weighted(d, terms, w, &rd);
    const double df1 = top_terms - terms;
    const double df2 = n_eff - top_terms;
    if (df2 < 1.0 || rss_top <= 0.0) break;
    const double f = ((weighted_rss(rd, w) - rss_top) / df1) / (rss_top / df2);
    const boost::math::fisher_f dist(df1, df2);
    if (f <= boost::math::quantile(boost::math::complement(dist, options.significance))) {
      chosen = deg;
      break;
    }
  }
  const int terms = terms_of_degree(s.powers_, chosen);
  s.powers_.resize(static_cast<std::size_t>(terms));
  s.degree_ = chosen;
  s.coefficients_ = clipped_fit(d, terms, options.clip_sigmas, &w, &r, &scale);
  s.residual_scale_mm_ = scale;
  s.weights_.assign(w.data(), w.data() + w.size());
  const Eigen::MatrixXd a = w.cwiseSqrt().asDiagonal() * d.phi.leftCols(terms);
  const double dof = std::max(w.sum() - terms, 1.0);
  const double sigma2 = weighted_rss(r, w) / dof;
  s.covariance_ = sigma2 * (a.transpose() * a).ldlt().solve(Eigen::MatrixXd::Identity(terms, terms));
  return s;
}

Eigen::VectorXd ContactSurface::basis(double x_mm, double y_mm) const {
  const double u = (x_mm - origin_mm_.x()) / half_extent_mm_.x();
  const double v = (y_mm - origin_mm_.y()) / half_extent_mm_.y();
  Eigen::VectorXd out(static_cast<Eigen::Index>(powers_.size()));
  for (std::size_t k = 0; k < powers_.size(); ++k)
    out(static_cast<Eigen::Index>(k)) = std::pow(u, powers_[k].x()) * std::pow(v, powers_[k].y());
  return out;
}

double ContactSurface::height_mm(double x_mm, double y_mm) const {
  return basis(x_mm, y_mm).dot(coefficients_);
}

double ContactSurface::height_sigma_mm(double x_mm, double y_mm) const {
  const Eigen::VectorXd b = basis(x_mm, y_mm);
  return std::sqrt(std::max(0.0, b.dot(covariance_ * b)));
}

Eigen::Vector2d ContactSurface::gradient(double x_mm, double y_mm) const {
  const double u = (x_mm - origin_mm_.x()) / half_extent_mm_.x();
  const double v = (y_mm - origin_mm_.y()) / half_extent_mm_.y();
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < powers_.size(); ++k) {
    const int i = powers_[k].x();
    const int j = powers_[k].y();
    const double c = coefficients_(static_cast<Eigen::Index>(k));
    if (i > 0) g.x() += c * i * std::pow(u, i - 1) * std::pow(v, j);
    if (j > 0) g.y() += c * j * std::pow(u, i) * std::pow(v, j - 1);
  }
  return g.cwiseQuotient(half_extent_mm_);
}

int ContactSurface::outliers() const {
  return static_cast<int>(std::count(weights_.begin(), weights_.end(), 0.0));
}

}  // namespace palp::field
