#pragma once
// Frames, points and naming conventions used everywhere in palpate. Every frame is
// defined here once; code names quantities in Drake's monogram notation:
//
//   p_AB_C   position of point B relative to point/frame-origin A, expressed in frame C
//   R_AB     rotation of frame B relative to frame A (columns are B's axes in A)
//   X_AB     rigid transform (pose) of frame B in frame A
//   F_T_B    force applied at point T, expressed in frame B
//   W_T_B    wrench [force; moment] applied at point T, expressed in frame B
//   V_T_B    twist  [linear; angular] of the end disk at point T, expressed in B
//
// Frames of the continuum robot (Xu & Simaan, Section II-A, Figs. 2-3):
//   B   base disk frame (the paper's BDS). Origin at the centre of the base disk, z_B
//       normal to the disk pointing along the straight robot, x_B towards secondary
//       backbone 1. The robot's reference frame: wrenches and twists are expressed here.
//   P   bending-plane frame (the paper's BPS, "1"): B rotated about z_B by -delta so
//       that the robot bends in P's XZ-plane.
//   E   end disk frame (EDS): P rotated about y_P so that z_E is the backbone tangent at
//       the end disk; origin at the centre of the end disk.
//   G   gripper frame (GCS): E rotated about z_E so that x_G points towards backbone 1.
//   T   the tip point: centre of the end disk (origin of E and G); contact is assumed there.
//
// Frames of the rig:
//   S   stage frame: the XYZ stage's machine coordinates (GRBL MPos), origin at the
//       stage's home. Converted to metres at the driver's edge.
//   K   sample (phantom) frame, fixed to the stage top; moves with the stage.
//
// Units: SI inside (m, N, rad, s, Pa). Millimetres, grams-force, degrees and mm/min
// appear only at the edges (config, CLI, GRBL, load cells) and such names carry a
// suffix: depth_mm, force_g, theta_deg, feed_mm_per_min.
//
// Wrench and twist ordering follows the paper: linear (force / velocity) first, then
// angular (moment / angular velocity), so that W^T V is power.

#include <numbers>

#include <Eigen/Core>

namespace palp::core {

// theta_0: the tangent angle at the base disk. The robot is straight when theta_L = theta_0.
inline constexpr double kTheta0 = std::numbers::pi / 2.0;

// One gram-force in newtons (the paper reports forces in grams).
inline constexpr double kNewtonsPerGramForce = 9.80665e-3;

inline constexpr double kMetresPerMillimetre = 1e-3;
inline constexpr double kSecondsPerMinute = 60.0;

// Angles, forces, lengths, moduli and rates are converted through these, so that a
// quantity converted in two places gives the same bits in both.
inline constexpr double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }
inline constexpr double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }
inline constexpr double grams_to_newtons(double g) { return g * kNewtonsPerGramForce; }
inline constexpr double newtons_to_grams(double n) { return n / kNewtonsPerGramForce; }
inline constexpr double mm_to_m(double mm) { return mm * kMetresPerMillimetre; }
inline constexpr double m_to_mm(double m) { return m / kMetresPerMillimetre; }
inline constexpr double kpa_to_pa(double kpa) { return kpa * 1e3; }
inline constexpr double gpa_to_pa(double gpa) { return gpa * 1e9; }
inline constexpr double pa_to_gpa(double pa) { return pa / 1e9; }
// A rate per minute as a rate per second and back (feeds: mm/min <-> mm/s).
inline constexpr double per_min_to_per_s(double per_min) { return per_min / kSecondsPerMinute; }
inline constexpr double per_s_to_per_min(double per_s) { return per_s * kSecondsPerMinute; }

// Points, displacements and velocities convert element by element, with the scalars'
// arithmetic; the result is evaluated (never an expression referring to a temporary).
template <typename Derived>
typename Derived::PlainObject mm_to_m(const Eigen::MatrixBase<Derived>& mm) {
  return mm * kMetresPerMillimetre;
}
template <typename Derived>
typename Derived::PlainObject m_to_mm(const Eigen::MatrixBase<Derived>& m) {
  return m / kMetresPerMillimetre;
}

}  // namespace palp::core
