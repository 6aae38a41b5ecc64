#pragma once
// A stage move during which the load cells stream: what a sliding line and an indentation
// stroke share. The move is started (Positioner::start_move_to), every reading is sensed as it
// arrives (stamped with the time its force acted: arrival minus the board's latency), and the
// stage's status is asked every report_period (GRBL '?', at most 10 Hz) until it reports
// standing still at the end; the reports make the stage's path (StageTrack), on which each
// reading is placed by its time afterwards.
//
// Safety: a reading whose force is over the limit halts the stage at once (Positioner::halt:
// feed hold, the rest of the move dropped, position kept) and ends the move with over_limit; a
// stop request halts it the same way (stopped). The deadline never fires while the stage
// reports progress: kTimeout when its reports stay unchanged for stall_timeout while it should
// be moving.
//
// With the stage's rates and accelerations (options.stage) the polls keep their period but are
// timed so that one falls kEndMargin after the end a trapezoidal profile predicts (GRBL's own
// planner: the feed and the acceleration capped by each axis' limits along the direction): the
// end is seen about 60 ms sooner on average than on a grid from the start, 5 s over the paper
// phantom's 81 lines. A move that takes longer is seen one period later, as without them. The
// sliding lines use it: they brake over 4 mm (0.2 s at 40 mm/s and 200 mm/s^2), which the
// track's cubic follows between a report while braking and the one standing at the end. An
// indentation stroke does not: it stops within 12 ms from 70 mm/min, so the last report, 15 ms
// after the end, would make the cubic brake over the whole period before it and place the
// stroke's deepest readings 0.01 mm short (the stiffness of 30 kPa silicone read 4 % high).

#include <atomic>
#include <chrono>
#include <functional>
#include <optional>
#include <vector>

#include "palp/core/force_sensor.hpp"
#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/mapping/rig/rig.hpp"
#include "palp/mapping/rig/rig_config.hpp"
#include "palp/mapping/scan/probe/stage_track.hpp"

namespace palp::scan {

// After the predicted end, the poll that should see the stage standing: the reply's own half
// round trip and the controller's few milliseconds from "ok" to its first step.
inline constexpr std::chrono::milliseconds kEndMargin{15};

struct StreamedMoveOptions {
  std::chrono::nanoseconds report_period = std::chrono::milliseconds(100);
  std::chrono::nanoseconds stall_timeout = std::chrono::seconds(2);
  double safety_force_limit_N = 5.0;
  std::optional<rig::StageLimits> stage;  // times the polls to the predicted end (header comment)
};

// The time a straight move of `distance_S_m` from rest to rest takes at `feed_mm_per_min` on a
// stage of `limits`, as GRBL plans it (header comment); zero for no distance.
std::chrono::nanoseconds predicted_move_time(const core::Vector3& distance_S_m, double feed_mm_per_min,
                                             const rig::StageLimits& limits);

struct StreamedReading {
  std::chrono::nanoseconds acted{0};            // when its force acted (rig clock)
  core::Vector3 tau_N = core::Vector3::Zero();  // actuation forces (calibrated)
  core::SensedWrench wrench;                    // as the caller's sense() made it
};

struct StreamedMoveOutcome {
  std::vector<StreamedReading> readings;  // every reading that arrived, in time order
  std::vector<devices::StageReport> reports;
  StageTrack track;         // the stage's path, first report to last
  bool over_limit = false;  // halted by the force limit
  bool stopped = false;     // halted by the stop request
  // A load cell read at its range limit: halted, and this is the load cells' report of it.
  std::optional<devices::DeviceError> saturation;
  double peak_force_N = 0.0;
  // The readings whose force acted while the stage was on its track (between the first and the
  // last report), in order.
  template <typename F>
  void for_each_on_track(F&& f) const {
    for (const StreamedReading& r : readings)
      if (r.acted >= track.first_time() && r.acted <= track.last_time()) f(r);
  }
};

using SenseTau = std::function<core::SensedWrench(const core::Vector3& tau_N)>;

// Moves the stage from `start` (its report just before) to `to_S_m` at `feed_mm_per_min` while
// the load cells stream; `stop` (may be empty) is asked between readings. Device failures come
// back as the error, the stage halted first where it still answers.
devices::Expected<StreamedMoveOutcome> streamed_move(rig::Rig& rig, const devices::StageReport& start,
                                                     const core::Vector3& to_S_m, double feed_mm_per_min,
                                                     const SenseTau& sense,
                                                     const StreamedMoveOptions& options,
                                                     const std::function<bool()>& stop);

}  // namespace palp::scan
