#include "palp/core/contact_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Dense>

namespace palp::core {
namespace {

constexpr int kGridPoints = 32;
constexpr double kGolden = 0.6180339887498949;
// Golden section ends when the bracket is this small (m): a hundredth of a micrometre, far
// below the uncertainty any curve gives.
constexpr double kContactTolerance_m = 1e-8;

// (C) solved for (b, E) at a given z_c, and the residual sum of squares left.
struct Linear {
  double baseline_n = 0.0;
  double modulus_pa = 0.0;
  double rss = 0.0;
};

Linear solve_at(std::span<const CurvePoint> curve, const IndentedSample& sample, double z_c) {
  double n = 0.0, sg = 0.0, sgg = 0.0, sf = 0.0, sgf = 0.0, sff = 0.0;
  for (const CurvePoint& p : curve) {
    const double g = force_per_modulus_m2(sample, p.z_m - z_c);
    n += 1.0;
    sg += g;
    sgg += g * g;
    sf += p.force_n;
    sgf += g * p.force_n;
    sff += p.force_n * p.force_n;
  }
  Linear out;
  const double det = n * sgg - sg * sg;
  if (det > 0.0) out.modulus_pa = (n * sgf - sg * sf) / det;
  // A negative modulus is no contact: the best constant explains the curve.
  if (!(out.modulus_pa > 0.0)) out.modulus_pa = 0.0;
  out.baseline_n = (sf - out.modulus_pa * sg) / n;
  const double b = out.baseline_n;
  const double e = out.modulus_pa;
  out.rss = std::max(0.0, sff - 2.0 * b * sf - 2.0 * e * sgf + n * b * b + 2.0 * b * e * sg + e * e * sgg);
  return out;
}

// (C) at z_c, refused or not by `options` (the header's rules), with z_c's uncertainty `sigma_m`.
ContactFit judged(std::span<const CurvePoint> curve, const IndentedSample& sample, double z_c, double z_max,
                  double sigma_m, const ContactFitOptions& options) {
  ContactFit out;
  const Linear at = solve_at(curve, sample, z_c);
  out.z_contact_m = z_c;
  out.baseline_n = at.baseline_n;
  out.modulus_pa = at.modulus_pa;
  const double n = static_cast<double>(curve.size());
  out.rms_n = std::sqrt(at.rss / n);
  out.max_depth_m = z_max - z_c;
  for (const CurvePoint& p : curve) out.contact_readings += p.z_m > z_c ? 1 : 0;
  out.contact_sigma_m = sigma_m;

  const double rise_n = at.modulus_pa * force_per_modulus_m2(sample, out.max_depth_m);
  if (!(rise_n >= options.min_rise_n) || out.contact_readings < options.min_contact_readings) {
    out.status = ContactFitStatus::kNoContact;
    return out;
  }
  const bool noisy =
      out.rms_n / std::sqrt(static_cast<double>(out.contact_readings)) > options.max_relative_rms * rise_n ||
      !(out.contact_sigma_m <= options.max_contact_sigma_m);
  out.status = noisy ? ContactFitStatus::kTooNoisy : ContactFitStatus::kFitted;
  return out;
}

}  // namespace

const char* to_string(ContactFitStatus status) {
  switch (status) {
    case ContactFitStatus::kFitted: return "fitted";
    case ContactFitStatus::kNoContact: return "no_contact";
    case ContactFitStatus::kTooNoisy: return "too_noisy";
  }
  return "?";
}

ContactFit fit_contact(std::span<const CurvePoint> curve, const IndentedSample& sample,
                       const ContactFitOptions& options) {
  sample.validate();
  ContactFit out;
  double z_min = std::numeric_limits<double>::infinity();
  double z_max = -z_min;
  for (const CurvePoint& p : curve) {
    if (!std::isfinite(p.z_m) || !std::isfinite(p.force_n))
      throw std::invalid_argument("contact fit: a curve reading is not finite");
    z_min = std::min(z_min, p.z_m);
    z_max = std::max(z_max, p.z_m);
  }
  if (static_cast<int>(curve.size()) < options.min_contact_readings + 2 || !(z_max > z_min)) return out;

  // The residual as a function of z_c alone: a grid, then golden section around its best node.
  const auto rss = [&](double z_c) { return solve_at(curve, sample, z_c).rss; };
  const double step = (z_max - z_min) / (kGridPoints - 1);
  int best = 0;
  double best_rss = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kGridPoints; ++k) {
    const double r = rss(z_min + k * step);
    if (r < best_rss) {
      best_rss = r;
      best = k;
    }
  }
  double lo = z_min + std::max(best - 1, 0) * step;
  double hi = z_min + std::min(best + 1, kGridPoints - 1) * step;
  double x1 = hi - kGolden * (hi - lo);
  double x2 = lo + kGolden * (hi - lo);
  double r1 = rss(x1);
  double r2 = rss(x2);
  while (hi - lo > kContactTolerance_m) {
    if (r1 < r2) {
      hi = x2;
      x2 = x1;
      r2 = r1;
      x1 = hi - kGolden * (hi - lo);
      r1 = rss(x1);
    } else {
      lo = x1;
      x1 = x2;
      r1 = r2;
      x2 = lo + kGolden * (hi - lo);
      r2 = rss(x2);
    }
  }
  const double z_c = 0.5 * (lo + hi);
  // Profile likelihood: RSS(z) ~ RSS_min + RSS'' (z - z_c)^2 / 2 and a unit rise of RSS / sigma^2
  // is one standard uncertainty, so sigma_zc^2 = 2 sigma^2 / RSS'' with sigma^2 = RSS / (n - 3).
  const double h = std::max(1e-3 * (z_max - z_min), 1e-7);
  const double at_rss = rss(z_c);
  const double curvature = (rss(z_c + h) - 2.0 * at_rss + rss(z_c - h)) / (h * h);
  const double sigma2 = at_rss / std::max(static_cast<double>(curve.size()) - 3.0, 1.0);
  const double sigma_m =
      curvature > 0.0 ? std::sqrt(2.0 * sigma2 / curvature) : std::numeric_limits<double>::infinity();
  return judged(curve, sample, z_c, z_max, sigma_m, options);
}

