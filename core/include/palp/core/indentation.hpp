#pragma once
// Indentation of an elastic sample by the robot's spherical tip: what a force-indentation
// curve is fitted with (contact_fit.hpp) and how a force at a known depth becomes a Young's
// modulus.
//
//   Hertz, a rigid sphere of radius R pressed a depth d into an elastic half-space:
//     F = (4/3) E / (1 - nu^2) sqrt(R) d^(3/2)                                   (H)
//   Dimitriadis et al. (Biophys. J. 82, 2002), a layer of thickness h on a rigid substrate:
//     F = F_H * Phi(chi),  chi = sqrt(R d) / h                                   (D)
//     bonded:     Phi = 1 + 1.133 chi + 1.283 chi^2 + 0.769 chi^3 + 0.0975 chi^4
//     not bonded: Phi = 1 + 0.884 chi + 0.781 chi^2 + 0.386 chi^3 + 0.0048 chi^4
//
// The correction's coefficients are the published ones for an incompressible layer
// (nu = 0.5: silicone, tissue); nu still enters (H). The polynomial was fitted for chi up to
// about 1, so chi is held at kMaxChi beyond it: a very thin layer reads as one at chi = 1
// rather than as an extrapolation (a 1.5 mm tip 0.5 mm into a 0.87 mm cover is at chi = 1).

#include <limits>

namespace palp::core {

// chi above this is held there (the fitted range of the correction).
inline constexpr double kMaxChi = 1.0;

struct IndentedSample {
  double tip_radius_m = 0.0;   // R: the tip, a rigid sphere
  double poisson_ratio = 0.5;  // nu of the sample, in [0, 0.5]
  // h: the layer's thickness over a rigid substrate; infinity for a half-space (no correction).
  double thickness_m = std::numeric_limits<double>::infinity();
  bool bonded = true;  // the layer is bonded to its substrate (else it lies on it)

  // Throws std::invalid_argument naming the field and its value: R and h must be positive,
  // nu in [0, 0.5].
  void validate() const;
};

// Phi(chi) of (D) at depth d (1 for a half-space or d <= 0).
double thin_layer_factor(const IndentedSample& sample, double depth_m);

// F / E at depth d (m^2): (H) x (D) per pascal. Zero for d <= 0. With `d_dd` its
// derivative with respect to d (m).
double force_per_modulus_m2(const IndentedSample& sample, double depth_m, double* d_dd = nullptr);

// (H) x (D): the normal force (N) of modulus E (Pa) at depth d (m).
double indentation_force_n(const IndentedSample& sample, double modulus_pa, double depth_m);

// E (Pa) that makes (H) x (D) give `force_n` at `depth_m` > 0 (the continuous lines' modulus:
// a force at a known depth). Throws std::invalid_argument for a depth that is not positive.
double modulus_from_force_pa(const IndentedSample& sample, double force_n, double depth_m);

}  // namespace palp::core
