#pragma once
// The metric of the screw analysis. The SVD of J_x_psi (23), its minimum-norm sensible
// wrench (17) and the cost of (19) depend on the length unit, because linear and angular
// rows are mixed. The paper works in millimetres (Table III: singular values ~27 mm), so
// palpate does the same: twists with linear rows in mm/rad, wrenches with forces in N and
// moments in N mm. Power is preserved up to the factor 1000: J_mm^T W_mm = 1000 J^T W.

#include "palp/core/notation.hpp"
#include "palp/core/types.hpp"

namespace palp::core {

inline constexpr double kScrewLengthUnit_m = kMetresPerMillimetre;  // the paper's millimetre

// J_x_psi with its linear rows in mm/rad (Table III units).
inline Matrix62 twist_jacobian_to_screw_units(const Matrix62& J_x_psi) {
  Matrix62 J = J_x_psi;
  J.topRows<3>() /= kScrewLengthUnit_m;
  return J;
}

// [f (N); m (N m)] -> [f (N); m (N mm)].
inline Vector6 wrench_to_screw_units(const Vector6& W) {
  Vector6 out = W;
  out.tail<3>() /= kScrewLengthUnit_m;
  return out;
}

inline Vector6 wrench_from_screw_units(const Vector6& W_screw) {
  Vector6 out = W_screw;
  out.tail<3>() *= kScrewLengthUnit_m;
  return out;
}

}  // namespace palp::core
