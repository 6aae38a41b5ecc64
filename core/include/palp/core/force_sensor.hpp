#pragma once
// Intrinsic force sensing (Section II-D): the tip wrench from the configuration and
// the measured actuation forces, Eqs. (16)-(20).

#include <optional>

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"
#include "palp/core/wrench_prior.hpp"

namespace palp::core {

struct SensedWrench {
  Vector6 W_s_B = Vector6::Zero();  // sensed wrench at T, Eq. (17)-(18), [N; N m]
  // Sensible part (J_x^T)^+ (grad E - J_q^T tau): the minimum-norm wrench (in the screw
  // metric of screw_metric.hpp) that explains the joint forces, Eq. (17) with eta = 0.
  Vector6 W_sb_B = Vector6::Zero();
  // Insensible part of W_s, in Nul(J_x^T), Eq. (30). W_s = W_sb + W_isb for the
  // weighted priors; for frictionless_normal it holds up to the residual.
  Vector6 W_isb_B = Vector6::Zero();
  // Consistency of the estimate with the joint data, in N m (generalized force units):
  // || J_x^T W_s - (grad E - J_q^T tau) ||. Zero (to rounding) for the weighted priors,
  // whose W_s satisfies (16) exactly; for frictionless_normal it is the least-squares
  // residual of the overdetermined fit.
  double residual = 0.0;
  // How far W_s is from the prior: sqrt((W_s - W_se)^T S_e (W_s - W_se)) in SI units
  // (the cost of (19)). Zero when the data agree with the prior.
  double prior_misfit = 0.0;

  Vector3 force_B() const { return W_s_B.head<3>(); }
  Vector3 moment_B() const { return W_s_B.tail<3>(); }
};

class IntrinsicForceSensor {
 public:
  explicit IntrinsicForceSensor(RobotParameters params);  // validates params

  // The sensed wrench at psi from actuation forces tau (N). With `tau_tare_N` (a
  // baseline measured at the same configuration out of contact) grad E is replaced
  // by J_q^T tau_tare, which removes model offsets. A common-mode offset of tau
  // (pretension) does not change the result: Nul(J_q^T) = span{[1 1 1]}.
  // Throws std::invalid_argument for psi out of range or non-finite forces.
  // Allocation-free: fixed-size Eigen and closed forms only.
  SensedWrench sense(const Configuration& psi, const Vector3& tau_N, const WrenchPrior& prior,
                     const std::optional<Vector3>& tau_tare_N = std::nullopt) const;

  const RobotParameters& parameters() const { return params_; }

 private:
  RobotParameters params_;
};

}  // namespace palp::core
