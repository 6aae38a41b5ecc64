#include "palp/core/indentation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace palp::core {
namespace {

struct Coefficients {
  double c1, c2, c3, c4;
};
// (D), Dimitriadis et al. for nu = 0.5.
constexpr Coefficients kBonded{1.133, 1.283, 0.769, 0.0975};
constexpr Coefficients kNotBonded{0.884, 0.781, 0.386, 0.0048};

// Phi and dPhi/dchi at chi (already held at kMaxChi).
double phi(const Coefficients& k, double chi, double* d_dchi) {
  if (d_dchi) *d_dchi = k.c1 + chi * (2.0 * k.c2 + chi * (3.0 * k.c3 + chi * 4.0 * k.c4));
  return 1.0 + chi * (k.c1 + chi * (k.c2 + chi * (k.c3 + chi * k.c4)));
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void IndentedSample::validate() const {
  if (!(tip_radius_m > 0.0) || !std::isfinite(tip_radius_m))
    throw std::invalid_argument("indentation: tip_radius_m must be positive, got " + number(tip_radius_m));
  if (!(poisson_ratio >= 0.0 && poisson_ratio <= 0.5))
    throw std::invalid_argument("indentation: poisson_ratio must be in [0, 0.5], got " +
                                number(poisson_ratio));
  if (!(thickness_m > 0.0))
    throw std::invalid_argument("indentation: thickness_m must be positive, got " + number(thickness_m));
}

double thin_layer_factor(const IndentedSample& sample, double depth_m) {
  if (depth_m <= 0.0 || !std::isfinite(sample.thickness_m)) return 1.0;
  const double chi = std::min(std::sqrt(sample.tip_radius_m * depth_m) / sample.thickness_m, kMaxChi);
  return phi(sample.bonded ? kBonded : kNotBonded, chi, nullptr);
}

double force_per_modulus_m2(const IndentedSample& sample, double depth_m, double* d_dd) {
  if (depth_m <= 0.0) {
    if (d_dd) *d_dd = 0.0;
    return 0.0;
  }
  const double nu = sample.poisson_ratio;
  const double sqrt_r = std::sqrt(sample.tip_radius_m);
  const double sqrt_d = std::sqrt(depth_m);
  // (H) per pascal: a d^(3/2), a = (4/3) sqrt(R) / (1 - nu^2).
  const double a = 4.0 / 3.0 * sqrt_r / (1.0 - nu * nu);
  const double hertz = a * depth_m * sqrt_d;
  const double d_hertz = 1.5 * a * sqrt_d;
  if (!std::isfinite(sample.thickness_m)) {
    if (d_dd) *d_dd = d_hertz;
    return hertz;
  }
  // (D): chi = sqrt(R d) / h, dchi/dd = chi / (2 d) while below kMaxChi.
  const double chi_raw = sqrt_r * sqrt_d / sample.thickness_m;
  const bool held = chi_raw > kMaxChi;
  const double chi = held ? kMaxChi : chi_raw;
  double dphi_dchi = 0.0;
  const double p = phi(sample.bonded ? kBonded : kNotBonded, chi, &dphi_dchi);
  if (d_dd) *d_dd = d_hertz * p + (held ? 0.0 : hertz * dphi_dchi * chi / (2.0 * depth_m));
  return hertz * p;
}

double indentation_force_n(const IndentedSample& sample, double modulus_pa, double depth_m) {
  return modulus_pa * force_per_modulus_m2(sample, depth_m);
}

double modulus_from_force_pa(const IndentedSample& sample, double force_n, double depth_m) {
  if (!(depth_m > 0.0))
    throw std::invalid_argument("indentation: the depth must be positive, got " + number(depth_m) + " m");
  return force_n / force_per_modulus_m2(sample, depth_m);
}

}  // namespace palp::core
