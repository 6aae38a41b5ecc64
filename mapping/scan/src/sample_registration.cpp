#include "palp/mapping/scan/sample_registration.hpp"

#include <algorithm>
#include <utility>

#include "palp/core/notation.hpp"
#include "stoppable_wait.hpp"

namespace palp::mapping {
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

devices::Expected<RegistrationResult> run_sample_registration(devices::Positioner& stage,
                                                              devices::Robot& robot, devices::Clock& clock,
                                                              devices::MarkSighter& sighter,
                                                              const RegistrationOptions& options) {
  std::vector<Eigen::Vector2d> marks_m;
  for (const auto& k : options.marks_mm) marks_m.push_back(core::mm_to_m(k));
  core::check_registration_marks(marks_m);
  stage.set_stop_request(options.stop);
  if (detail::stop_requested(options.stop)) return interrupted();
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
    if (detail::stop_requested(options.stop)) return interrupted();
    const Eigen::Vector2d& k_mm = options.marks_mm[static_cast<std::size_t>(i)];
    if (auto s = sighter.place_tip_over(core::mm_to_m(k_mm), i, count); !s) return failed(s.error());
    if (!detail::wait_unless_stopped(clock, options.settle_s,
                                     [&] { return detail::stop_requested(options.stop); })) {
      return interrupted();
    }
    auto p = stage.position_m();
    if (!p) return failed(p.error());
    marks.push_back({k_mm, core::m_to_mm(Eigen::Vector2d(p->head<2>()))});
  }
  if (detail::stop_requested(options.stop)) return interrupted();
  return fit_registration_marks(std::move(marks), options.psi);
}

}  // namespace palp::mapping
