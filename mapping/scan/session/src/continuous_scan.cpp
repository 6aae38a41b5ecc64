#include "palp/mapping/scan/session/continuous_scan.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>
#include <Eigen/SVD>

#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"
#include "palp/mapping/rig/clock_seconds.hpp"
#include "palp/mapping/rig/stoppable_wait.hpp"
#include "palp/mapping/scan/plan/planner.hpp"

namespace palp::scan {
namespace {

using devices::Expected;
using devices::Status;

using rig::detail::seconds;

core::Vector3 mm_point(const field::RowWaypoint& w) {
  return core::mm_to_m(core::Vector3(w.x_mm, w.y_mm, w.z_mm));
}

}  // namespace

std::size_t ContinuousResult::readings() const {
  std::size_t n = 0;
  for (const auto& l : lines) n += l.readings.size();
  return n;
}

Expected<ContinuousResult> run_continuous(const ScanConfig& config, rig::Rig rig,
                                          const core::Configuration& psi, const ContinuousOptions& options,
                                          const std::atomic<bool>* stop, const ContinuousResume& resume,
                                          const ContinuousHooks& hooks) {
  options.validate();
  const auto started = rig.clock.now();
  const auto stopped = [&] {
    return (stop != nullptr && stop->load()) || (hooks.hold_stop != nullptr && hooks.hold_stop->load());
  };
  const auto clock_s = [&] { return seconds(rig.clock.now()); };
  std::optional<SurfaceRegistration> registered;
  const bool stored_whole =
      !resume.contacts.empty() &&
      resume.contacts.size() == static_cast<std::size_t>(registration_lattice_points(
                                    config.region.size_mm, options.registration.registration_step_mm));
  if (stored_whole) {
    registered = fit_registration(resume.contacts, config.probe.search_range_mm);
  } else {
    auto surface =
        register_surface(config, rig, psi, options.registration, stop, resume.contacts, hooks.on_contact);
    if (!surface) return surface.error();
    registered = std::move(*surface);
  }
  ContinuousResult out{.surface = std::move(*registered), .axis = field::RowAxis::kX, .lines = {}};
  out.registration_s = out.surface.elapsed_s;
  const field::FittedSurface& fit = out.surface.surface;

  const core::Matrix3 R_BS = config.geometry.R_BS();
  const CalibrationConfig& calibration = config.calibration;
  const Array2 centre = stage_xy_mm(calibration, config.region.origin_mm[0] + 0.5 * config.region.size_mm[0],
                                    config.region.origin_mm[1] + 0.5 * config.region.size_mm[1]);
  out.axis = resume.axis
                 ? *resume.axis
                 : best_row_axis(config.robot.parameters, psi, R_BS, fit.normal_S(centre[0], centre[1]),
                                 region_axis_S(calibration, 1.0, 0.0), region_axis_S(calibration, 0.0, 1.0));

  const double depth = config.probe.depth_mm;
  const double clearance = config.probe.clearance_mm;
  const core::Vector3 rates = rig.stage.max_rate_mm_per_min();
  const double travel_feed = std::min(rates(0), rates(1));
  const double slide_feed = std::min(core::per_s_to_per_min(options.speed_mm_per_s), travel_feed);

  // Lifts the tip clear of the surface where the stage stands.
  const auto lift = [&]() -> Status {
    auto p = rig.stage.position_m();
    if (!p) return p.error();
    const core::Vector3 p_mm = core::m_to_mm(*p);
    const double z_clear = fit.height_mm(p_mm.x(), p_mm.y()) - clearance;
    return rig.stage.move_to(core::mm_to_m(core::Vector3(p_mm.x(), p_mm.y(), std::min(p_mm.z(), z_clear))),
                             travel_feed);
  };
  // Lifts, then moves clear above (x, y).
  const auto clear_above = [&](double x_mm, double y_mm) -> Status {
    if (auto s = lift(); !s) return s;
    const double z_clear = fit.height_mm(x_mm, y_mm) - clearance;
    return rig.stage.move_to(core::mm_to_m(core::Vector3(x_mm, y_mm, z_clear)), travel_feed);
  };
  // Puts the tip down at a line's first waypoint from clear above it.
  const auto put_down = [&](const field::RowWaypoint& w) -> Status {
    if (auto s = clear_above(w.x_mm, w.y_mm); !s) return s;
    return rig.stage.move_to(mm_point(w), config.probe.approach_feed_mm_per_min);
  };
  const auto fail = [&](const devices::DeviceError& e) -> Expected<ContinuousResult> {
    // The failure is the error to report; a lift that fails too is told apart.
    if (auto s = lift(); !s && hooks.on_lift_failed) hooks.on_lift_failed(s.error());
    return e;
  };
  // A hook's exception (a storage failure) leaves the tip out of the sample before it goes on.
  const auto tell = [&](const auto& hook, const auto&... args) {
    if (!hook) return;
    try {
      hook(args...);
    } catch (...) {
      (void)lift();
      throw;
    }
  };
  if (!stored_whole) tell(hooks.on_registered, out.surface, out.axis);

  std::vector<PlannedLine> lines = planned_lines(config.region, calibration, out.axis);
  std::erase_if(lines, [&](const PlannedLine& l) { return resume.done_lines.contains(l.index); });
  if (lines.empty()) {
    out.duration_s = seconds(rig.clock.now() - started);
    return out;
  }
  // The baseline out of contact at psi, above the first line's start, as a probe's tare.
  std::optional<core::Vector3> tare;
  {
    if (auto s = clear_above(lines.front().from_S_mm[0], lines.front().from_S_mm[1]); !s)
      return fail(s.error());
    auto tau = rig.robot.read_tau(config.tare.readings);
    if (!tau) return fail(tau.error());
    tare = tau->tau_N;
  }
  SlidingOptions sliding = options.sliding;
  sliding.safety_force_limit_N = core::grams_to_newtons(config.probe.safety_force_limit_g);
  SlidingSegment segment(rig, config.robot.parameters, psi, R_BS, tare, sliding);
  segment.set_stop_request(stop);
  segment.set_hold_stop(hooks.hold_stop);

  bool in_contact = false;
  int previous = -2;
  for (const PlannedLine& line : lines) {
    if (hooks.pause != nullptr && hooks.pause->load() && !stopped()) {
      if (in_contact) {
        if (auto s = lift(); !s) return fail(s.error());
        in_contact = false;
      }
      tell(hooks.on_pause, true);
      // An operator's pause has no deadline; the stop request (or a signal setting it) ends it.
      rig::detail::wait_while_paused(rig.clock, *hooks.pause, stopped);
      if (!stopped()) tell(hooks.on_pause, false);
    }
    if (stopped()) {
      out.stopped = true;
      break;
    }
    const std::vector<field::RowWaypoint> waypoints = field::segment_line(
        fit, line.from_S_mm[0], line.from_S_mm[1], line.to_S_mm[0], line.to_S_mm[1], depth, options.segments);
    // Onto the line: a short move in contact from the neighbouring line's end, else down from
    // clear (after a skipped, stored or lifted line).
    if (in_contact && line.index == previous + 1) {
      if (auto s = rig.stage.move_to(mm_point(waypoints.front()), slide_feed); !s) return fail(s.error());
    } else {
      if (in_contact) {
        if (auto s = lift(); !s) return fail(s.error());
      }
      if (auto s = put_down(waypoints.front()); !s) return fail(s.error());
      in_contact = true;
    }
    previous = line.index;
    ContinuousLine result;
    result.index = line.index;
    result.axis = out.axis;
    result.started_s = clock_s();
    for (std::size_t k = 0; k + 1 < waypoints.size(); ++k) {
      const field::RowWaypoint& a = waypoints[k];
      const field::RowWaypoint& b = waypoints[k + 1];
      const core::Vector3 normal = fit.normal_S(0.5 * (a.x_mm + b.x_mm), 0.5 * (a.y_mm + b.y_mm));
      auto slid = segment.slide(mm_point(b), slide_feed, normal);
      if (!slid) return fail(slid.error());
      ++result.segments;
      result.readings.insert(result.readings.end(), slid->readings.begin(), slid->readings.end());
      if (slid->stopped) {
        out.stopped = true;
        result.stopped = true;
        break;
      }
      if (slid->over_limit) {
        result.over_limit = true;
        if (auto s = lift(); !s) return fail(s.error());
        in_contact = false;
        if (config.probe.on_safety_limit == SafetyPolicy::kAbort) out.aborted = true;
        break;
      }
    }
    result.finished_s = clock_s();
    if (!result.stopped) tell(hooks.on_line, result);
    out.lines.push_back(std::move(result));
    if (out.stopped || out.aborted) break;
  }
  if (auto s = lift(); !s) return s.error();
  out.duration_s = seconds(rig.clock.now() - started);
  return out;
}

std::vector<storage::ReadingRecord> reading_records(const ContinuousLine& line,
                                                    const CalibrationConfig& calibration) {
  std::vector<storage::ReadingRecord> out;
  out.reserve(line.readings.size());
  for (const SlidingReading& r : line.readings) {
    storage::ReadingRecord rec;
    rec.line_index = line.index;
    rec.time_s = seconds(r.time);
    const core::Vector3 p = core::m_to_mm(r.p_SO_S);
    rec.stage_x_mm = p.x();
    rec.stage_y_mm = p.y();
    rec.stage_z_mm = p.z();
    const Array2 k = scan_xy_mm(calibration, p.x(), p.y());
    rec.x_mm = k[0];
    rec.y_mm = k[1];
    for (int i = 0; i < 3; ++i) {
      rec.tau_g[static_cast<std::size_t>(i)] = core::newtons_to_grams(r.tau_N(i));
      rec.force_n[static_cast<std::size_t>(i)] = r.F_T_B(i);
    }
    rec.normal_force_n = r.normal_N;
    rec.friction_force_n = r.friction_N;
    rec.residual = r.residual;
    rec.flags = r.held ? storage::sample_flags::kFeedHold : 0u;
    out.push_back(rec);
  }
  return out;
}

ContinuousBins bin_continuous(const ContinuousResult& result, const field::FieldGeometry& grid, double bin_mm,
                              double depth_mm, const CalibrationConfig& calibration) {
  std::vector<storage::ReadingRecord> all;
  for (const ContinuousLine& line : result.lines) {
    auto records = reading_records(line, calibration);
    all.insert(all.end(), records.begin(), records.end());
  }
  return bin_readings(all, grid, bin_mm, depth_mm, result.axis);
}

}  // namespace palp::scan
