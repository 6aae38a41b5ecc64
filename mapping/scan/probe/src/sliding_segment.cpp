#include "palp/mapping/scan/probe/sliding_segment.hpp"

#include <cmath>
#include <iterator>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "palp/core/wrench_prior.hpp"
#include "palp/mapping/scan/probe/stage_track.hpp"

namespace palp::scan {
namespace {

using devices::DeviceErrorKind;
using devices::Expected;
using devices::StageReport;

struct Arrived {
  std::chrono::nanoseconds acted{0};
  core::Vector3 tau_N = core::Vector3::Zero();
  core::Vector3 F_T_B = core::Vector3::Zero();
  double normal_N = 0.0;
  double friction_N = 0.0;
  double residual = 0.0;
};

}  // namespace

SlidingSegment::SlidingSegment(rig::Rig rig, const core::RobotParameters& params,
                               const core::Configuration& psi, const core::Matrix3& R_BS,
                               std::optional<core::Vector3> tare_tau_N, SlidingOptions options)
    : rig_(rig),
      sensor_(params),
      psi_(psi),
      R_BS_(R_BS),
      tare_tau_N_(std::move(tare_tau_N)),
      options_(options) {}

Expected<SlidingOutcome> SlidingSegment::slide(const core::Vector3& to_S_m, double feed_mm_per_min,
                                               const core::Vector3& normal_S) {
  if (!(feed_mm_per_min > 0.0) || !std::isfinite(feed_mm_per_min))
    throw std::invalid_argument(
        fmt::format("sliding: the feed must be positive, got {} mm/min", feed_mm_per_min));
  if (!normal_S.allFinite() || std::abs(normal_S.norm() - 1.0) > 1e-6)
    throw std::invalid_argument("sliding: the surface normal must be a unit vector");
  auto start = rig_.stage.report();
  if (!start) return start.error();
  const core::Vector3 travel_S = to_S_m - start->p_SO_S;
  // The sliding direction: the motion's part in the tangent plane.
  const core::Vector3 tangent_S = travel_S - travel_S.dot(normal_S) * normal_S;
  if (!(tangent_S.norm() > 1e-9))
    throw std::invalid_argument(
        fmt::format("sliding: the segment ({:.4f}, {:.4f}, {:.4f}) m does not move along "
                    "the surface",
                    travel_S.x(), travel_S.y(), travel_S.z()));
  const core::Vector3 n_n_B = R_BS_ * normal_S;
  const core::Vector3 n_t_B = R_BS_ * tangent_S.normalized();
  // Eq. (21): force in span{n_n, n_t}, no moment.
  const core::WrenchPrior prior = core::WrenchPrior::point_contact_with_friction(n_n_B, n_t_B);

  SlidingOutcome out;
  StageTrack track;
  track.add(start->time, start->p_SO_S, true);
  out.reports.push_back(*start);

  devices::LoadCells& cells = rig_.robot.load_cells();
  if (auto s = cells.start_stream(); !s) return s.error();
  if (auto s = rig_.stage.start_move_to(to_S_m, feed_mm_per_min); !s) return s.error();

  std::vector<Arrived> arrived;
  const auto sense = [&](const devices::StampedLoadCellReading& r) {
    Arrived a;
    a.acted = r.acted;
    a.tau_N = r.tau_n();
    const core::SensedWrench w = sensor_.sense(psi_, a.tau_N, prior, tare_tau_N_);
    a.F_T_B = w.force_B();
    a.normal_N = a.F_T_B.dot(n_n_B);
    a.friction_N = a.F_T_B.dot(n_t_B);
    a.residual = w.residual;
    return a;
  };
  auto next_report = rig_.clock.now() + options_.report_period;
  std::chrono::nanoseconds unchanged{0};
  bool moving = true;
  const auto halt = [&]() -> devices::Status { return rig_.stage.halt(); };
  while (moving) {
    if (stop_requested()) {
      out.stopped = true;
      if (auto h = halt(); !h) return h.error();
      break;
    }
    auto r = cells.next_reading();
    if (!r) {
      if (r.error().kind == DeviceErrorKind::kInterrupted) {
        out.stopped = true;
        if (auto h = halt(); !h) return h.error();
        break;
      }
      (void)halt();  // the load-cell failure is the error to report
      return r.error();
    }
    const Arrived a = sense(*r);
    out.peak_force_N = std::max(out.peak_force_N, a.F_T_B.norm());
    arrived.push_back(a);
    if (a.F_T_B.norm() > options_.safety_force_limit_N) {
      out.over_limit = true;
      if (auto h = halt(); !h) return h.error();
      break;
    }
    if (rig_.clock.now() < next_report) continue;
    next_report = rig_.clock.now() + options_.report_period;
    auto rep = rig_.stage.report();
    if (!rep) {
      (void)halt();
      return rep.error();
    }
    if (rep->motion == StageReport::Motion::kAlarm)
      return devices::make_error(DeviceErrorKind::kAlarm, "stage", "alarm while sliding");
    const bool still = rep->motion == StageReport::Motion::kIdle;
    if (!out.reports.empty() && rep->p_SO_S == out.reports.back().p_SO_S && !still &&
        rep->motion != StageReport::Motion::kHeld) {
      unchanged += options_.report_period;
      if (unchanged >= options_.stall_timeout) {
        (void)halt();
        return devices::make_error(DeviceErrorKind::kTimeout, "stage",
                                   fmt::format("no progress while sliding for {} s",
                                               std::chrono::duration<double>(unchanged).count()));
      }
    } else {
      unchanged = std::chrono::nanoseconds::zero();
    }
    track.add(rep->time, rep->p_SO_S, still);
    out.reports.push_back(*rep);
    moving = !still;
  }
  if (moving) {
    // Halted: where it stopped ends the track.
    auto rep = rig_.stage.report();
    if (!rep) return rep.error();
    track.add(rep->time, rep->p_SO_S, true);
    out.reports.push_back(*rep);
  } else {
    // The readings of the last stretch are still on their way (the board's latency).
    while (arrived.empty() || arrived.back().acted < track.last_time()) {
      auto r = cells.next_reading();
      if (!r) return r.error();
      arrived.push_back(sense(*r));
    }
  }
  // Readings whose force acted while the stage moved; those before the start or after the
  // stage was seen standing at the end show no sliding.
  const auto t0 = track.first_time();
  const auto t1 = track.last_time();
  auto last_report = out.reports.begin();
  for (const Arrived& a : arrived) {
    if (a.acted < t0 || a.acted > t1) continue;
    while (std::next(last_report) != out.reports.end() && std::next(last_report)->time <= a.acted)
      ++last_report;
    SlidingReading s;
    s.time = a.acted;
    s.p_SO_S = track.position_at(a.acted);
    s.v_S = track.velocity_at(a.acted);
    s.tau_N = a.tau_N;
    s.F_T_B = a.F_T_B;
    s.normal_N = a.normal_N;
    s.friction_N = a.friction_N;
    s.residual = a.residual;
    s.held = last_report->motion == StageReport::Motion::kHeld;
    out.readings.push_back(s);
  }
  return out;
}

}  // namespace palp::scan
