#pragma once
// Screw-theoretic analysis of the sensible and insensible wrenches, Eqs. (23)-(31).

#include <vector>

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"

namespace palp::core {

// A sensible twist u_x^i written as a screw, Eq. (31): unit axis direction n, a
// point r_o on the axis (the one closest to T), and pitch lambda (m).
struct Screw {
  double pitch_m = 0.0;
  Vector3 direction_B = Vector3::UnitZ();
  Vector3 point_B_m = Vector3::Zero();  // relative to T, expressed in B
  bool infinite_pitch = false;          // pure translation (no angular part)
};

struct ScrewAnalysis {
  Matrix62 J_x_psi = Matrix62::Zero();        // linear rows in m/rad
  Matrix6 U_x = Matrix6::Identity();          // Eq. (23)
  Vector2 singular_values = Vector2::Zero();  // d1 >= d2 (m/rad)
  Matrix2 V_x = Matrix2::Identity();
  int rank = 0;                               // 1 at the straight configuration
  Matrix62 sensible_basis = Matrix62::Zero();     // U_x columns 1..2 (only `rank` meaningful)
  Matrix64 insensible_basis = Matrix64::Zero();   // orthonormal basis of Nul(J_x^T), Eq. (30)
  std::vector<Screw> sensible_screws;             // one per nonzero singular value
  double condition_number = 0.0;                  // d1 / d2 (infinite at straight)
};

ScrewAnalysis analyze_screws(const RobotParameters& params, const Configuration& psi);

// Sensing quality: the standard deviation (N) of the force estimated along the unit
// direction u_B per unit (1 N, independent, per backbone) joint-force noise, with the
// frictionless-normal prior along u_B. Lower is better; infinite where that force is
// insensible. Used by a scan to pick a good configuration.
double force_noise_gain(const RobotParameters& params, const Configuration& psi, const Vector3& u_B);

}  // namespace palp::core
