#include "palp/mapping/scan/probe/streamed_move.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace palp::scan {

using devices::DeviceErrorKind;
using devices::Expected;
using devices::StageReport;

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
    // The readings of the last stretch are still on their way (the board's latency).
    while (out.readings.empty() || out.readings.back().acted < out.track.last_time()) {
      auto r = cells.next_reading();
      if (!r) return r.error();
      arrive(*r);
    }
  }
  return out;
}

}  // namespace palp::scan
