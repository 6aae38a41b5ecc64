#pragma once
// Intrinsic force sensing (Section II-D): the tip wrench from the configuration and
// the measured actuation forces, Eqs. (16)-(20).

#include <optional>

#include "palp/core/robot_parameters.hpp"
#include "palp/core/types.hpp"
#include "palp/core/wrench_prior.hpp"

namespace palp::core {

struct SensedWrench {
  Vector6 W_s_B = Vector6::Zero();    // sensed wrench at T, Eq. (17)-(18)
  Vector6 W_sb_B = Vector6::Zero();   // sensible part (J_x^T)^+ (grad E - J_q^T tau)
  Vector6 W_isb_B = Vector6::Zero();  // insensible part N eta, in Nul(J_x^T), Eq. (30)
  // Consistency of the estimate with the data, in N m (generalized force units):
  // || J_x^T W_s - (grad E - J_q^T tau) ||. Zero when the prior is consistent; for
  // frictionless_normal it is the least-squares residual of the overdetermined fit.
  double residual = 0.0;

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
  SensedWrench sense(const Configuration& psi, const Vector3& tau_N, const WrenchPrior& prior,
                     const std::optional<Vector3>& tau_tare_N = std::nullopt) const;

  const RobotParameters& parameters() const { return params_; }

 private:
  RobotParameters params_;
};

}  // namespace palp::core
