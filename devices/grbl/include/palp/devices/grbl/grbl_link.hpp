#pragma once
// The byte side of one GRBL 1.1 controller over a LineTransport: what is written, how answers
// are paired with the lines that asked for them, and what the controller says on its own. The
// controller (grbl_controller.hpp) builds motion on it; nothing else talks to the transport.
//
// What goes on the wire from here (simulated emulators must accept exactly this):
//   connect:   '?' and its report: the state is learnt without touching the controller (a
//              banner read on the way means it has just booted, e.g. a board that resets when
//              its port opens). 0x18 and the "Grbl 1.1x [...]" banner only when asked
//              (reset_on_connect) or when '?' gets no report; then "$X" or "$H" per boot-alarm
//              policy if the controller is locked; then "$$" (deferred to the first motion
//              while the controller runs or holds: GRBL refuses it then).
//   status:    '?' -> "<...>".
//   commands:  one line, then its ok or error:N, with '?' every poll period while waiting:
//              the host build of GRBL reads the rest of a write only when the host writes
//              again, and a UGS-style sender polls anyway, so a late answer is seen, not timed
//              out.
//   streaming: character counting: lines go out while the unanswered ones fit GRBL's 127-byte
//              receive buffer.
//
// Pushes (status reports, ALARM:N, the banner, [MSG:..], $N=v) are handled as they are read,
// whatever the wait: reports update the last snapshot and the hold count, settings the
// settings, an alarm is kept until it is taken, a banner marks an unexpected reset.
// take_interruption() is the one place that turns a kept alarm or a reset into the error of
// the call that met it.
//
// An emergency request (set_emergency_request) is checked before every read of the
// controller's answers, so within a poll period of any wait: 0x18 then and there, and the call
// ends with kPositionLost (the position stays lost until home()).
//
// Threading: not thread-safe; one owner (the controller) calls it; another thread only sets
// the emergency request flag.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "palp/devices/grbl/grbl_protocol.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/transport.hpp"

namespace palp::devices::grbl {

// What connect() does when the controller comes up in alarm (homing enabled, or an
// alarm before the connection): send "$X", send "$H", or fail with kAlarm.
// kReport connects and leaves the alarm as it is, for commands that only look.
enum class BootAlarmPolicy { kUnlock, kHome, kRefuse, kReport };

// "unlock"|"home"|"refuse"|"report", throws invalid_argument.
BootAlarmPolicy parse_boot_alarm_policy(std::string_view text);

// The controller's options that concern the link (GrblControllerOptions holds them all).
struct GrblLinkOptions {
  std::string device = "stage";  // name in errors
  BootAlarmPolicy boot_alarm = BootAlarmPolicy::kUnlock;
  // Soft reset (0x18) on connect even if the controller answers '?': aborts its job.
  bool reset_on_connect = false;
  std::chrono::milliseconds reset_timeout{3000};    // banner after 0x18
  std::chrono::milliseconds command_timeout{2000};  // ok/error for a non-motion line
  std::chrono::milliseconds status_timeout{1000};   // report after '?': else not answering
  std::chrono::milliseconds poll_period{200};       // '?' while waiting; >= 200 ms (5 Hz)
  std::chrono::milliseconds homing_timeout{60000};
};

// One status snapshot with the machine position resolved (WPos + remembered WCO).
struct GrblSnapshot {
  GrblStatus status;
  AxisValues mpos_mm{0.0, 0.0, 0.0};
};

class GrblLink {
 public:
  GrblLink(std::unique_ptr<LineTransport> transport, GrblLinkOptions options);
  GrblLink(const GrblLink&) = delete;
  GrblLink& operator=(const GrblLink&) = delete;

  // The connect handshake (header comment). Tolerates error:7, settings dumps and unknown
  // pushes at boot. kTimeout (no report and no banner), kAlarm (policy kRefuse), kProtocol
  // (not GRBL 1.1, e.g. a 0.9 banner or report).
  Status connect();
  // `$$` unless already read since connect().
  Status ensure_settings();

  // One '?' and its report.
  Expected<GrblSnapshot> status();

  // One line, simple mode: sends it and waits for its ok (error:N -> kDeviceError,
  // ALARM -> kAlarm).
  Status send_command(std::string_view line, std::chrono::nanoseconds timeout);
  // The two halves of send_command, so that a move and its dwell can go out together:
  // writes the line unless an alarm is pending ("$X" and "$H" go out anyway: they leave it).
  Status send_line(std::string_view line);
  // Waits for the answer to `line`, asking '?' every poll period.
  Status await_ok(std::string_view line, std::chrono::nanoseconds timeout);
  // Several lines with character counting. Stops sending at the first error:N, collects the
  // answers of lines already sent, and returns that error.
  Status stream(const std::vector<std::string>& lines, std::chrono::nanoseconds timeout_per_line);

