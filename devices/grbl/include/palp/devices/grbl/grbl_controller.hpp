#pragma once
// Driver for one GRBL 1.1 controller: motion, holds, halts and the emergency stop, over the
// link that speaks the bytes (grbl_link.hpp: the connect handshake, '?' and its report,
// command answers, character-counting streaming, pushes, alarms and resets). Used for the XYZ
// stage (GrblStage) and for the robot's actuation unit (GrblActuationUnit). Works against real
// GRBL 1.1 firmware and the simulator's emulator alike.
//
// What goes on the wire from here, on top of the link's (simulated emulators must accept
// exactly this):
//   move_to:      "G90 G53 G1 X.. Y.. Z.. F.."   (absolute, machine coordinates = MPos)
//   move_by:      "G91 G1 X.. Y.. Z.. F.."       (relative)
//   completion:   SyncMode::kDwell: "G4 P0" and wait for its ok (the ok comes once the
//                 planner has drained), with '?' every poll period meanwhile;
//                 SyncMode::kPoll: clock.sleep_for(poll period) then '?' and read "<...>"
//                 until Idle (never faster than 5 Hz).
//   home: "$H"; unlock: "$X"; jog: "$J=G91 X.. F.."; jog cancel 0x85; feed hold '!';
//   resume '~'; emergency stop 0x18.
// Numbers have 3 decimals. A move is waited for as long as it progresses: the reports
// show the position changing, or a hold (the operator's decision). It times out only when
// the position stays put outside a hold for stall_timeout, or when '?' goes unanswered for
// status_timeout; a timeout leaves the controller as it is (no reset). Stall time is
// counted in poll periods, so it holds for real links and scripted ones alike.
// Holds are counted from every report, polled or pushed (holds_seen, HoldObserver). With a
// stop request set, a held move is abandoned once the hold is complete (Hold:0): 0x18
// then, which GRBL 1.1 takes without an alarm and without losing the position when no step
// is being generated (mc_reset), and the move ends with kInterrupted.
//
// An alarm or an unexpected reset ends the call that meets it, whatever it waits for
// (GrblLink::take_interruption): kAlarm with GRBL's code, or kProtocol with the position lost.
//
// An emergency request (set_emergency_request) is checked before every read of the controller's
// answers, so within a poll period of any wait (a move, its completion, a command's ok): 0x18
// then and there, the stage stops dead, and the call ends with kPositionLost (the position
// stays lost until home()). One reset per request: later moves fail with kPositionLost.
//
// Threading: not thread-safe; one owner calls it. emergency_stop() may be called from
// the same thread only; another thread (a signal handler, the console's requests) sets the
// emergency request flag, which the owner acts on.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "palp/devices/clock.hpp"
#include "palp/devices/grbl/grbl_link.hpp"
#include "palp/devices/grbl/grbl_protocol.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/transport.hpp"

namespace palp::devices::grbl {

// How a move's completion is awaited.
enum class SyncMode { kDwell, kPoll };
// Where the reachable machine coordinates lie for travel $13x = T:
//   kPositive [0, T] (HOMING_FORCE_SET_ORIGIN, the simulated stage), kNegative [-T, 0]
//   (GRBL's default after homing), kCentered [-T/2, T/2] (the simulated actuators).
enum class TravelSpan { kPositive, kNegative, kCentered };

struct GrblControllerOptions {
  std::string device = "stage";  // name in errors
  BootAlarmPolicy boot_alarm = BootAlarmPolicy::kUnlock;
  SyncMode sync = SyncMode::kDwell;
  TravelSpan travel_span = TravelSpan::kPositive;
  bool check_limits = true;  // refuse out-of-travel targets (kLimit)
  // Soft reset (0x18) on connect even if the controller answers '?': aborts its job.
  bool reset_on_connect = false;
  // A stop request (set_stop_request) during a move presses feed hold; the move is given up
  // at Hold:0 with the position kept (kInterrupted). Off: the move runs to its end first.
  bool hold_on_stop = false;
  std::chrono::milliseconds reset_timeout{3000};    // banner after 0x18
  std::chrono::milliseconds command_timeout{2000};  // ok/error for a non-motion line
  std::chrono::milliseconds status_timeout{1000};   // report after '?': else not answering
  std::chrono::milliseconds poll_period{200};       // status polls while moving; >= 200 ms (5 Hz)
  // A move times out when its position stays unchanged outside a hold this long.
  std::chrono::milliseconds stall_timeout{2000};
  std::chrono::milliseconds homing_timeout{60000};
};

// Per-axis target; unset axes are not moved.
struct AxisTargets {
  std::optional<double> x_mm, y_mm, z_mm;
  std::optional<double>& operator[](int axis) { return axis == 0 ? x_mm : (axis == 1 ? y_mm : z_mm); }
  const std::optional<double>& operator[](int axis) const {
    return axis == 0 ? x_mm : (axis == 1 ? y_mm : z_mm);
  }
  bool empty() const { return !x_mm && !y_mm && !z_mm; }
  static AxisTargets all(const AxisValues& v) { return {v[0], v[1], v[2]}; }
};

class GrblController {
 public:
  GrblController(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
                 GrblControllerOptions options = {});
  ~GrblController();
  GrblController(const GrblController&) = delete;
  GrblController& operator=(const GrblController&) = delete;