ContactFit fit_at_contact(std::span<const CurvePoint> curve, const IndentedSample& sample, double z_contact_m,
                          double contact_sigma_m, const ContactFitOptions& options) {
  sample.validate();
  if (!std::isfinite(z_contact_m))
    throw std::invalid_argument("contact fit: the given contact is not finite");
  double z_max = -std::numeric_limits<double>::infinity();
  for (const CurvePoint& p : curve) {
    if (!std::isfinite(p.z_m) || !std::isfinite(p.force_n))
      throw std::invalid_argument("contact fit: a curve reading is not finite");
    z_max = std::max(z_max, p.z_m);
  }
  if (static_cast<int>(curve.size()) < options.min_contact_readings + 2) return {};
  return judged(curve, sample, z_contact_m, z_max, contact_sigma_m, options);
}

double force_at_depth_n(std::span<const CurvePoint> curve, const ContactFit& fit, double depth_m,
                        double half_window_m) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (!fit.fitted()) return kNaN;
  const double z_t = fit.z_contact_m + depth_m;
  double z_max = -std::numeric_limits<double>::infinity();
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  int used = 0;
  for (const CurvePoint& p : curve) {
    z_max = std::max(z_max, p.z_m);
    const double u = p.z_m - z_t;
    if (std::abs(u) > half_window_m) continue;
    const Eigen::Vector3d basis(1.0, u, u * u);
    normal += basis * basis.transpose();
    rhs += basis * p.force_n;
    ++used;
  }
  if (z_max < z_t || used < 3) return kNaN;
  // In u / half_window, so that the three columns are alike (u is ~1e-4 m); c(0) is unchanged.
  const Eigen::Vector3d scale(1.0, 1.0 / half_window_m, 1.0 / (half_window_m * half_window_m));
  const Eigen::Matrix3d scaled = scale.asDiagonal() * normal * scale.asDiagonal();
  const Eigen::Vector3d c = scaled.ldlt().solve(scale.asDiagonal() * rhs);
  return c(0) - fit.baseline_n;
}

}  // namespace palp::core
