#pragma once
// The XYZ stage capability: what a scan needs of the stage carrying the sample, whatever
// controller family drives it. Positions are p_SO_S in the stage frame S
// (core/notation.hpp), in metres; feeds keep their unit suffix (mm/min), as controllers
// and scan configurations state them. GrblStage (grbl_stage.hpp) implements it for GRBL 1.1.
//
// Device failures come back as Expected/Status (device_error.hpp): kLimit for a target
// outside travel_m() or a feed that is not positive (refused before anything moves),
// kPositionLost after an emergency stop until homed, kTimeout, kDisconnected, ...
//
// Feed hold: the operator's (a button, or '!' from another sender) is theirs to end with
// cycle start. A move waits through it however long it lasts; holds_seen() and a
// HoldObserver let the caller tell that one came (to pause its own work, or measure again
// what the hold interrupted). With a stop request set, a move held by the operator is
// abandoned once the stage stands still: the rest of the move is cancelled, the position
// kept, and the move ends with kInterrupted.
//
// Threading: not thread-safe; one owner calls it.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <utility>

#include "palp/core/types.hpp"
#include "palp/devices/device_error.hpp"

namespace palp::devices {

// Told of feed holds as the controller reports them, from inside the Positioner's calls (a
// move waiting through a hold, a status query). It must not call back into the Positioner.
class HoldObserver {
 public:
  virtual ~HoldObserver() = default;
  // The controller reported a hold (true) or its end (false).
  virtual void on_hold_changed(bool held) = 0;
};

// What the stage reported at one instant, for following a move while it runs.
struct StageReport {
  enum class Motion { kIdle, kMoving, kHeld, kAlarm, kOther };
  Motion motion = Motion::kIdle;
  core::Vector3 p_SO_S = core::Vector3::Zero();  // metres, frame S
  // Rig clock (devices/clock.hpp) midway between the request and the reply: the instant
  // the position was most likely sampled.
  std::chrono::nanoseconds time{0};
};

class Positioner {
 public:
  virtual ~Positioner() = default;

  // Brings the controller to a state that accepts motion (the implementation's boot
  // policy decides what to do with a controller locked in alarm).
  virtual Status connect() = 0;
  // p_SO_S: the stage's position in metres.
  virtual Expected<core::Vector3> position_m() = 0;
  // Absolute move of all three axes to p_S_m (metres, frame S); waits until done.
  virtual Status move_to(const core::Vector3& p_S_m, double feed_mm_per_min) = 0;
  // Relative move by d_S_m (metres); axes with a zero component do not move. Waits until done.
  virtual Status move_by(const core::Vector3& d_S_m, double feed_mm_per_min) = 0;
  // Absolute move to p_S_m that returns once the controller has accepted it, while it
  // runs: the caller follows it with report() and may end it early with halt(). Refused
  // before anything moves as move_to is.
  virtual Status start_move_to(const core::Vector3& p_S_m, double feed_mm_per_min) = 0;
  // The controller's state and position now, stamped with the rig clock.
  virtual Expected<StageReport> report() = 0;
  // Stops the motion in progress as fast as the axes decelerate, keeps the position and
  // drops the rest of the move (a safety stop that needs no homing after it).
  virtual Status halt() = 0;
  // Reachable range per axis in metres: {min, max}.
  virtual std::pair<core::Vector3, core::Vector3> travel_m() const = 0;
  // Fastest feed per axis (X, Y, Z) in mm/min; a faster request is capped to it.
  virtual core::Vector3 max_rate_mm_per_min() const = 0;

  // Pauses motion in progress (decelerating, position kept) and continues it.
  virtual Status feed_hold() = 0;
  virtual Status resume() = 0;
  // Runs the homing cycle; re-establishes a lost position.
  virtual Status home() = 0;
  // Leaves an alarm state; the position is trusted as it is.
  virtual Status unlock() = 0;
  // Stops at once; the position is lost until home().
  virtual Status emergency_stop() = 0;

  // Holds the controller has reported since connect(), each counted once however long it lasts.
  virtual std::uint64_t holds_seen() const = 0;
  // Asks the controller now whether it is held (a hold of a stage standing still shows only
  // when asked); a new hold seen here counts in holds_seen() and reaches the observer.
  virtual Expected<bool> poll_hold() = 0;
  // Null: nobody is told. The observer must outlive its registration.
  virtual void set_hold_observer(HoldObserver* observer) = 0;
  // While *stop is true, a held move is abandoned (header comment). Null: never. Must
  // outlive its registration.
  virtual void set_stop_request(const std::atomic<bool>* stop) = 0;
  // When *request becomes true (from any thread), the call in progress stops the stage at once,
  // as emergency_stop() does, and fails with kPositionLost; so does the next call that moves.
  // Null: never. Must outlive its registration.
  virtual void set_emergency_request(const std::atomic<bool>* request) = 0;
};

}  // namespace palp::devices
