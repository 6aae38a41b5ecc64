#include "palp/mapping/procedures/sample_registration.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "palp/core/notation.hpp"
#include "palp/mapping/rig/stoppable_wait.hpp"

namespace palp::procedures {
namespace {

devices::DeviceError interrupted() {
  return devices::make_error(devices::DeviceErrorKind::kInterrupted, "registration",
                             "sample registration stopped; nothing stored");
}

// A stop seen by a device (a move given up, the operator's "q") says so as the registration.
devices::DeviceError failed(const devices::DeviceError& e) {
  return e.kind == devices::DeviceErrorKind::kInterrupted ? interrupted() : e;
}

double travel_feed(const devices::Positioner& stage) {
  const core::Vector3 rates = stage.max_rate_mm_per_min();
  return std::min(rates(0), rates(1));
}

}  // namespace

RegistrationResult fit_registration_marks(std::vector<RegistrationMark> marks,
                                          const core::Configuration& psi) {
  std::vector<Eigen::Vector2d> sample_m, stage_m;
  for (const auto& m : marks) {
    sample_m.push_back(core::mm_to_m(m.sample_mm));
    stage_m.push_back(core::mm_to_m(m.stage_mm));
  }
  RegistrationResult r;
  r.fit = core::fit_sample_registration(sample_m, stage_m);
  r.marks = std::move(marks);
  r.psi = psi;
  return r;
}

std::optional<std::string> registration_fit_problem(const RegistrationResult& result,
                                                    const Eigen::Vector2d& travel_min_mm,
                                                    const Eigen::Vector2d& travel_max_mm) {
  const core::SampleRegistration& reg = result.fit.registration;
  const Eigen::Vector2d origin_mm = core::m_to_mm(reg.p_origin_S_m);
  const bool residuals_finite = std::all_of(result.fit.residuals_m.begin(), result.fit.residuals_m.end(),
                                            [](double r) { return std::isfinite(r); });
  if (!std::isfinite(reg.theta_rad) || !origin_mm.allFinite() || !std::isfinite(result.fit.rms_m) ||
      !residuals_finite) {
    return fmt::format("the fit is not finite (origin ({:g}, {:g}) mm, rotation {:g} rad, rms {:g} mm)",
                       origin_mm.x(), origin_mm.y(), reg.theta_rad, core::m_to_mm(result.fit.rms_m));
  }
  for (std::size_t i = 0; i < result.marks.size(); ++i) {
    const Eigen::Vector2d s_mm = core::m_to_mm(reg.stage_xy_m(core::mm_to_m(result.marks[i].sample_mm)));
    for (int a = 0; a < 2; ++a) {
      if (s_mm(a) < travel_min_mm(a) - kRegistrationTravelSlackMm ||
          s_mm(a) > travel_max_mm(a) + kRegistrationTravelSlackMm) {
        return fmt::format(
            "the fit puts mark {} ({:g}, {:g}) at stage ({:.3f}, {:.3f}) mm, outside the stage's travel "
            "x [{:g}, {:g}], y [{:g}, {:g}] mm: the stage positions do not match the marks' layout",
            i + 1, result.marks[i].sample_mm.x(), result.marks[i].sample_mm.y(), s_mm.x(), s_mm.y(),
            travel_min_mm.x(), travel_max_mm.x(), travel_min_mm.y(), travel_max_mm.y());
      }
    }
  }
  return std::nullopt;
}

devices::Expected<RegistrationResult> run_sample_registration(devices::Positioner& stage,
                                                              devices::Robot& robot, devices::Clock& clock,
                                                              devices::operator_io::MarkSighter& sighter,
                                                              const RegistrationOptions& options) {
  std::vector<Eigen::Vector2d> marks_m;
  for (const auto& k : options.marks_mm) marks_m.push_back(core::mm_to_m(k));
  core::check_registration_marks(marks_m);
  stage.set_stop_request(options.stop);
  if (rig::detail::stop_requested(options.stop)) return interrupted();
  if (auto s = robot.set_configuration(options.psi); !s) return failed(s.error());
  // Lift clear of the sample before anyone moves the stage sideways.
  auto here = stage.position_m();
  if (!here) return failed(here.error());
  if (core::m_to_mm(here->z()) > options.safe_z_mm) {
    core::Vector3 up = *here;
    up.z() = core::mm_to_m(options.safe_z_mm);
    if (auto s = stage.move_to(up, travel_feed(stage)); !s) return failed(s.error());
  }
  std::vector<RegistrationMark> marks;
  const int count = static_cast<int>(options.marks_mm.size());
  for (int i = 0; i < count; ++i) {
    if (rig::detail::stop_requested(options.stop)) return interrupted();
    const Eigen::Vector2d& k_mm = options.marks_mm[static_cast<std::size_t>(i)];
    if (auto s = sighter.place_tip_over(core::mm_to_m(k_mm), i, count); !s) return failed(s.error());
    if (!rig::detail::wait_unless_stopped(clock, options.settle_s,
                                          [&] { return rig::detail::stop_requested(options.stop); })) {
      return interrupted();
    }
    auto p = stage.position_m();
    if (!p) return failed(p.error());
    marks.push_back({k_mm, core::m_to_mm(Eigen::Vector2d(p->head<2>()))});
  }
  if (rig::detail::stop_requested(options.stop)) return interrupted();
  return fit_registration_marks(std::move(marks), options.psi);
}

}  // namespace palp::procedures
