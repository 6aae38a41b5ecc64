#pragma once
// A GRBL 1.1h controller as a host sees it through its serial port, byte for byte, driving
// a StageModel (the XYZ stage, or the robot's actuation unit whose X/Y/Z are q1..q3 in mm).
//
// What is emulated (gnea/grbl 1.1h protocol.c, system.c, gcode.c, report.c):
// - 127 usable bytes of receive buffer: bytes that do not fit are lost, as on the real
//   board; a line leaves the buffer when the parser takes it. Real-time bytes ('?', '!',
//   '~', 0x18, 0x80..0xff) never enter the buffer and act at once. Both '\r' and '\n' end
//   a line (so "\r\n" gives an extra `ok`, as real GRBL does).
// - one `ok` / `error:N` per line, empty lines included; whitespace and comments dropped,
//   lower case raised; more than 79 characters -> error:11.
// - `$`, `$$`, `$#`, `$G`, `$I`, `$N`, `$X`, `$H`, `$J=`, `$N=value`, `$RST=`;
//   G0 G1 G4 G17 G20 G21 G53 G54 G80 G90 G91 G94, M0-M2 M30 M3-M5 M7-M9, F N P S T X Y Z.
// - blocking lines: G4 answers once the planner has drained (plus P seconds), `$H` once
//   homing is done, a motion line waits while 15 blocks are planned. While blocked the
//   following lines wait in the receive buffer; real-time bytes still act.
// - banner "\r\nGrbl 1.1h ['$' for help]\r\n" on connect and after 0x18; boot locked in
//   Alarm when homing is enabled, with "[MSG:'$H'|'$X' to unlock]"; ALARM:3 when reset
//   while moving; ALARM:1/2 (hard/soft limit) halt everything except '?' and 0x18 until
//   a reset ("[MSG:Reset to continue]").
// - status "<State|MPos:x,y,z|Bf:b,r|FS:f,s|Pn:..|WCO:x,y,z|Ov:f,r,s>" with WCO and
//   Ov every 10th (idle) / 30th and 20th (busy) report (Ov in the next one after an
//   override changed), Bf when $10 has bit 1 set.
// - feed hold '!': Hold:1 while decelerating, Hold:0 once stopped (at once when idle); while
//   held no line is parsed (protocol_exec_rt_suspend), so a G4 or a full planner answers
//   only after the resume. Cycle start '~' acts only at Hold:0 (ignored during Hold:1).
// - overrides: 0x90 feed 100 %, 0x91/0x92 +-10 %, 0x93/0x94 +-1 % (10..200 %); 0x95/0x96/0x97
//   rapid 100/50/25 %; 0x99..0x9D the same for the spindle (reported only, no spindle).
// - an operator pressing feed hold and cycle start (GrblFaults::hold_match and friends). On
//   an instant clock the clock stops at each press until the host has asked '?' and sends
//   again, so a host polling while it waits sees the hold and its end at their times, as it
//   would on a real controller.
//
// Motion goes through the World (thread-safe) for one Unit; time is the World's clock.
// With an instant clock, a line that waits for motion (G4, $H, full planner) advances the
// clock to the moment it can go on ("finishes a move when asked for completion"); with
// real-time or scaled clocks the owner calls advance() at next_event() (or whenever).
// The emulator never sleeps and owns no thread. Not thread-safe: the owner serialises
// every call.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "palp/devices/sim/fault_injection.hpp"
#include "palp/devices/sim/world.hpp"

namespace palp::devices::sim {

struct GrblEmulatorOptions {
  int status_mask = 1;  // $10 at power-up (bit 0: MPos, bit 1: Bf field)
  // A fresh controller: "error:7" and "[MSG:Restoring defaults]" before the first banner.
  bool eeprom_restored_at_boot = false;
};

class GrblEmulator {
 public:
  static constexpr std::size_t kRxBufferUsable = 127;
  static constexpr std::size_t kPlannerBlocks = 15;
  static constexpr std::size_t kLineMax = 79;

  // Power-up. `world` must outlive the emulator.
  GrblEmulator(World& world, Unit unit, GrblEmulatorOptions options = {});

  // A host opened the port: partial input and undelivered output are discarded and the
  // banner printed; the controller's state (position, settings, alarm) is kept.
  void connect();
  // The host went away: buffered input and a pending answer are lost, motion goes on.
  void disconnect();
  // Bytes from the host, in arrival order.
  void receive(std::string_view bytes);
  // Catches up with the clock: reports alarms that fired, finishes blocked lines whose
  // condition holds, runs the lines waiting behind them.
  void advance();

