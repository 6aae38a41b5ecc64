// GRBL 1.1h line/real-time state machine (protocol.c, system.c, report.c of gnea/grbl).
// The G-code block parser is in sim_grbl_emulator_gcode.cpp.

#include "palp/devices/sim/grbl_emulator.hpp"

#include "grbl_number.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "palp/devices/grbl/grbl_protocol.hpp"

namespace palp::devices::sim {
namespace {

using enum grbl::GrblError;  // the error:N answers

constexpr const char* kBanner = "\r\nGrbl 1.1h ['$' for help]\r\n";
constexpr const char* kUnlockMessage = "[MSG:'$H'|'$X' to unlock]\r\n";
// Planner-full lines re-check this often (simulated time): World answers status only at now.
constexpr Duration kPlannerPoll = std::chrono::milliseconds(5);

// Settings printed as integers by report_grbl_settings (the rest with 3 decimals).
bool integer_setting(int n) {
  return (n >= 0 && n <= 6) || n == 10 || n == 13 || (n >= 20 && n <= 23) || n == 26 || (n >= 30 && n <= 32);
}

void append_number(std::string& s, double v, int decimals) {
  char buf[48];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  if (n > 0) s.append(buf, static_cast<std::size_t>(std::min<int>(n, sizeof buf - 1)));
}

void append_axes(std::string& s, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) {
    if (i) s += ',';
    append_number(s, v[i], 3);
  }
}

bool busy_state(StageState st) {
  return st == StageState::kRun || st == StageState::kHold || st == StageState::kJog ||
         st == StageState::kHome;
}

}  // namespace

GrblEmulator::GrblEmulator(World& world, Unit unit, GrblEmulatorOptions options)
    : world_(world), unit_(unit), options_(options) {
  const AxesConfig& c = unit == Unit::kStage ? world.config().stage : world.config().actuators;
  settings_ = {{0, 10},
               {1, 25},
               {2, 0},
               {3, 0},
               {4, 0},
               {5, 0},
               {6, 0},
               {10, static_cast<double>(options.status_mask)},
               {11, 0.010},
               {12, 0.002},
               {13, 0},
               {20, c.soft_limits ? 1.0 : 0.0},
               {21, 0},
               {22, c.homing_enabled ? 1.0 : 0.0},
               {23, 0},
               {24, 25.0},
               {25, c.homing_feed_mm_per_min},
               {26, 250},
               {27, 1.0},
               {30, 1000},
               {31, 0},
               {32, 0}};
  for (int i = 0; i < 3; ++i) {
    settings_[100 + i] = 250.0;
    settings_[110 + i] = c.max_rate_mm_per_min[static_cast<std::size_t>(i)];
    settings_[120 + i] = c.acceleration_mm_per_s2[static_cast<std::size_t>(i)];
    settings_[130 + i] = c.max_mm[static_cast<std::size_t>(i)] - c.min_mm[static_cast<std::size_t>(i)];
  }
  boot_locked_ = c.homing_enabled;  // HOMING_INIT_LOCK
  reset_parser();
  if (options_.eeprom_restored_at_boot) {
    emit(grbl::format_grbl_error(grbl::grbl_code(kSettingReadFail)));
    emit("\r\n[MSG:Restoring defaults]\r\n");
  }
  banner();
}

bool GrblEmulator::homing_enabled() const { return settings_.at(22) != 0.0; }

// ---- host side ---------------------------------------------------------------------------

void GrblEmulator::connect() {
  run();
  out_.clear();
  rx_.clear();
  blocked_ = Block::kNone;
  pending_move_.reset();
  lagging_input_.clear();
  disconnect_request_ = false;
  fault_state_.on_connect();
  banner();
}

void GrblEmulator::disconnect() {
  run();
  rx_.clear();
  blocked_ = Block::kNone;
  pending_move_.reset();
  lagging_input_.clear();
  out_.clear();
}

void GrblEmulator::end_seen_pause() {
  if (!pause_seen_) return;
  operator_pause_ = false;
  pause_seen_ = false;
}

