#include "palp/mapping/scan/plan/auto_configuration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "palp/core/notation.hpp"
#include "palp/core/screw_analysis.hpp"

namespace palp::scan {

core::Configuration best_sensing_configuration(const core::RobotParameters& params,
                                               const core::Vector3& normal_B) {
  if (!(normal_B.norm() > 0.0)) throw std::invalid_argument("geometry.contact_normal: must not be zero");
  const core::Vector3 u = normal_B.normalized();
  const double theta_lo = std::max(params.theta_L_min_rad, core::deg_to_rad(10.0));
  const double theta_hi = core::deg_to_rad(80.0);
  auto search = [&](double t0, double t1, double d0, double d1, double step, core::Configuration best) {
    double best_gain = std::numeric_limits<double>::infinity();
    if (std::isfinite(best.theta_L_rad)) best_gain = core::force_noise_gain(params, best, u);
    for (double t = t0; t <= t1 + 1e-12; t += step) {
      for (double d = d0; d < d1 - 1e-12; d += step) {
        const core::Configuration psi{std::clamp(t, theta_lo, theta_hi), d};
        const double gain = core::force_noise_gain(params, psi, u);
        if (gain < best_gain) {
          best_gain = gain;
          best = psi;
        }
      }
    }
    return best;
  };
  const double coarse = core::deg_to_rad(2.5);
  core::Configuration best{std::numeric_limits<double>::quiet_NaN(), 0.0};
  best = search(theta_lo, theta_hi, -std::numbers::pi, std::numbers::pi, coarse, best);
  const double fine = core::deg_to_rad(0.25);
  best = search(best.theta_L_rad - coarse, best.theta_L_rad + coarse, best.delta_rad - coarse,
                best.delta_rad + coarse, fine, best);
  return best;
}

}  // namespace palp::scan