  // The earliest simulated time at which advance() has something to do by itself
  // (nullopt: nothing pending, or only a real-time byte / reset can unblock it).
  std::optional<Duration> next_event() const;
  // The oldest line waits for motion (G4, $H, full planner).
  bool waiting_for_motion() const { return blocked_ != Block::kNone; }

  // Output produced since the last call.
  bool has_output() const { return !out_.empty(); }
  std::string take_output();
  // A fault asks for the connection to be dropped now; returns true once per request.
  bool take_disconnect_request();

  GrblFaults& faults() { return faults_; }
  const GrblFaults& faults() const { return faults_; }
  // Replaces the faults; arms alarm_on_move against the machine now.
  void set_faults(GrblFaults faults);

  // Introspection for tests.
  Unit unit() const { return unit_; }
  std::size_t rx_buffered() const { return rx_.size(); }
  std::size_t rx_dropped() const { return rx_dropped_; }
  bool critical_halt() const { return critical_; }
  const std::map<int, double>& settings() const { return settings_; }

 private:
  enum class Block { kNone, kDwell, kHoming, kPlannerFull };
  struct ParserState {
    int motion = 0;                                         // 0 = G0, 1 = G1, 80 = G80
    bool inches = false;                                    // G20
    bool relative = false;                                  // G91
    double feed_mm_per_min = 0;                             // F, always in mm/min (0 = not set yet)
    Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // last commanded target
  };
  struct PendingMove {
    Eigen::Vector3d target_mm = Eigen::Vector3d::Zero();
    double feed_mm_per_min = 0;
    MoveKind kind = MoveKind::kFeed;
  };
  static constexpr int kDeferred = -1;  // answered later (blocked line)
  static constexpr int kNoAnswer = -2;  // an alarm took the line's place

  void realtime(std::uint8_t byte);
  void override_byte(std::uint8_t byte);
  void soft_reset();
  void run();  // advance + process until nothing more can happen now
  void process_lines();
  void execute_line(const std::string& raw);
  int execute_system(const std::string& line);
  int execute_gcode(const std::string& line, bool jog);
  int queue_motion(const PendingMove& move);
  int write_setting(int number, double value);
  void answer(int status);
  void emit(std::string_view text);
  void report_status();
  void report_settings();
  void report_gcode_modes();
  void report_parameters();
  void banner();
  void poll_alarm();
  void enter_alarm(int code);
  void try_unblock();
  void operator_events();  // the operator's scheduled hold / cycle start
  bool held() const;
  void reset_parser();
  bool locked(const StageStatus& st) const { return boot_locked_ || st.state == StageState::kAlarm; }
  bool homing_enabled() const;

  World& world_;
  Unit unit_;
  GrblEmulatorOptions options_;
  GrblFaults faults_;
  GrblFaultState fault_state_;
  std::map<int, double> settings_;
  ParserState parser_;
  std::string rx_;
  std::size_t rx_dropped_ = 0;
  std::string out_;
  std::string lagging_input_;  // input_lags_a_write: bytes received but not yet read
  Block blocked_ = Block::kNone;
  std::string pending_line_;  // kPlannerFull: the line to run again
  bool pending_jog_ = false;
  std::optional<PendingMove> pending_move_;  // kDwell: a move in the same block as G4
  bool critical_ = false;                    // ALARM:1/2: halt until reset
  bool boot_locked_ = false;
  bool disconnect_request_ = false;
  int wco_counter_ = 0;
  int ov_counter_ = 0;
  int spindle_override_ = 100;
  std::size_t hold_matches_ = 0;
  std::optional<Duration> hold_at_;     // the operator presses feed hold then
  std::optional<Duration> release_at_;  // ... and cycle start then
  // Instant clock: an operator's hold or cycle start has just happened, and the clock is not
  // moved on past it until the host has asked '?' and sends again (a real hold lasts as long
  // in the host's time as in the controller's, so a polling host always sees it, and reads
  // the clock of the moment it saw it). advance() alone, as a transport's poll, does not
  // count: it may run before the host has read the report.
  bool operator_pause_ = false;
  bool pause_seen_ = false;  // '?' reported the paused state: the clock goes on at the next receive()
  void end_seen_pause();
};

}  // namespace palp::devices::sim
