#include "palp/mapping/scan/probe/streamed_move.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "palp/core/notation.hpp"

namespace palp::scan {

using devices::DeviceErrorKind;
using devices::Expected;
using devices::StageReport;

std::chrono::nanoseconds predicted_move_time(const core::Vector3& distance_S_m, double feed_mm_per_min,
                                             const rig::StageLimits& limits) {
  const core::Vector3 d_mm = core::m_to_mm(distance_S_m);
  const double length_mm = d_mm.norm();
  if (!(length_mm > 0.0)) return std::chrono::nanoseconds::zero();
  double rate_mm_per_s = core::per_min_to_per_s(feed_mm_per_min);
  double accel_mm_per_s2 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double share = std::abs(d_mm(i)) / length_mm;
    if (share <= 0.0) continue;
    rate_mm_per_s = std::min(rate_mm_per_s, core::per_min_to_per_s(limits.max_rate_mm_per_min[i]) / share);
    accel_mm_per_s2 = std::min(accel_mm_per_s2, limits.acceleration_mm_per_s2[i] / share);
  }
  if (!(rate_mm_per_s > 0.0) || !(accel_mm_per_s2 > 0.0) || !std::isfinite(accel_mm_per_s2))
    return std::chrono::nanoseconds::zero();
  const double ramps_mm = rate_mm_per_s * rate_mm_per_s / accel_mm_per_s2;  // accelerating and braking
  const double t_s = length_mm <= ramps_mm
                         ? 2.0 * std::sqrt(length_mm / accel_mm_per_s2)
                         : 2.0 * rate_mm_per_s / accel_mm_per_s2 + (length_mm - ramps_mm) / rate_mm_per_s;
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(t_s));
}

Expected<StreamedMoveOutcome> streamed_move(rig::Rig& rig, const StageReport& start,
                                            const core::Vector3& to_S_m, double feed_mm_per_min,
                                            const SenseTau& sense, const StreamedMoveOptions& options,
                                            const std::function<bool()>& stop) {
  StreamedMoveOutcome out;
  out.track.add(start.time, start.p_SO_S, true);
  out.reports.push_back(start);

  devices::LoadCells& cells = rig.robot.load_cells();
  if (auto s = cells.start_stream(); !s) return s.error();
  if (auto s = rig.stage.start_move_to(to_S_m, feed_mm_per_min); !s) return s.error();

  const auto arrive = [&](const devices::StampedLoadCellReading& r) {
    StreamedReading a;
    a.acted = r.acted;
    a.tau_N = r.tau_n();
    a.wrench = sense(a.tau_N);
    out.readings.push_back(a);
    return a.wrench.force_B().norm();
  };
  auto next_report = rig.clock.now() + options.report_period;
  std::optional<std::chrono::nanoseconds> predicted_end;
  if (options.stage) {
    // The poll grid shifted so that one poll falls just after the predicted end, the first
    // between a half and one and a half periods from now.
    const std::chrono::nanoseconds period = options.report_period;
    predicted_end =
        rig.clock.now() + predicted_move_time(to_S_m - start.p_SO_S, feed_mm_per_min, *options.stage);
    const std::chrono::nanoseconds until_poll = *predicted_end + kEndMargin - rig.clock.now();
    if (period.count() > 0) {
      std::chrono::nanoseconds first = until_poll % period;
      if (first < period / 2) first += period;
      next_report = rig.clock.now() + first;
    }
  }
  std::chrono::nanoseconds unchanged{0};
  bool moving = true;
  while (moving) {
    if (stop && stop()) {
      out.stopped = true;
      if (auto h = rig.stage.halt(); !h) return h.error();
      break;
    }
    auto r = cells.next_reading();
    if (!r) {
      const DeviceErrorKind kind = r.error().kind;
      if (kind == DeviceErrorKind::kInterrupted || kind == DeviceErrorKind::kSaturated) {
        if (kind == DeviceErrorKind::kSaturated)
          out.saturation = r.error();
        else
          out.stopped = true;
        if (auto h = rig.stage.halt(); !h) return h.error();
        break;
      }
      (void)rig.stage.halt();  // the load-cell failure is the error to report
      return r.error();
    }
    const double force_N = arrive(*r);
    out.peak_force_N = std::max(out.peak_force_N, force_N);
    if (force_N > options.safety_force_limit_N) {
      out.over_limit = true;
      if (auto h = rig.stage.halt(); !h) return h.error();
      break;
    }
    if (rig.clock.now() < next_report) continue;
    next_report = rig.clock.now() + options.report_period;
    auto rep = rig.stage.report();
    if (!rep) {
      (void)rig.stage.halt();
      return rep.error();
    }
    if (rep->motion == StageReport::Motion::kAlarm)
      return devices::make_error(DeviceErrorKind::kAlarm, "stage", "alarm during a streamed move");
    const bool still = rep->motion == StageReport::Motion::kIdle;
    if (rep->p_SO_S == out.reports.back().p_SO_S && !still && rep->motion != StageReport::Motion::kHeld) {
      unchanged += options.report_period;
      if (unchanged >= options.stall_timeout) {
        (void)rig.stage.halt();
        return devices::make_error(DeviceErrorKind::kTimeout, "stage",
                                   fmt::format("no progress during a streamed move for {} s",
                                               std::chrono::duration<double>(unchanged).count()));
      }
    } else {
      unchanged = std::chrono::nanoseconds::zero();
    }
    out.track.add(rep->time, rep->p_SO_S, still);
    out.reports.push_back(*rep);
    moving = !still;
  }
  if (moving) {
    // Halted: where it stopped ends the track.
    auto rep = rig.stage.report();
    if (!rep) return rep.error();
    out.track.add(rep->time, rep->p_SO_S, true);
    out.reports.push_back(*rep);
  } else {
    // The readings of the last stretch are still on their way (the board's latency): those up to
    // the predicted end are the last that show the stage moving, when it ended as predicted (its
    // last report moving came before that end; after a hold it came later, and so did the end).
    const std::size_t n = out.reports.size();
    const bool as_predicted = predicted_end && n >= 2 && out.reports[n - 2].time <= *predicted_end;
    const std::chrono::nanoseconds covered =
        as_predicted ? std::min(*predicted_end, out.track.last_time()) : out.track.last_time();
    while (out.readings.empty() || out.readings.back().acted < covered) {
      auto r = cells.next_reading();
      if (!r) return r.error();
      arrive(*r);
    }
  }
  return out;
}

}  // namespace palp::scan