  // '?' (or, per reset_on_connect or without a report, soft reset and banner), boot-alarm
  // policy, `$$`. Tolerates error:7, settings dumps and unknown pushes at boot. kTimeout
  // (no report and no banner), kAlarm (policy kRefuse), kProtocol (not GRBL 1.1, e.g. a
  // 0.9 banner or report).
  Status connect();
  const GrblSettings& settings() const { return link_.settings(); }
  const std::string& banner() const { return link_.banner(); }
  const GrblControllerOptions& options() const { return options_; }
  // Reachable machine-coordinate range of an axis (from $13x and the TravelSpan).
  std::pair<double, double> travel_range_mm(int axis) const;

  // One '?' and its report.
  Expected<GrblSnapshot> status();
  // Machine position (MPos) in mm.
  Expected<AxisValues> position_mm();

  // Moves (G1 at `feed_mm_per_min`) and waits for completion. kLimit before sending if
  // a target is outside the travel or the feed is not positive (a feed above an axis'
  // $11x max rate is capped by GRBL itself);
  // kPositionLost after an emergency stop until homed; kDeviceError/kAlarm from GRBL;
  // kTimeout if the move stalls or the controller stops answering (header comment).
  // Throws invalid_argument for non-finite values.
  Status move_to(const AxisTargets& target_mm, double feed_mm_per_min);
  Status move_by(const AxisTargets& delta_mm, double feed_mm_per_min);
  // Sends the move (G1, absolute, machine coordinates) and returns once GRBL has taken it
  // into its planner (its ok), without waiting for the motion: for work done while the stage
  // moves (sliding palpation). The caller follows it with status() and, to end it early,
  // halt(). Refuses as move_to does before sending anything.
  Status start_move_to(const AxisTargets& target_mm, double feed_mm_per_min);
  // Ends the motion in progress at once and keeps the position: feed hold ('!'), status polls
  // (sleeping on the clock between them) until Hold:0, then a soft reset drops the rest of
  // the move. Ok when the stage stands still with its position kept; kPositionLost if the
  // controller reported it lost; kTimeout if the reports stop changing without reaching
  // Hold:0 for stall_timeout. Idle already: ok, nothing sent.
  Status halt();
  // Waits until the planner is empty (per SyncMode) while the motion progresses; kTimeout
  // when the position stays unchanged outside a hold for `stall_timeout`.
  Status wait_until_idle(std::chrono::nanoseconds stall_timeout);
  Status wait_until_idle() { return wait_until_idle(options_.stall_timeout); }

  // One line, simple mode: sends it and waits for its ok (error:N -> kDeviceError,
  // ALARM -> kAlarm). For `$x=val` setting writes and anything not streamed.
  Status send_command(std::string_view line, std::chrono::nanoseconds timeout);
  Status send_command(std::string_view line) { return send_command(line, options_.command_timeout); }
  // Several lines with character counting (<= 127 bytes unanswered in GRBL's buffer).
  // Stops sending at the first error:N, collects the answers of lines already sent, and
  // returns that error. Does not wait for motion to finish (call wait_until_idle).
  Status stream(const std::vector<std::string>& lines, std::chrono::nanoseconds timeout_per_line);