void GrblEmulator::receive(std::string_view bytes) {
  // The host build of GRBL polls its stdin with select() and reads it with getchar(): the
  // first getchar() pulls the whole write into stdio's buffer, where select() no longer sees
  // the rest until the host writes again.
  std::string lagged;
  if (faults_.input_lags_a_write && !bytes.empty()) {
    lagged = std::exchange(lagging_input_, std::string(bytes.substr(1)));
    lagged.push_back(bytes.front());
    bytes = lagged;
  }
  end_seen_pause();
  poll_alarm();
  operator_events();
  for (const char ch : bytes) {
    const auto b = static_cast<std::uint8_t>(ch);
    if (b == '?' || b == '!' || b == '~' || b == 0x18 || b >= 0x80) {
      realtime(b);
    } else if (rx_.size() < kRxBufferUsable) {
      rx_.push_back(ch);
    } else {
      ++rx_dropped_;  // serial.c drops what does not fit
    }
  }
  run();
}

void GrblEmulator::advance() { run(); }

void GrblEmulator::run() {
  // An instant clock never moves by itself: a line waiting for motion moves it.
  auto& clock = *world_.clock();
  for (int guard = 0; guard < 1'000'000; ++guard) {
    poll_alarm();
    operator_events();
    try_unblock();
    process_lines();
    // A line waiting behind a hold waits for motion too: for the operator's cycle start.
    const bool held_line = held() && rx_.find_first_of("\r\n") != std::string::npos;
    if ((blocked_ == Block::kNone && !held_line) || disconnect_request_) break;
    try_unblock();  // the line that just blocked may already be free to go on
    if (blocked_ == Block::kNone && !held_line) continue;
    if (clock.mode() != ClockMode::kInstant) break;
    // The operator's hold or cycle start stays visible until the host has asked '?'.
    if (operator_pause_) break;
    const auto t = next_event();
    if (!t || *t <= clock.now()) break;
    clock.advance_to(*t);
  }
}

std::string GrblEmulator::take_output() {
  std::string s;
  s.swap(out_);
  return s;
}

bool GrblEmulator::take_disconnect_request() {
  const bool r = disconnect_request_;
  disconnect_request_ = false;
  return r;
}

void GrblEmulator::set_faults(GrblFaults faults) {
  faults_ = std::move(faults);
  fault_state_ = GrblFaultState{};
  hold_matches_ = 0;
  hold_at_.reset();
  release_at_.reset();
  operator_pause_ = false;
  pause_seen_ = false;
  const auto [feed, rapid] = world_.overrides(unit_);
  if (faults_.feed_override != feed || faults_.rapid_override != rapid) {
    world_.set_overrides(unit_, faults_.feed_override, faults_.rapid_override);
    ov_counter_ = 0;
  }
  if (faults_.alarm_on_move != 0) {
    AlarmFault f;
    f.code = faults_.alarm_code;
    f.move_index = static_cast<int>(faults_.alarm_on_move) - 1;
    f.fraction = faults_.alarm_fraction;
    f.position_lost = true;
    world_.schedule_alarm(unit_, f);
    faults_.alarm_on_move = 0;  // armed in the model; one-shot
  }
}

std::optional<Duration> GrblEmulator::next_event() const {
  if (critical_) return std::nullopt;
  const Duration now = world_.now();
  std::optional<Duration> best;
  auto consider = [&](Duration t) {
    if (t == Duration::max()) return;
    if (!best || t < *best) best = t;
  };
  const StageStatus st = world_.status(unit_);
  if (st.planned_blocks > 0 || st.state == StageState::kHome) consider(world_.motion_end_time(unit_));
  if (blocked_ == Block::kPlannerFull) consider(now + kPlannerPoll);
  if (hold_at_) consider(std::max(now, *hold_at_));
  if (release_at_) consider(std::max(now, *release_at_));
  return best;
}

bool GrblEmulator::held() const { return world_.status(unit_).state == StageState::kHold; }

void GrblEmulator::operator_events() {
  if (critical_) return;
  const Duration now = world_.now();
  if (hold_at_ && now >= *hold_at_) {
    hold_at_.reset();
    realtime('!');
    operator_pause_ = true;
    pause_seen_ = false;
    if (faults_.hold_release > Duration::zero()) release_at_ = now + faults_.hold_release;
  }
  if (release_at_ && now >= *release_at_) {
    const StageStatus st = world_.status(unit_);
    if (st.state == StageState::kHold && !st.hold_complete) {
      release_at_ = now + kPlannerPoll;  // the button only works once stopped
    } else {
      release_at_.reset();
      realtime('~');
      operator_pause_ = true;
      pause_seen_ = false;
    }
  }
}

