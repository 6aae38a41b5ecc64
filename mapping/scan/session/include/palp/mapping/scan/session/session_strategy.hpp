#pragma once
// What a strategy is to the session core (session_core.hpp): the units of work it hands out (a
// point for raster and adaptive, point_strategy; a line for continuous, line_strategy) and what
// differs between them. The core owns the run around them: the stop check, the operator's pause,
// the hold watch, how a run ends and the scan's status, the retract on a short end.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/mapping/rig/rig.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
#include "palp/storage/records.hpp"
#include "palp/storage/repository.hpp"

namespace palp::scan {

// The run a strategy works in, set up by the core.
struct SessionRun {
  const ScanConfig& config;
  rig::Rig rig;
  storage::Repository& repository;
  std::int64_t scan_id;
  ScanStart& start;                    // the sequence of points (raster, adaptive)
  const core::Configuration& psi;      // start.psi, held by the robot (set before prepare())
  const std::atomic<bool>& stop;       // the operator's stop
  const std::atomic<bool>& hold_stop;  // set once a feed hold lasted longer than scan.max_hold_s
  ScanProgress& progress;              // what the listener is told; the core fills the clock and hold
  std::function<void(storage::EventLevel, const std::string& kind, const std::string& message)> log;
  std::function<void()> tell_progress;  // the progress changed: tell the listener
};

// How a strategy's step ended. Device failures come back as the error instead.
enum class StepEnd {
  kDone,         // go on
  kStopped,      // the stop request (or a hold too long) cut it short: done again on resume
  kSafetyAbort,  // the force limit with probe.on_safety_limit = "abort" (logged by the strategy)
  kNoSurface,    // nothing to run on (a continuous scan's registration found too few contacts)
};

class SessionStrategy {
 public:
  virtual ~SessionStrategy() = default;

  // Before the scan is marked running: what the scan has stored (its counts in the progress, the
  // "resume" event).
  virtual void resume(SessionRun& run) = 0;
  // Once the robot holds psi, before the first unit (continuous: the surface registration and the
  // baseline out of contact).
  virtual devices::Expected<StepEnd> prepare(SessionRun& run) = 0;
  // Picks the next unit of work; false when none is left.
  virtual bool next(SessionRun& run) = 0;
  // Runs the unit next() picked and stores what it measured (committed before the next one).
  virtual devices::Expected<StepEnd> run_unit(SessionRun& run) = 0;
  // After the last unit, before the scan is marked complete (continuous: the tip lifted clear).
  virtual devices::Status finish(SessionRun& run) = 0;
  // After finish, before the scan is marked complete: what the stored numbers need from all
  // its units (raster, adaptive: read again at the surface through their contacts,
  // stiffness_surface.hpp). Not for a run ended short: a resumed adaptive scan replays its
  // stored numbers into the planner, and must meet them as they were probed.
  virtual void conclude(SessionRun& /*run*/) {}

  // Takes the tip out of the sample: for the operator's pause, or as the run ends short.
  enum class Why { kPause, kEnd };
  virtual devices::Status retract(SessionRun& run, Why why) = 0;

  // The texts that differ: the "pause" event, the "retract" warning's tail after the error, the
  // "stop" event (`in_unit`: the stop cut a unit short), a note after the "hold" event when a hold
  // too long cut a unit short (empty: none), the "complete" event.
  virtual std::string paused_message() const = 0;
  virtual std::string retract_failed_message() const = 0;
  virtual std::string stopped_message(bool in_unit) const = 0;
  virtual std::string held_in_unit_note() const = 0;
  virtual std::string complete_message() const = 0;

  // The result's strategy-specific counts (total_samples, registration_s, failure).
  virtual void report(ScanResult& result) const = 0;
};

}  // namespace palp::scan