  // "$H" (kDeviceError code 5 if homing is disabled); clears position lost.
  Status home();
  // "$X": leaves alarm (position stays lost after an emergency stop).
  Status unlock();
  // A real-time byte ('?', '!', '~', 0x85, ...), relabelled with this device on failure.
  Status write_realtime(std::uint8_t byte);
  // Soft reset (0x18) now, then waits for the banner and a status report (which GRBL answers
  // only once it has handled the reset). The position is lost until home() succeeds.
  Status emergency_stop();
  // Soft reset and banner for motion held at Hold:0, which GRBL takes without an alarm and
  // without losing the position; an alarm anyway marks the position lost.
  Status reset_held_motion();

  // Reads one line within `timeout` and handles pushes: the classified answer (ok/error) if
  // the line was one, else nullopt with the push handled. Checks the emergency request first.
  Expected<std::optional<GrblLine>> read_and_dispatch(std::chrono::nanoseconds timeout);

  // Where a call meets what the controller did on its own, which decides what is still
  // owed to it and what the error says.
  enum class Moment {
    kBeforeSending,    // nothing of the call is in GRBL yet: a pending alarm refuses it
    kAwaitingAnswer,   // lines are in GRBL: an alarm flushed them, a banner reset it
    kFollowingMotion,  // the motion is GRBL's now: an alarm ended it
  };
  // The one place that turns a pending ALARM:N (taken: it is reported once) or an unexpected
  // reset banner into the call's error; ok if neither came. `what`: the line, or what the call
  // was doing, for the message.
  Status take_interruption(Moment moment, std::string_view what);
  bool alarm_pending() const { return pending_alarm_.has_value(); }
  // The pending alarm, taken, as a kAlarm error with `context`.
  DeviceError take_alarm(std::string_view context);

  // True once per raising of the emergency request (re-armed when it is lowered).
  bool take_emergency_request();
  // The emergency stop an emergency request asks for, from inside `during`: kPositionLost.
  DeviceError emergency_abort(std::string_view during);
  void set_emergency_request(const std::atomic<bool>* request) { emergency_ = request; }

  const GrblSettings& settings() const { return settings_; }
  const std::string& banner() const { return banner_; }
  bool position_lost() const { return position_lost_; }
  // Alarms and banners seen since construction: anything the host believed about where the
  // axes are going is void once this changes.
  std::uint64_t upsets_seen() const { return upsets_seen_; }
  // Status reports handled as pushes (while waiting for something else).
  std::size_t reports_seen() const { return reports_seen_; }
  std::uint64_t holds_seen() const { return holds_seen_; }
  bool held() const { return held_; }
  // A hold is over (the motion was dropped): tells the observer if it thought otherwise.
  void note_unheld() { set_held(false); }
  void set_hold_observer(HoldObserver* observer) { hold_observer_ = observer; }
  const std::optional<GrblSnapshot>& last_snapshot() const { return last_; }
  const std::optional<AxisValues>& last_wco_mm() const { return last_wco_; }
  const std::vector<std::string>& messages() const { return messages_; }
  const GrblLinkOptions& options() const { return options_; }

  DeviceError err(DeviceErrorKind kind, std::string message, int code = 0) const;
  // A transport or parser error, named after this controller's device.
  DeviceError relabel(DeviceError e) const;

  LineTransport& transport() { return *transport_; }

 private:
  Expected<std::optional<GrblLine>> read_asking(std::chrono::steady_clock::time_point deadline);
  // The report of '?', once more if a banner came first (a controller that has just
  // booted may have missed the first).
  Expected<GrblSnapshot> probe();
  Status wait_for_banner(std::chrono::nanoseconds timeout);
  Status read_settings();
  Status handle_boot_alarm();
  void note_push(const GrblLine& line, const std::string& text);
  // Every report goes through here: hold counting and the observer.
  void note_snapshot(const GrblSnapshot& snapshot);
  void set_held(bool held);
  int take_pending_alarm();

  std::unique_ptr<LineTransport> transport_;
  GrblLinkOptions options_;
  GrblSettings settings_;
  std::string banner_;
  std::string text_;  // the line last read
  std::optional<GrblSnapshot> last_;
  std::optional<AxisValues> last_wco_;
  std::optional<int> pending_alarm_;  // ALARM:N seen and not yet reported
  bool booted_locked_ = false;        // connect saw an alarm / '$X' message
  bool position_lost_ = false;
  bool reset_seen_ = false;  // a banner since the last line sent
  bool settings_read_ = false;
  std::uint64_t upsets_seen_ = 0;
  std::size_t reports_seen_ = 0;
  std::vector<std::string> messages_;
  std::uint64_t holds_seen_ = 0;
  bool held_ = false;
  HoldObserver* hold_observer_ = nullptr;
  const std::atomic<bool>* emergency_ = nullptr;
  bool emergency_handled_ = false;  // this raising of *emergency_ has had its reset
};

}  // namespace palp::devices::grbl
