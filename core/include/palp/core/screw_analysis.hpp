#pragma once
// Screw-theoretic analysis of the sensible and insensible wrenches, Eqs. (23)-(31).
//
// The SVD is unit-dependent (linear and angular rows are mixed), so it is done in the
// paper's screw metric (screw_metric.hpp): J with linear rows in mm/rad. U_x, the
// singular values, pitches and points are in those units, and Table III comes out
// as printed (with length_m = 0.055).

#include <vector>

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"

namespace palp::core {

// A sensible wrench u_x^i written as a screw in Pluecker ray coordinates, Eq. (31):
// u = k [n; r_o x n + lambda n], with the force part first. Unit axis direction n,
// the point r_o on the axis closest to T, and pitch lambda.
struct Screw {
  double pitch_m = 0.0;
  Vector3 direction_B = Vector3::UnitZ();
  Vector3 point_B_m = Vector3::Zero();  // relative to T, expressed in B
  bool infinite_pitch = false;          // pure moment (no force part); pitch_m is then 0
};

struct ScrewAnalysis {
  Matrix62 J_x_psi = Matrix62::Zero();        // linear rows in m/rad
  Matrix62 J_x_psi_mm = Matrix62::Zero();     // linear rows in mm/rad (the analysed matrix)
  Matrix6 U_x = Matrix6::Identity();          // Eq. (23), left singular vectors of J_x_psi_mm
  Vector2 singular_values = Vector2::Zero();  // d1 >= d2, of J_x_psi_mm (mm/rad)
  Matrix2 V_x = Matrix2::Identity();
  int rank = 0;  // 1 at the straight configuration
  // U_x columns 1..2, with signs such that u_i = J v_i / d_i and each v_i has its
  // largest entry positive (this reproduces Table III's signs). At rank 1 column 2 is the
  // limit of the second sensible direction as the robot straightens (insensible there).
  Matrix62 sensible_basis = Matrix62::Zero();
  // U_x columns 3..6: an orthonormal basis of the complement of the sensible basis; at
  // rank 2 this is Nul(J_x^T), Eq. (30) (at rank 1 Nul(J_x^T) also contains column 2).
  Matrix64 insensible_basis = Matrix64::Zero();
  std::vector<Screw> sensible_screws;  // one per nonzero singular value
  double condition_number = 0.0;       // d1 / d2 (infinite at straight)
};

// Throws std::invalid_argument for invalid parameters or psi out of range.
ScrewAnalysis analyze_screws(const RobotParameters& params, const Configuration& psi);

// The screw (31) of a wrench u = [f; m] given in the screw metric (moments in N mm).
Screw screw_from_wrench(const Vector6& u_screw);

// Sensing quality: the standard deviation (N) of the force estimated along the unit
// direction u_B per unit (1 N, independent, per backbone) joint-force noise, with the
// frictionless-normal prior along u_B: |J_q a| / |a|^2 with a = J_p^T u_B. Lower is
// better (about r / d_i); infinite where that force is insensible. Used by a scan to
// pick a good configuration. Throws std::invalid_argument unless u_B is unit length.
double force_noise_gain(const RobotParameters& params, const Configuration& psi, const Vector3& u_B);

}  // namespace palp::core
