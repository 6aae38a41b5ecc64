#include "palp/mapping/procedures/validation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "palp/core/force_sensor.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/wrench_prior.hpp"
#include "palp/mapping/rig/stoppable_wait.hpp"

namespace palp::procedures {
namespace {

// Settling sleeps in slices this long, so that a stop request is seen within one of them.

core::Configuration configuration_of(const ValidationConfiguration& c) {
  return {core::deg_to_rad(c.theta_deg), core::deg_to_rad(c.delta_deg)};
}

Eigen::Vector2d actual_force_g(double load_g, double direction_deg) {
  const double phi = core::deg_to_rad(direction_deg);
  return {load_g * std::cos(phi), load_g * std::sin(phi)};
}

class Procedure {
 public:
  Procedure(const ValidationPlan& plan, ValidationRig rig, const std::atomic<bool>& stop,
            const std::function<void(const ValidationStep&)>& on_step)
      : plan_(plan), rig_(rig), stop_(stop), on_step_(on_step), sensor_(rig.robot.parameters()) {}

  ValidationOutcome run() {
    for (const auto& c : plan_.configurations)
      core::validate_configuration(rig_.robot.parameters(), configuration_of(c));
    ValidationOutcome out;
    // Nothing may hang on the tip while the robot moves or is tared.
    if (!check(rig_.loader.remove(), out)) return out;
    for (std::size_t ci = 0; ci < plan_.configurations.size(); ++ci) {
      const ValidationConfiguration& c = plan_.configurations[ci];
      if (stopped(out)) return out;
      report(static_cast<int>(ci), 0, 0,
             fmt::format("configuration {}/{}: theta {:g} deg, delta {:g} deg, force at {:g} deg", ci + 1,
                         plan_.configurations.size(), c.theta_deg, c.delta_deg, c.direction_deg));
      if (!check(rig_.robot.set_configuration(configuration_of(c)), out)) return unload(out);
      // The sensor works at the configuration the actuators report (the calibrated model's).
      auto psi = rig_.robot.configuration();
      if (!psi) return fail(psi.error(), out);
      std::vector<ValidationRow> rows;
      for (double load_g : c.loads_g) {
        ValidationRow row;
        row.theta_deg = c.theta_deg;
        row.delta_deg = c.delta_deg;
        row.direction_deg = c.direction_deg;
        row.load_g = load_g;
        row.actual_g = actual_force_g(load_g, c.direction_deg);
        rows.push_back(row);
      }
      for (int r = 0; r < plan_.repeats; ++r) {
        if (stopped(out)) return out;
        // The unloaded baseline at this configuration replaces the model's elastic gradient
        // (Eq. (13) with J_q^T tau_0), which removes model offsets and the pretension.
        auto baseline = rig_.robot.read_tau(plan_.tare_readings);
        if (!baseline) return fail(baseline.error(), out);
        for (std::size_t li = 0; li < c.loads_g.size(); ++li) {
          if (stopped(out)) return out;
          report(static_cast<int>(ci), r, static_cast<int>(li),
                 fmt::format("repeat {}/{}: {:g} g", r + 1, plan_.repeats, c.loads_g[li]));
          if (!check(rig_.loader.apply(c.loads_g[li], core::deg_to_rad(c.direction_deg)), out))
            return unload(out);
          if (!settle()) return stopped_now(out);
          auto reading = rig_.robot.read_tau(plan_.readings);
          if (!reading) return fail(reading.error(), out);
          // Eqs. (16)-(20) with the prior of Section IV-A: force in the base XY-plane, no moment.
          const core::SensedWrench w =
              sensor_.sense(*psi, reading->tau_N, core::WrenchPrior::xy_plane(), baseline->tau_N);
          const core::Vector3 f = w.force_B();
          rows[li].repeats_g.emplace_back(core::newtons_to_grams(f.x()), core::newtons_to_grams(f.y()));
        }
        if (!check(rig_.loader.remove(), out)) return out;
      }
      for (ValidationRow& row : rows) finish_row(row);
      out.rows.insert(out.rows.end(), rows.begin(), rows.end());
    }
    out.summary = summarize(out.rows);
    return out;
  }

 private:
  static void finish_row(ValidationRow& row) {
    const double n = static_cast<double>(row.repeats_g.size());
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& s : row.repeats_g) mean += s;
    mean /= n;
    Eigen::Vector2d var = Eigen::Vector2d::Zero();
    for (const auto& s : row.repeats_g) var += (s - mean).cwiseAbs2();
    row.sensed_g = mean;
    row.error_g = row.actual_g - mean;
    row.spread_g = row.repeats_g.size() > 1 ? (var / (n - 1.0)).cwiseSqrt().eval() : Eigen::Vector2d::Zero();
  }

  void report(int ci, int r, int li, std::string what) const {
    if (on_step_) on_step_({ci, r, li, std::move(what)});
  }

  bool settle() {
    return rig::detail::wait_unless_stopped(rig_.clock, plan_.settle_s, [this] { return stop_.load(); });
  }

  // True (and the outcome untouched) when the step succeeded.
  static bool check(const devices::Status& s, ValidationOutcome& out) {
    if (s) return true;
    // A wait the operator's stop request ended (a prompt) is an interruption, not a failure.
    out.end = s.error().kind == devices::DeviceErrorKind::kInterrupted ? ValidationEnd::kInterrupted
                                                                       : ValidationEnd::kDeviceFailure;
    if (out.end == ValidationEnd::kDeviceFailure) out.error = s.error();
    return false;
  }

  ValidationOutcome& unload(ValidationOutcome& out) {
    out.rows.clear();
    if (auto r = rig_.loader.remove(); !r) out.unload_error = r.error();
    return out;
  }

  ValidationOutcome fail(const devices::DeviceError& e, ValidationOutcome& out) {
    out.end = ValidationEnd::kDeviceFailure;
    out.error = e;
    return unload(out);
  }

  ValidationOutcome stopped_now(ValidationOutcome& out) {
    out.end = ValidationEnd::kInterrupted;
    return unload(out);
  }

  bool stopped(ValidationOutcome& out) {
    if (!stop_.load()) return false;
    stopped_now(out);
    return true;
  }

  const ValidationPlan& plan_;
  ValidationRig rig_;
  const std::atomic<bool>& stop_;
  const std::function<void(const ValidationStep&)>& on_step_;
  core::IntrinsicForceSensor sensor_;
};

}  // namespace

ValidationSummary summarize(const std::vector<ValidationRow>& rows) {
  if (rows.empty()) throw std::invalid_argument("validation: no rows to summarise");
  std::vector<double> errors;
  for (const auto& r : rows) {
    errors.push_back(r.error_g.x());
    errors.push_back(r.error_g.y());
  }
  double mean = 0.0;
  for (double e : errors) mean += e;
  mean /= static_cast<double>(errors.size());
  double var = 0.0;
  for (double e : errors) var += (e - mean) * (e - mean);
  ValidationSummary s;
  s.error_mean_g = mean;
  s.error_std_g = std::sqrt(var / static_cast<double>(errors.size() - 1));
  return s;
}

ValidationOutcome run_validation(const ValidationPlan& plan, ValidationRig rig, const std::atomic<bool>& stop,
                                 const std::function<void(const ValidationStep&)>& on_step) {
  return Procedure(plan, rig, stop, on_step).run();
}

}  // namespace palp::procedures