  // "$H" (kDeviceError code 5 if homing is disabled); clears position lost.
  Status home();
  // "$X": leaves alarm (position stays lost after an emergency stop).
  Status unlock();
  // "$J=G91 ..." relative jog at feed; returns once accepted (jogs run asynchronously).
  // error:15 (jog exceeds travel) -> kDeviceError code 15; limits also checked first.
  Status jog(const AxisTargets& delta_mm, double feed_mm_per_min);
  Status jog_cancel();
  Status feed_hold();
  Status resume();
  // Soft reset (0x18) now, then waits for the banner and a status report (which GRBL answers
  // only once it has handled the reset). The position is lost (kPositionLost for moves) until
  // home() succeeds.
  Status emergency_stop();
  bool position_lost() const { return link_.position_lost(); }

  // Holds (Hold or Door states) reported since connect(), each counted once.
  std::uint64_t holds_seen() const { return link_.holds_seen(); }
  // Held at the last report seen.
  bool held() const { return link_.held(); }
  // Told of each hold and its end; null: nobody. Must outlive its registration.
  void set_hold_observer(HoldObserver* observer) { link_.set_hold_observer(observer); }
  // While *stop is true, a move held at Hold:0 is abandoned (header comment). Null: never.
  void set_stop_request(const std::atomic<bool>* stop) { stop_ = stop; }
  // When *request becomes true, the wait in progress (or the next call that waits) sends the
  // soft reset at once and fails with kPositionLost (header comment). Null: never. Must
  // outlive its registration.
  void set_emergency_request(const std::atomic<bool>* request) { link_.set_emergency_request(request); }

  // Last report seen (from polling or any interleaved push), if any.
  const std::optional<GrblSnapshot>& last_snapshot() const { return link_.last_snapshot(); }
  const std::optional<AxisValues>& last_wco_mm() const { return link_.last_wco_mm(); }
  // Messages ([MSG:..]) and unknown lines seen, newest last (bounded history).
  const std::vector<std::string>& messages() const { return link_.messages(); }
  // Trapezoidal duration of a straight move of `distance_mm` at feed, with acceleration.
  static double move_duration_s(double distance_mm, double feed_mm_per_min, double accel_mm_per_s2);

  LineTransport& transport() { return link_.transport(); }
  Clock& clock() { return *clock_; }

 private:
  // One G1 move: absolute in machine coordinates (G90 G53) or relative (G91), then waits.
  Status move(const AxisTargets& words_mm, bool relative, double feed_mm_per_min);
  struct MoveLine {
    std::string line;
    AxisValues to_mm;
  };
  // The G-code line of a move and where it ends, after the checks done before sending.
  Expected<MoveLine> plan_move(const AxisTargets& words_mm, bool relative, double feed_mm_per_min);
  Status check_move(const AxisValues& to, const AxisTargets& moved, double feed_mm_per_min) const;
  // Where the axes are going: the last move's target while nothing has upset the controller
  // since (link upsets), else the reported position.
  Expected<AxisValues> start_of_next_move();
  // The ok of a motion line. GRBL parses no line while held, so a line sent during a hold
  // is answered only after cycle start: it asks '?' every poll period, waits on while the
  // reports show a hold (a stop gives the move up at Hold:0), else times out after
  // command_timeout.
  Status await_motion_ok(std::string_view line);
  // The dwell's ok, with a '?' every poll period while it is outstanding.
  Status await_dwell(std::chrono::nanoseconds stall_timeout);
  // One status report judged for progress: counts polls with an unchanged position
  // outside a hold into `stalled_polls`; kTimeout once they reach `stall_timeout`,
  // kAlarm in alarm.
  Status judge_progress(const GrblSnapshot& s, std::optional<AxisValues>& last_mm, int& stalled_polls,
                        std::chrono::nanoseconds stall_timeout);
  DeviceError err(DeviceErrorKind kind, std::string message, int code = 0) const;
  bool stop_requested() const { return stop_ && stop_->load(); }
  Status hold_if_stop_requested();
  // Drops the motion held at Hold:0 (GrblLink::reset_held_motion), keeping the position
  // unless the controller reports it lost.
  Status drop_held_motion();
  // Cancels a move held at Hold:0 (drop_held_motion) and returns kInterrupted.
  Status abandon_held_move();

  GrblControllerOptions options_;
  GrblLink link_;
  std::shared_ptr<Clock> clock_;
  std::optional<AxisValues> commanded_mm_;  // last target, used when status is unavailable
  std::uint64_t commanded_upsets_ = 0;      // link upsets when commanded_mm_ was set
  bool stop_hold_sent_ = false;             // hold_on_stop: this move's feed hold went out
  const std::atomic<bool>* stop_ = nullptr;
};

}  // namespace palp::devices::grbl