// ---- real-time bytes -----------------------------------------------------------------------

void GrblEmulator::realtime(std::uint8_t byte) {
  poll_alarm();
  switch (byte) {
    case '?':
      report_status();
      if (operator_pause_) pause_seen_ = true;
      return;
    case 0x18: soft_reset(); return;
    default: break;
  }
  if (critical_) return;  // only '?' and reset act in the critical-event loop
  const StageStatus st = world_.status(unit_);
  switch (byte) {
    case '!':
      if (st.state == StageState::kJog) {
        world_.jog_cancel(unit_);  // a hold cancels a jog
      } else if (!locked(st)) {
        world_.feed_hold(unit_);
      }
      break;
    case '~':
      // Cycle start only when the hold is complete (protocol_exec_rt_system).
      if (st.state == StageState::kHold && st.hold_complete) world_.resume(unit_);
      break;
    case grbl::grbl_rt::kJogCancel:
      if (st.state == StageState::kJog) world_.jog_cancel(unit_);
      break;
    default:
      override_byte(byte);  // safety door (no door fitted) and unknown bytes: ignored
      break;
  }
}

void GrblEmulator::override_byte(std::uint8_t byte) {
  auto [feed, rapid] = world_.overrides(unit_);
  int spindle = spindle_override_;
  switch (byte) {
    case 0x90: feed = 100; break;
    case 0x91: feed += 10; break;
    case 0x92: feed -= 10; break;
    case 0x93: feed += 1; break;
    case 0x94: feed -= 1; break;
    case 0x95: rapid = 100; break;
    case 0x96: rapid = 50; break;
    case 0x97: rapid = 25; break;
    case 0x99: spindle = 100; break;
    case 0x9A: spindle += 10; break;
    case 0x9B: spindle -= 10; break;
    case 0x9C: spindle += 1; break;
    case 0x9D: spindle -= 1; break;
    default: return;
  }
  feed = std::clamp(feed, 10, 200);
  spindle = std::clamp(spindle, 10, 200);
  const auto before = world_.overrides(unit_);
  if (before.first != feed || before.second != rapid) world_.set_overrides(unit_, feed, rapid);
  if (before.first != feed || before.second != rapid || spindle != spindle_override_) ov_counter_ = 0;
  spindle_override_ = spindle;
}

void GrblEmulator::soft_reset() {
  const StageStatus before = world_.status(unit_);
  const bool moving = before.state == StageState::kRun || before.state == StageState::kJog ||
                      before.state == StageState::kHome ||
                      (before.state == StageState::kHold && !before.hold_complete);
  world_.soft_reset(unit_);
  (void)world_.take_alarm(unit_);  // ALARM:3 is printed here, in GRBL's order
  if (moving) {
    emit(grbl::format_grbl_alarm(grbl::grbl_code(grbl::GrblAlarm::kAbortCycle)));
    emit("\r\n");
  }
  rx_.clear();
  blocked_ = Block::kNone;
  pending_move_.reset();
  critical_ = false;
  wco_counter_ = 0;
  ov_counter_ = 0;
  hold_at_.reset();
  release_at_.reset();
  operator_pause_ = false;
  pause_seen_ = false;
  // A reset restores the overrides to 100 %; an operator keeping the knob turned sets it again.
  world_.set_overrides(unit_, faults_.feed_override, faults_.rapid_override);
  spindle_override_ = 100;
  reset_parser();
  banner();
}

void GrblEmulator::banner() {
  emit(kBanner);
  if (locked(world_.status(unit_))) emit(kUnlockMessage);
}

void GrblEmulator::reset_parser() {
  parser_ = ParserState{};
  parser_.position_mm = world_.status(unit_).position_mm;
}

// ---- alarms ---------------------------------------------------------------------------------

void GrblEmulator::poll_alarm() {
  if (const auto code = world_.take_alarm(unit_)) enter_alarm(*code);
}

