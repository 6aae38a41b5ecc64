#pragma once
// Motion of a three-axis GRBL machine (the XYZ stage, or the robot's actuation unit), as a
// function of simulated time. Not thread-safe by itself: World serialises access.
//
// Model:
// - each queued line is a straight block from rest to rest with a trapezoidal speed profile
//   along the path (GRBL blends junctions; we stop at each block, which is conservative
//   for timing and exact for 1 mm raster steps). The block's speed is min(feed, per-axis max
//   rates scaled to the direction), its acceleration min over axes of a_i / |u_i|;
// - blocks run back to back; a dwell is a block that does not move;
// - feed hold decelerates along the path at the block's acceleration and keeps the rest
//   queued; resume replans the remainder from rest. A hold while idle holds at once
//   (Hold:0): nothing queued starts until resume. Resume is refused while decelerating;
// - feed and rapid overrides (percent) scale the cruise speed of feed and rapid blocks
//   (jogs and homing ignore them, as GRBL's planner does); a feed block never exceeds the
//   axes' max rates. A change replans the running block from where it is at the new speed
//   (the speed steps to the new one when lower), then the blocks after it: the path and the
//   end points stay, only the timing changes;
// - AxesConfig::motion_time_scale k slows all motion down k times (speeds / k,
//   accelerations / k^2), as a controller slower than its settings;
// - homing moves all axes to home_mm at the homing feed, then the machine is homed;
// - a target outside travel with soft limits on: the queue is flushed, motion stops where it
//   is, ALARM:2 (position kept). A jog outside travel is refused (error:15), no alarm;
// - an injected alarm (schedule_alarm) stops motion dead at a chosen fraction of a chosen
//   move, with its code; position_lost() (needs homing, like a hard limit);
// - soft reset while moving: ALARM:3, position lost; while idle: nothing changes.
// All times are simulated times (Clock::Duration since the clock's epoch). Queries at a
// time before the last command are answered for the time of the last command; queries
// never change the state, so the result does not depend on how often one asks.

#include <cstddef>
#include <deque>
#include <optional>

#include <Eigen/Core>

#include "palp/devices/clock.hpp"
#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

using Duration = Clock::Duration;

// GRBL states the model can be in (Door, Check, Sleep are the emulator's business).
enum class StageState { kIdle, kRun, kHold, kJog, kHome, kAlarm };
const char* to_string(StageState state);  // "Idle", "Run", "Hold", "Jog", "Home", "Alarm"

enum class MoveKind { kFeed, kRapid, kJog };

enum class MoveResult {
  kQueued,
  kSoftLimitAlarm,  // target outside travel: ALARM:2 raised (feed / rapid)
  kJogOutOfTravel,  // jog target outside travel: refused, answer error:15
  kLocked,          // in alarm: the emulator answers error:9
  kBadFeed,         // feed <= 0 or not finite for a feed/jog move (error:22 in GRBL)
};

// An injected alarm: fires when the `move_index`-th motion block started after scheduling
// (0 = the next one, or the one running now) has covered `fraction` of its length.
struct AlarmFault {
  int code = 1;  // ALARM:N reported
  int move_index = 0;
  double fraction = 0.5;      // in [0, 1]
  bool position_lost = true;  // hard-limit-like: needs homing afterwards
};

struct StageStatus {
  StageState state = StageState::kIdle;
  bool hold_complete = false;                             // Hold:0 (stopped) vs Hold:1 (decelerating)
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // MPos
  Eigen::Vector3d velocity_mm_per_s = Eigen::Vector3d::Zero();
  double feed_mm_per_min = 0.0;    // current speed along the path
  std::size_t planned_blocks = 0;  // blocks not finished, running one included
  int alarm_code = 0;              // when state == kAlarm
  bool position_lost = false;
  bool homed = false;
};

class StageModel {
 public:
  StageModel(AxesConfig config, std::string name);  // validates (ConfigError "<name>.<key>")

