#pragma once
// A priori knowledge of the contact wrench, for the null-space resolution of (19).

#include <string>

#include "palp/core/types.hpp"

namespace palp::core {

class WrenchPrior {
 public:
  enum class Kind {
    kNone,              // no prior: W_s = W_sb, the minimum-norm sensed wrench (eta = 0)
    kWeighted,          // weighted least squares of Eq. (19) with S_e, W_se
    kForceAlongNormal,  // force along a known unit normal only, no moment: least squares
  };

  // No prior knowledge: the minimum-norm solution W_sb of (17) with eta = 0.
  static WrenchPrior none();
  // Any S_e (6x6, symmetric positive semi-definite) and W_se, Eq. (19), both for wrenches
  // in SI units [f (N); m (N m)]. Throws std::invalid_argument for a non-finite,
  // asymmetric or indefinite S_e.
  static WrenchPrior weighted(const Matrix6& S_e, const Vector6& W_se, std::string name = "weighted");
  // Point contact with friction: force in the plane of n_n and n_t, no moment, Eq. (21).
  // n_n and n_t must be unit length and orthogonal (throws std::invalid_argument).
  static WrenchPrior point_contact_with_friction(const Vector3& n_n_B, const Vector3& n_t_B);
  // The paper's experiments: force in the XY-plane of B, no moment:
  // S_e = diag(0,0,1,1,1,1), W_se = [1 1 0 0 0 0]^T (Section IV).
  static WrenchPrior xy_plane();
  // Frictionless point contact: force along the unit normal n_B only, no moment.
  // Overdetermined (one unknown, two equations); the sensor reports the residual.
  // Throws std::invalid_argument unless n_B is unit length.
  static WrenchPrior frictionless_normal(const Vector3& n_B);

  Kind kind() const { return kind_; }
  const Matrix6& S_e() const { return S_e_; }    // SI wrench components
  const Vector6& W_se() const { return W_se_; }  // SI: [N; N m]
  const Vector3& normal_B() const { return normal_B_; }
  const std::string& name() const { return name_; }

  // S_e and W_se for wrenches in the screw metric (moments in N mm, screw_metric.hpp),
  // as the sensor solves (19) there.
  const Matrix6& S_e_screw() const { return S_e_screw_; }
  const Vector6& W_se_screw() const { return W_se_screw_; }

 private:
  WrenchPrior(Kind kind, const Matrix6& S_e, const Vector6& W_se, std::string name);

  Kind kind_ = Kind::kNone;
  Matrix6 S_e_ = Matrix6::Zero();
  Vector6 W_se_ = Vector6::Zero();
  Matrix6 S_e_screw_ = Matrix6::Zero();
  Vector6 W_se_screw_ = Vector6::Zero();
  Vector3 normal_B_ = Vector3::UnitZ();
  std::string name_ = "none";
};

}  // namespace palp::core