void GrblEmulator::enter_alarm(int code) {
  emit(grbl::format_grbl_alarm(code));
  emit("\r\n");
  blocked_ = Block::kNone;  // the waiting line never gets its answer (mc_reset aborts it)
  pending_move_.reset();
  if (code == grbl::grbl_code(grbl::GrblAlarm::kHardLimit) ||
      code == grbl::grbl_code(grbl::GrblAlarm::kSoftLimit)) {
    // Hard/soft limit: GRBL's critical-event loop until the host resets.
    emit("[MSG:Reset to continue]\r\n");
    critical_ = true;
  } else {
    // Other alarms reset the controller at once: buffered input is lost, banner.
    rx_.clear();
    reset_parser();
    banner();
  }
}

// ---- lines -----------------------------------------------------------------------------------

void GrblEmulator::process_lines() {
  while (!critical_ && blocked_ == Block::kNone && !disconnect_request_ && !held()) {
    const auto end = rx_.find_first_of("\r\n");
    if (end == std::string::npos) return;
    std::string raw = rx_.substr(0, end);
    rx_.erase(0, end + 1);
    execute_line(raw);
  }
}

void GrblEmulator::execute_line(const std::string& raw) {
  // protocol_main_loop: drop whitespace/control bytes, '/', comments; upcase; count.
  std::string line;
  line.reserve(raw.size());
  bool paren = false;
  bool semicolon = false;
  bool overflow = false;
  for (const char c : raw) {
    if (paren) {
      if (c == ')') paren = false;
      continue;
    }
    if (semicolon || overflow) continue;
    if (static_cast<unsigned char>(c) <= ' ' || c == '/') continue;
    if (c == '(') {
      paren = true;
    } else if (c == ';') {
      semicolon = true;
    } else if (line.size() >= kLineMax) {
      overflow = true;
    } else {
      line.push_back((c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c);
    }
  }

  if (!faults_.hold_match.empty() && hold_matches_ < faults_.hold_count && faults_.hold_match.matches(raw) &&
      ++hold_matches_ == faults_.hold_count) {
    hold_at_ = world_.now() + faults_.hold_delay;
  }
  switch (fault_state_.on_line(faults_, raw)) {
    case GrblFaultState::Action::kSilent: return;
    case GrblFaultState::Action::kError: answer(faults_.error_code); return;
    case GrblFaultState::Action::kExecute: break;
  }

  int status = 0;
  if (overflow) {
    status = grbl::grbl_code(kOverflow);
  } else if (line.empty()) {
    status = 0;
  } else if (line[0] == '$') {
    status = execute_system(line);
  } else {
    const StageStatus st = world_.status(unit_);
    if (locked(st) || st.state == StageState::kJog) {
      status = grbl::grbl_code(kSystemGcLock);
    } else {
      status = execute_gcode(line, false);
    }
  }
  if (status == kDeferred || status == kNoAnswer) return;
  answer(status);
}

void GrblEmulator::answer(int status) {
  const std::string garbage = fault_state_.before_answer(faults_);
  if (!garbage.empty()) emit(garbage);
  if (status == 0) {
    emit("ok\r\n");
  } else {
    emit(grbl::format_grbl_error(status));
    emit("\r\n");
  }
  if (fault_state_.drop_due(faults_)) disconnect_request_ = true;
}

void GrblEmulator::emit(std::string_view text) { out_.append(text); }

void GrblEmulator::try_unblock() {
  if (blocked_ == Block::kNone) return;
  const StageStatus st = world_.status(unit_);
  // Held: the main loop is suspended; only homing (which ignores a hold) goes on.
  if (st.state == StageState::kHold && blocked_ != Block::kHoming) return;
  switch (blocked_) {
    case Block::kDwell: {
      if (st.planned_blocks != 0) return;
      const Duration end = world_.motion_end_time(unit_);  // (evaluated before now: end >= now when idle)
      const Duration now = world_.now();
      if (end > now) return;
      blocked_ = Block::kNone;
      if (pending_move_) {
        const PendingMove m = *pending_move_;
        pending_move_.reset();
        const int status = queue_motion(m);
        if (status == kDeferred || status == kNoAnswer) return;
        answer(status);
      } else {
        answer(0);
      }
      return;
    }
    case Block::kHoming:
      if (st.state == StageState::kHome) return;
      blocked_ = Block::kNone;
      if (st.state == StageState::kAlarm) return;  // homing failed: the alarm answered
      answer(0);
      return;
    case Block::kPlannerFull: {
      if (st.planned_blocks >= kPlannerBlocks) return;
      blocked_ = Block::kNone;
      const std::string line = pending_line_;
      const int status = execute_gcode(line, pending_jog_);
      if (status == kDeferred || status == kNoAnswer) return;
      answer(status);
      return;
    }
    case Block::kNone: return;
  }
}

// ---- system commands (system_execute_line) ---------------------------------------------------

int GrblEmulator::execute_system(const std::string& line) {
  const StageStatus st = world_.status(unit_);
  const bool idle = !locked(st) && st.state == StageState::kIdle;
  const bool alarm = locked(st);
  if (line.size() == 1) {
    emit("[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]\r\n");
    return 0;
  }
  const char c = line[1];
  if (c == 'J') {
    if (!(idle || st.state == StageState::kJog) || alarm) return grbl::grbl_code(kIdleError);
    if (line.size() < 3 || line[2] != '=') return grbl::grbl_code(kInvalidStatement);
    return execute_gcode(line.substr(3), true);
  }
  if (c == '$' || c == 'G' || c == 'C' || c == 'X') {
    if (line.size() != 2) return grbl::grbl_code(kInvalidStatement);
    switch (c) {
      case '$':
        if (st.state == StageState::kRun || st.state == StageState::kHold) return grbl::grbl_code(kIdleError);
        report_settings();
        return 0;
      case 'G': report_gcode_modes(); return 0;
      case 'C': return grbl::grbl_code(kInvalidStatement);  // check mode is not emulated
      case 'X':
        if (alarm) {
          world_.unlock(unit_);
          boot_locked_ = false;
          emit("[MSG:Caution: Unlocked]\r\n");
        }
        return 0;
      default: return grbl::grbl_code(kInvalidStatement);
    }
  }
  if (!(idle || alarm)) return grbl::grbl_code(kIdleError);
  switch (c) {
    case '#':
      if (line.size() != 2) return grbl::grbl_code(kInvalidStatement);
      report_parameters();
      return 0;
    case 'H': {
      if (!homing_enabled()) return grbl::grbl_code(kSettingDisabled);
      if (line.size() != 2) return grbl::grbl_code(kInvalidStatement);
      const MoveResult r = world_.home(unit_);
      if (r != MoveResult::kQueued) return grbl::grbl_code(kSystemGcLock);
      boot_locked_ = false;
      blocked_ = Block::kHoming;
      return kDeferred;
    }
    case 'I':
      if (line.size() == 2) {
        emit("[VER:1.1h.20190830:]\r\n[OPT:V,15,128]\r\n");
        return 0;
      }
      return line[2] == '=' ? 0 : 3;  // build info is stored nowhere
    case 'N':
      if (line.size() == 2) {
        emit("$N0=\r\n$N1=\r\n");
        return 0;
      }
      if (line.size() >= 4 && (line[2] == '0' || line[2] == '1') && line[3] == '=') return 0;
      return grbl::grbl_code(kInvalidStatement);
    case 'R':
      if (line == "$RST=$" || line == "$RST=#" || line == "$RST=*") return 0;
      return grbl::grbl_code(kInvalidStatement);
    case 'S': return grbl::grbl_code(kInvalidStatement);  // sleep is not emulated
    default: break;
  }
  std::size_t i = 1;
  double parameter = 0;
  double value = 0;
  if (!read_grbl_float(line, i, parameter)) return grbl::grbl_code(kBadNumberFormat);
  if (i >= line.size() || line[i] != '=') return grbl::grbl_code(kInvalidStatement);
  ++i;
  if (!read_grbl_float(line, i, value)) return grbl::grbl_code(kBadNumberFormat);
  if (i != line.size() || parameter > 255 || parameter != std::floor(parameter))
    return grbl::grbl_code(kInvalidStatement);
  return write_setting(static_cast<int>(parameter), value);
}

int GrblEmulator::write_setting(int number, double value) {
  if (value < 0) return grbl::grbl_code(kNegativeValue);
  if (!settings_.count(number)) return grbl::grbl_code(kInvalidStatement);
  if (integer_setting(number)) value = std::trunc(value);
  if (number == 20 && value != 0 && !homing_enabled()) return grbl::grbl_code(kSoftLimitError);
  if (number == 0 && value < 3) return grbl::grbl_code(kSettingStepPulseMin);
  settings_[number] = value;
  if (number == 22 && value == 0) settings_[20] = 0;  // settings.c: homing off forces soft limits off
  // Motion constants stay those of the World's model; the values are kept for $$.
  return 0;
}

// ---- reports -------------------------------------------------------------------------------------

void GrblEmulator::report_status() {
  const StageStatus st = world_.status(unit_);
  const bool critical_or_locked = critical_ || locked(st);
  std::string s;
  s.reserve(96);
  s += '<';
  StageState state = critical_or_locked ? StageState::kAlarm : st.state;
  switch (state) {
    case StageState::kHold: s += st.hold_complete ? "Hold:0" : "Hold:1"; break;
    default: s += to_string(state); break;
  }
  const int mask = static_cast<int>(settings_.at(10));
  s += (mask & 1) ? "|MPos:" : "|WPos:";
  append_axes(s, st.position_mm);  // WCO is always zero: WPos == MPos
  if (mask & 2) {
    s += "|Bf:";
    s += std::to_string(kPlannerBlocks - std::min(st.planned_blocks, kPlannerBlocks));
    s += ',';
    s += std::to_string(kRxBufferUsable + 1 - rx_.size());
  }
  s += "|FS:";
  append_number(s, st.feed_mm_per_min, 0);
  s += ",0";
  // Limit switches sit at the travel ends.
  const AxesConfig& c = unit_ == Unit::kStage ? world_.config().stage : world_.config().actuators;
  std::string pins;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (st.position_mm[i] <= c.min_mm[k] + 1e-6 || st.position_mm[i] >= c.max_mm[k] - 1e-6) pins += "XYZ"[i];
  }
  if (!pins.empty()) {
    s += "|Pn:";
    s += pins;
  }
  const bool busy = busy_state(st.state);
  if (wco_counter_ > 0) {
    --wco_counter_;
  } else {
    wco_counter_ = busy ? 29 : 9;
    if (ov_counter_ == 0) ov_counter_ = 1;
    s += "|WCO:0.000,0.000,0.000";
  }
  if (ov_counter_ > 0) {
    --ov_counter_;
  } else {
    ov_counter_ = busy ? 19 : 9;
    const auto [feed, rapid] = world_.overrides(unit_);
    s +=
        "|Ov:" + std::to_string(feed) + ',' + std::to_string(rapid) + ',' + std::to_string(spindle_override_);
  }
  s += ">\r\n";
  emit(s);
}

void GrblEmulator::report_settings() {
  std::string s;
  s.reserve(512);
  for (const auto& [n, v] : settings_) {
    s += '$';
    s += std::to_string(n);
    s += '=';
    append_number(s, v, integer_setting(n) ? 0 : 3);
    s += "\r\n";
  }
  emit(s);
}

void GrblEmulator::report_gcode_modes() {
  std::string s = "[GC:G";
  s += std::to_string(parser_.motion);
  s += " G54 G17 ";
  s += parser_.inches ? "G20" : "G21";
  s += parser_.relative ? " G91" : " G90";
  s += " G94 M5 M9 T0 F";
  append_number(s, parser_.inches ? parser_.feed_mm_per_min / 25.4 : parser_.feed_mm_per_min, 0);
  s += " S0]\r\n";
  emit(s);
}

void GrblEmulator::report_parameters() {
  std::string s;
  for (const char* name : {"G54", "G55", "G56", "G57", "G58", "G59", "G28", "G30", "G92"}) {
    s += '[';
    s += name;
    s += ":0.000,0.000,0.000]\r\n";
  }
  s += "[TLO:0.000]\r\n[PRB:0.000,0.000,0.000:0]\r\n";
  emit(s);
}

}  // namespace palp::devices::sim