  // --- commands at simulated time t (t is non-decreasing across calls) -------------------
  // feed_mm_per_min is ignored for kRapid (max rates).
  MoveResult queue_move(Duration t, const Eigen::Vector3d& target_mm, double feed_mm_per_min, MoveKind kind);
  void queue_dwell(Duration t, Duration dwell);
  void feed_hold(Duration t);
  void resume(Duration t);  // cycle start once the hold is complete; no-op otherwise
  // Feed override in [10, 200] %, rapid override in {25, 50, 100} % (clamped).
  void set_overrides(Duration t, int feed_percent, int rapid_percent);
  int feed_override() const { return feed_override_; }
  int rapid_override() const { return rapid_override_; }
  void jog_cancel(Duration t);  // decelerate and flush all jog blocks
  MoveResult home(Duration t);  // clears an alarm, starts homing (kLocked never)
  void unlock(Duration t);      // $X: clears the alarm, position stays (maybe lost)
  void soft_reset(Duration t);  // stop dead, flush; ALARM:3 + position lost if moving
  void raise_alarm(Duration t, int code, bool position_lost);  // now, stops dead
  void schedule_alarm(Duration t, const AlarmFault& fault);

  // --- queries (do not change state) ------------------------------------------------------
  StageStatus status(Duration t) const;
  Eigen::Vector3d position_mm(Duration t) const;
  Eigen::Vector3d velocity_mm_per_s(Duration t) const;
  // Time at which all queued motion ends (planner drained, or the scheduled alarm fires);
  // t itself when idle. Infinite (Duration::max()) while held.
  Duration motion_end_time(Duration t) const;
  // The alarm that fired in (since, t]: code and time, for the emulator's ALARM:N push.
  struct AlarmEvent {
    int code = 0;
    Duration time{0};
    unsigned serial = 0;  // increases with every alarm, so each is reported once
  };
  std::optional<AlarmEvent> alarm_event(Duration t) const;

  const AxesConfig& config() const { return config_; }
  const std::string& name() const { return name_; }
  // Time to run a block from rest to rest (for planners and tests).
  Duration block_duration(const Eigen::Vector3d& from_mm, const Eigen::Vector3d& to_mm,
                          double feed_mm_per_min, MoveKind kind) const;

 private:
  struct Block {
    enum class Type { kMove, kDwell, kHome } type = Type::kMove;
    MoveKind kind = MoveKind::kFeed;
    Eigen::Vector3d start_mm = Eigen::Vector3d::Zero();
    Eigen::Vector3d target_mm = Eigen::Vector3d::Zero();
    double speed_mm_per_s = 0.0;      // cruise speed limit (overrides applied)
    double nominal_mm_per_s = 0.0;    // cruise speed before overrides
    double rapid_cap_mm_per_s = 0.0;  // max-rate limit along the direction
    bool decelerating = false;        // a hold's stopping ramp: overrides leave it alone
    double accel_mm_per_s2 = 0.0;
    Duration dwell{0};
    bool scheduled = false;  // t0 valid (not waiting behind a hold)
    Duration t0{0};
    double v0_mm_per_s = 0.0;          // initial speed (non-zero only for a hold's deceleration)
    std::optional<double> fault_s_mm;  // armed injected alarm at this path length
    int fault_code = 0;
    bool fault_position_lost = false;
  };
  struct Fault {
    Duration time{0};
    const Block* block = nullptr;
  };

  void retire(Duration t);
  void stop_dead(Duration t);
  void latch_alarm(Duration t, int code, bool position_lost);
  void schedule_from(Duration t);  // time unscheduled blocks back to back, from t at the earliest
  void bind_fault(Block& b, const AlarmFault& f, Duration t) const;
  const Block* active_block(Duration t) const;
  std::optional<Fault> first_fault() const;
  Duration scheduled_end() const;  // end of the last scheduled block (or last command)
  Eigen::Vector3d queue_end_mm() const;
  bool inside_travel(const Eigen::Vector3d& p_mm) const;
  void limits_for(const Eigen::Vector3d& unit_dir, double& max_speed_mm_per_s, double& accel_mm_per_s2) const;
  double feed_speed(double feed_mm_per_min) const;  // mm/s, the time scale applied
  double effective_speed(const Block& b) const;     // cruise speed with the overrides

  AxesConfig config_;
  std::string name_;
  Eigen::Vector3d rest_mm_ = Eigen::Vector3d::Zero();  // position when no block is active
  std::deque<Block> blocks_;
  Duration last_command_{0};
  bool held_ = false;
  int feed_override_ = 100;
  int rapid_override_ = 100;
  int alarm_code_ = 0;  // latched alarm
  Duration alarm_time_{0};
  unsigned alarm_serial_ = 0;
  bool position_lost_ = false;
  bool homed_ = false;
  std::deque<AlarmFault> pending_faults_;  // move_index counted from the next queued block
};

}  // namespace palp::devices::sim
