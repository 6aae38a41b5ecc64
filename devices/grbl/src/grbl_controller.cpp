#include "palp/devices/grbl/grbl_controller.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "palp/core/notation.hpp"

namespace palp::devices::grbl {
namespace {

// Dwell sync: GRBL answers a zero dwell only once every queued motion has finished.
constexpr std::string_view kDwellSync = "G4 P0";

using std::chrono::duration_cast;
using std::chrono::milliseconds;
using std::chrono::nanoseconds;
using WallClock = std::chrono::steady_clock;

constexpr std::size_t kMessageHistory = 64;
constexpr double kLimitEpsilonMm = 1e-6;
constexpr char kAxisNames[3] = {'X', 'Y', 'Z'};
constexpr milliseconds kMinPollPeriod{200};  // never poll faster than 5 Hz

std::string seconds_text(nanoseconds d) {
  return fmt::format("{:.1f} s", std::chrono::duration<double>(d).count());
}

nanoseconds remaining_until(WallClock::time_point deadline) {
  return std::max(duration_cast<nanoseconds>(deadline - WallClock::now()), nanoseconds::zero());
}

void require_finite(const AxisTargets& t, const char* what) {
  for (int i = 0; i < 3; ++i)
    if (t[i] && !std::isfinite(*t[i]))
      throw std::invalid_argument(fmt::format("{} {} is not a finite number", what, kAxisNames[i]));
}

std::string axis_words(const AxisTargets& t) {
  std::string words;
  for (int i = 0; i < 3; ++i)
    if (t[i]) words += fmt::format(" {}{}", kAxisNames[i], format_grbl_number(*t[i]));
  return words;
}

void require_line_fits(std::string_view line) {
  if (line.find('\n') != std::string_view::npos || line.size() + 1 > kGrblMaxLineLength)
    throw std::invalid_argument(fmt::format("GRBL line '{}' is longer than {} characters or has a newline",
                                            line, kGrblMaxLineLength - 1));
}

}  // namespace

BootAlarmPolicy parse_boot_alarm_policy(std::string_view text) {
  if (text == "unlock") return BootAlarmPolicy::kUnlock;
  if (text == "home") return BootAlarmPolicy::kHome;
  if (text == "refuse") return BootAlarmPolicy::kRefuse;
  if (text == "report") return BootAlarmPolicy::kReport;
  throw std::invalid_argument("boot alarm policy '" + std::string(text) +
                              "' is not unlock, home, refuse or report");
}

GrblController::GrblController(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
                               GrblControllerOptions options)
    : transport_(std::move(transport)), clock_(std::move(clock)), options_(std::move(options)) {
  if (!transport_) throw std::logic_error("GrblController: null transport");
  if (!clock_) clock_ = make_steady_clock();
  options_.poll_period = std::max(options_.poll_period, kMinPollPeriod);
}

GrblController::~GrblController() = default;

DeviceError GrblController::err(DeviceErrorKind kind, std::string message, int code) const {
  return make_error(kind, options_.device, std::move(message), code);
}

DeviceError GrblController::relabel(DeviceError e) const {
  e.device = options_.device;
  return e;
}

int GrblController::take_pending_alarm() { return std::exchange(pending_alarm_, std::nullopt).value_or(0); }

DeviceError GrblController::take_alarm(std::string_view context) {
  return grbl_alarm(take_pending_alarm(), options_.device, context);
}

void GrblController::note_push(const GrblLine& line, const std::string& text) {
  const auto remember = [this](const std::string& t) {
    if (messages_.size() >= kMessageHistory) messages_.erase(messages_.begin());
    messages_.push_back(t);
  };
  switch (line.kind) {
    case GrblLineKind::kStatus: {
      auto st = parse_grbl_status(text);
      if (!st) {
        remember(text);
        break;
      }
      if (st->wco_mm) last_wco_ = st->wco_mm;
      if (auto m = machine_position_mm(*st, last_wco_)) {
        note_snapshot(GrblSnapshot{*st, *m});
        ++reports_seen_;
      }
      break;
    }
    case GrblLineKind::kAlarm:
      pending_alarm_ = line.code;
      booted_locked_ = true;
      if (line.code == grbl_code(GrblAlarm::kHardLimit) || line.code == grbl_code(GrblAlarm::kAbortCycle))
        position_lost_ = true;  // GRBL: position likely lost
      commanded_mm_.reset();
      remember(text);
      break;
    case GrblLineKind::kBanner:
      banner_ = text;
      reset_seen_ = true;
      commanded_mm_.reset();
      break;
    case GrblLineKind::kMessage:
      if (line.body.find("unlock") != std::string_view::npos ||
          line.body.find("Reset to continue") != std::string_view::npos)
        booted_locked_ = true;
      remember(text);
      break;
    case GrblLineKind::kSetting:
      if (auto s = parse_grbl_setting(text)) settings_.apply(s->first, s->second);
      break;
    default:
      remember(text);  // [GC:..], [VER:..], unknown lines: tolerated, kept for diagnostics
      break;
  }
}

void GrblController::note_snapshot(const GrblSnapshot& snapshot) {
  last_ = snapshot;
  const GrblState state = snapshot.status.state;
  set_held(state == GrblState::kHold || state == GrblState::kDoor);
}

void GrblController::set_held(bool held) {
  if (held == held_) return;
  held_ = held;
  if (held) ++holds_seen_;
  if (hold_observer_) hold_observer_->on_hold_changed(held);
}

Status GrblController::drop_held_motion() {
  // At Hold:0 no step is being generated, so GRBL's reset keeps the position and raises no
  // alarm: the rest of the move (and the dwell behind it) is dropped. An ALARM:3 anyway
  // (the controller was still moving) marks the position lost, as for any reset in motion.
  commanded_mm_.reset();
  transport_->drain();
  if (auto w = transport_->write_byte(grbl_rt::kSoftReset); !w) return relabel(w.error());
  if (auto b = wait_for_banner(options_.reset_timeout); !b) return b;
  set_held(false);
  if (take_pending_alarm() != 0) position_lost_ = true;
  return ok();
}

Status GrblController::abandon_held_move() {
  if (auto d = drop_held_motion(); !d) return d;
  return err(DeviceErrorKind::kInterrupted,
             position_lost_ ? "move abandoned during a feed hold; the controller reported the position lost"
                            : "move abandoned during a feed hold (the rest cancelled, position kept)");
}

bool GrblController::take_emergency_request() {
  if (!emergency_ || !emergency_->load()) {
    emergency_handled_ = false;
    return false;
  }
  return !std::exchange(emergency_handled_, true);
}

DeviceError GrblController::emergency_abort(std::string_view during) {
  // The reset's own wait for the banner reads through here again; the request is handled.
  auto s = emergency_stop();
  if (!s) return relabel(s.error());
  return err(DeviceErrorKind::kPositionLost,
             fmt::format("emergency stop {}: the controller was reset at once; position lost, home before "
                         "moving",
                         during));
}

Expected<std::optional<GrblLine>> GrblController::read_and_dispatch(nanoseconds timeout,
                                                                    std::string* storage) {
  // Every wait for the controller passes here at least once per poll period.
  if (take_emergency_request()) return emergency_abort("while waiting for the controller");
  auto got = transport_->read_line(timeout);
  if (!got) return relabel(got.error());
  *storage = std::move(*got);
  const GrblLine line = classify_grbl_line(*storage);
  if (line.kind == GrblLineKind::kOk || line.kind == GrblLineKind::kError)
    return std::optional<GrblLine>(line);
  note_push(line, *storage);
  return std::optional<GrblLine>();
}

// Reads the next line by `deadline`, asking '?' every poll period meanwhile. The host build
// of GRBL reads the rest of a write only when the host writes again, and a UGS-style sender
// polls anyway: a controller that answers late is then seen answering, not timed out.
Expected<std::optional<GrblLine>> GrblController::read_asking(WallClock::time_point deadline,
                                                              std::string* storage) {
  while (true) {
    const auto tick = std::min(deadline, WallClock::now() + options_.poll_period);
    auto r = read_and_dispatch(remaining_until(tick), storage);
    if (r || r.error().kind != DeviceErrorKind::kTimeout || WallClock::now() >= deadline) return r;
    if (auto w = transport_->write_byte(grbl_rt::kStatusQuery); !w) return relabel(w.error());
  }
}

// Waits for the answer to `line` (already written or about to be). Alarms end the wait at
// once: GRBL flushes its buffers on an alarm, so the answer may never come.
Status GrblController::send_and_wait_ok(std::string_view line, nanoseconds timeout) {
  if (auto s = send_line(line); !s) return s;
  return await_ok(line, timeout);
}

Status GrblController::send_line(std::string_view line) {
  require_line_fits(line);
  const bool leaves_alarm = line == "$X" || line == "$H";
  if (pending_alarm_ && !leaves_alarm) return take_alarm(fmt::format("raised earlier; '{}' not sent", line));
  if (leaves_alarm) pending_alarm_.reset();
  if (auto w = transport_->write_line(line); !w) return relabel(w.error());
  reset_seen_ = false;
  return ok();
}

Status GrblController::await_ok(std::string_view line, nanoseconds timeout) {
  const auto deadline = WallClock::now() + timeout;
  std::string text;
  while (true) {
    auto r = read_asking(deadline, &text);
    if (!r) {
      if (r.error().kind == DeviceErrorKind::kTimeout)
        return err(DeviceErrorKind::kTimeout,
                   fmt::format("no reply to '{}' within {}", line, seconds_text(timeout)));
      return r.error();
    }
    if (pending_alarm_) {
      transport_->drain();  // whatever GRBL still says belongs to the flushed commands
      return take_alarm(fmt::format("while waiting for '{}'", line));
    }
    if (reset_seen_) {
      position_lost_ = true;
      return err(DeviceErrorKind::kProtocol,
                 fmt::format("controller reset unexpectedly while waiting for '{}'", line));
    }
    if (!r->has_value()) continue;
    if ((*r)->kind == GrblLineKind::kOk) return ok();
    return grbl_error((*r)->code, options_.device, line);
  }
}

Status GrblController::await_motion_ok(std::string_view line) {
  auto deadline = WallClock::now() + options_.command_timeout;
  std::string text;
  while (true) {
    const auto tick = std::min(deadline, WallClock::now() + options_.poll_period);
    auto r = read_and_dispatch(remaining_until(tick), &text);
    if (!r) {
      if (r.error().kind != DeviceErrorKind::kTimeout) return r.error();
      if (WallClock::now() >= deadline)
        return err(DeviceErrorKind::kTimeout,
                   fmt::format("no reply to '{}' within {}", line, seconds_text(options_.command_timeout)));
      if (auto h = hold_if_stop_requested(); !h) return h;
      if (auto w = transport_->write_byte(grbl_rt::kStatusQuery); !w) return relabel(w.error());
      continue;
    }
    if (pending_alarm_) {
      transport_->drain();
      return take_alarm(fmt::format("while waiting for '{}'", line));
    }
    if (reset_seen_) {
      position_lost_ = true;
      return err(DeviceErrorKind::kProtocol,
                 fmt::format("controller reset unexpectedly while waiting for '{}'", line));
    }
    if (!r->has_value()) {
      // A report: while held, the line waits for the operator's cycle start.
      if (held_) {
        deadline = WallClock::now() + options_.command_timeout;
        if (stop_requested() && last_ && last_->status.state == GrblState::kHold &&
            last_->status.substate == 0)
          return abandon_held_move();
      }
      continue;
    }
    if ((*r)->kind == GrblLineKind::kOk) return ok();
    return grbl_error((*r)->code, options_.device, line);
  }
}

Status GrblController::send_command(std::string_view line, nanoseconds timeout) {
  return send_and_wait_ok(line, timeout);
}

Status GrblController::wait_for_banner(nanoseconds timeout) {
  const auto deadline = WallClock::now() + timeout;
  std::string text;
  reset_seen_ = false;
  while (true) {
    auto r = read_asking(deadline, &text);
    if (!r) {
      if (r.error().kind == DeviceErrorKind::kTimeout)
        return err(DeviceErrorKind::kTimeout,
                   fmt::format("no GRBL banner within {} after soft reset (is this a GRBL 1.1 controller?)",
                               seconds_text(timeout)));
      return r.error();
    }
    if (reset_seen_) break;
    // ok / error:N (error:7 on a fresh EEPROM) before the banner belong to nothing we sent.
  }
  if (banner_.rfind("Grbl 1.1", 0) != 0)
    return err(DeviceErrorKind::kProtocol, fmt::format("banner '{}': GRBL 1.1 required", banner_));
  reset_seen_ = false;
  return ok();
}

Status GrblController::read_settings() {
  if (auto w = transport_->write_line("$$"); !w) return w.error();
  const auto deadline = WallClock::now() + options_.command_timeout;
  std::string text;
  while (true) {
    auto r = read_asking(deadline, &text);
    if (!r) {
      if (r.error().kind == DeviceErrorKind::kTimeout)
        return err(DeviceErrorKind::kTimeout,
                   "no complete reply to '$$' within " + seconds_text(options_.command_timeout));
      return r.error();
    }
    if (!r->has_value()) continue;  // settings lines are applied by note_push
    if ((*r)->kind == GrblLineKind::kOk) return ok();
    if ((*r)->code == grbl_code(GrblError::kSettingReadFail))
      continue;  // at boot: defaults restored, tolerated
    return grbl_error((*r)->code, options_.device, "$$");
  }
}

Status GrblController::ensure_settings() {
  if (settings_read_) return ok();
  if (auto s = read_settings(); !s) return s;
  settings_read_ = true;
  return ok();
}

Status GrblController::handle_boot_alarm() {
  switch (options_.boot_alarm) {
    case BootAlarmPolicy::kUnlock: return unlock();
    case BootAlarmPolicy::kHome: return home();
    case BootAlarmPolicy::kReport: return ok();
    case BootAlarmPolicy::kRefuse: break;
  }
  const int code = take_pending_alarm();
  return err(DeviceErrorKind::kAlarm,
             code > 0 ? fmt::format("controller is in {} ({}) and the boot alarm policy is 'refuse'",
                                    format_grbl_alarm(code), grbl_alarm_meaning(code))
                      : "controller boots locked (homing enabled) and the boot alarm policy is 'refuse'",
             code);
}

Expected<GrblSnapshot> GrblController::probe() {
  auto st = status();
  if (!st && st.error().kind == DeviceErrorKind::kTimeout && reset_seen_) st = status();
  return st;
}

Status GrblController::connect() {
  booted_locked_ = false;
  pending_alarm_.reset();
  commanded_mm_.reset();
  last_.reset();
  holds_seen_ = 0;
  held_ = false;
  reset_seen_ = false;
  settings_read_ = false;
  // What the controller said before we asked (a boot banner, its unlock message) tells
  // how it came up; answers to nothing we sent are dropped.
  for (const auto& text : transport_->drain()) {
    const GrblLine line = classify_grbl_line(text);
    if (line.kind != GrblLineKind::kOk && line.kind != GrblLineKind::kError) note_push(line, text);
  }
  std::optional<GrblSnapshot> seen;
  if (!options_.reset_on_connect) {
    auto st = probe();
    if (st) {
      seen = *st;
    } else if (st.error().kind != DeviceErrorKind::kTimeout) {
      return st.error();
    }
  }
  if (!seen) {
    // Asked to, or nothing answers '?': reset and wait for the banner.
    booted_locked_ = false;
    pending_alarm_.reset();
    transport_->drain();
    if (auto w = transport_->write_byte(grbl_rt::kSoftReset); !w) return w.error();
    if (auto b = wait_for_banner(options_.reset_timeout); !b) return b;
  } else if (reset_seen_) {
    if (banner_.rfind("Grbl 1.1", 0) != 0)
      return err(DeviceErrorKind::kProtocol, fmt::format("banner '{}': GRBL 1.1 required", banner_));
    reset_seen_ = false;
  }
  // GRBL refuses `$$` during a cycle or hold (error:8) and ignores it in a critical alarm
  // (hard limit: "Reset to continue"): then it is read before the first motion.
  const bool busy =
      seen && (seen->status.state == GrblState::kRun || seen->status.state == GrblState::kHold ||
               seen->status.state == GrblState::kAlarm);
  if (!busy) {
    if (auto s = ensure_settings(); !s) return s;
  }
  if (!seen) {
    auto st = status();
    if (!st) return st.error();
    seen = *st;
  }
  if (booted_locked_ || seen->status.state == GrblState::kAlarm) {
    if (auto a = handle_boot_alarm(); !a) return a;
    if (options_.boot_alarm == BootAlarmPolicy::kUnlock || options_.boot_alarm == BootAlarmPolicy::kHome)
      return ensure_settings();
  }
  return ok();
}

std::pair<double, double> GrblController::travel_range_mm(int axis) const {
  const double t = settings_.max_travel_mm[static_cast<std::size_t>(axis)];
  switch (options_.travel_span) {
    case TravelSpan::kPositive: return {0.0, t};
    case TravelSpan::kNegative: return {-t, 0.0};
    case TravelSpan::kCentered: return {-t / 2.0, t / 2.0};
  }
  return {0.0, t};
}

Expected<GrblSnapshot> GrblController::status() {
  // A host that follows a started move polls here instead of waiting in read_and_dispatch.
  if (take_emergency_request()) return emergency_abort("while following the motion");
  if (auto w = transport_->write_byte(grbl_rt::kStatusQuery); !w) return relabel(w.error());
  const auto deadline = WallClock::now() + options_.status_timeout;
  std::string text;
  while (true) {
    auto got = transport_->read_line(remaining_until(deadline));
    if (!got) {
      if (got.error().kind == DeviceErrorKind::kTimeout)
        return err(DeviceErrorKind::kTimeout,
                   "no status report within " + seconds_text(options_.status_timeout));
      return relabel(got.error());
    }
    const GrblLine line = classify_grbl_line(*got);
    if (line.kind != GrblLineKind::kStatus) {
      if (line.kind != GrblLineKind::kOk && line.kind != GrblLineKind::kError) note_push(line, *got);
      continue;
    }
    auto st = parse_grbl_status(*got);
    if (!st) return relabel(st.error());
    if (st->wco_mm) last_wco_ = st->wco_mm;
    auto m = machine_position_mm(*st, last_wco_);
    if (!m)
      return err(DeviceErrorKind::kProtocol,
                 "status report has WPos but no WCO was seen yet: '" + *got + "'");
    note_snapshot(GrblSnapshot{*st, *m});
    return *last_;
  }
}

Expected<AxisValues> GrblController::position_mm() {
  auto s = status();
  if (!s) return s.error();
  return s->mpos_mm;
}

double GrblController::move_duration_s(double distance_mm, double feed_mm_per_min, double accel_mm_per_s2) {
  const double d = std::abs(distance_mm);
  if (d == 0.0) return 0.0;
  const double v = core::per_min_to_per_s(feed_mm_per_min);
  const double a = accel_mm_per_s2 > 0.0 ? accel_mm_per_s2 : 1e9;
  // Trapezoid: accelerate to v, cruise, decelerate; a triangle if v is never reached.
  if (d >= v * v / a) return d / v + v / a;
  return 2.0 * std::sqrt(d / a);
}

Status GrblController::check_move(const AxisValues& to, const AxisTargets& moved,
                                  double feed_mm_per_min) const {
  if (!std::isfinite(feed_mm_per_min) || feed_mm_per_min <= 0.0)
    return err(DeviceErrorKind::kLimit, fmt::format("feed {} mm/min is not positive", feed_mm_per_min));
  for (int i = 0; i < 3; ++i) {
    if (!moved[i] || !options_.check_limits) continue;
    const auto ui = static_cast<std::size_t>(i);
    const auto [lo, hi] = travel_range_mm(i);
    if (to[ui] < lo - kLimitEpsilonMm || to[ui] > hi + kLimitEpsilonMm)
      return err(DeviceErrorKind::kLimit,
                 fmt::format("{} target {:.3f} mm is outside the travel [{:.3f}, {:.3f}] mm", kAxisNames[i],
                             to[ui], lo, hi));
  }
  return ok();
}

Status GrblController::move_to(const AxisTargets& target_mm, double feed_mm_per_min) {
  require_finite(target_mm, "target");
  return move(target_mm, false, feed_mm_per_min);
}

Status GrblController::move_by(const AxisTargets& delta_mm, double feed_mm_per_min) {
  require_finite(delta_mm, "distance");
  return move(delta_mm, true, feed_mm_per_min);
}

Expected<GrblController::MoveLine> GrblController::plan_move(const AxisTargets& words_mm, bool relative,
                                                             double feed_mm_per_min) {
  if (take_emergency_request()) return emergency_abort("before a move");
  if (position_lost_)
    return err(DeviceErrorKind::kPositionLost, "position lost (emergency stop or alarm); home before moving");
  if (auto s = ensure_settings(); !s) return s.error();
  AxisValues from{};
  if (commanded_mm_) {
    from = *commanded_mm_;
  } else {
    auto p = position_mm();
    if (!p) return p.error();
    from = *p;
  }
  MoveLine m{"", from};
  for (std::size_t i = 0; i < 3; ++i) {
    if (const auto& w = words_mm[static_cast<int>(i)]) m.to_mm[i] = relative ? m.to_mm[i] + *w : *w;
  }
  if (auto c = check_move(m.to_mm, words_mm, feed_mm_per_min); !c) return c.error();
  m.line = (relative ? "G91 G1" : "G90 G53 G1") + axis_words(words_mm) + " F" +
           format_grbl_number(feed_mm_per_min);
  return m;
}

Status GrblController::move(const AxisTargets& words_mm, bool relative, double feed_mm_per_min) {
  if (words_mm.empty()) return ok();
  auto planned = plan_move(words_mm, relative, feed_mm_per_min);
  if (!planned) return planned.error();
  const std::string& line = planned->line;
  const AxisValues to = planned->to_mm;
  commanded_mm_.reset();
  stop_hold_sent_ = false;
  if (options_.sync == SyncMode::kDwell) {
    // The move and its dwell go out together (both fit GRBL's 127-byte buffer): one round
    // trip instead of two. The dwell's ok comes when the planner has drained.
    if (auto s = send_line(line); !s) return s;
    if (auto s = send_line(kDwellSync); !s) return s;
    if (auto s = await_motion_ok(line); !s) {
      // error:N for the move: its dwell still answers; consume that so replies stay paired.
      if (s.error().kind == DeviceErrorKind::kDeviceError)
        (void)await_ok(kDwellSync, options_.command_timeout);
      return s;
    }
    if (auto w = await_dwell(options_.stall_timeout); !w) return w;
  } else {
    if (auto s = send_line(line); !s) return s;
    if (auto s = await_motion_ok(line); !s) return s;
    if (auto w = wait_until_idle(options_.stall_timeout); !w) return w;
  }
  if (stop_hold_sent_) {
    // The move ended before the hold took: GRBL then sits in a hold while idle.
    auto st = status();
    if (!st) return st.error();
    if (st->status.state == GrblState::kHold) {
      if (auto w = transport_->write_byte(grbl_rt::kCycleStart); !w) return relabel(w.error());
    }
  }
  commanded_mm_ = to;
  return ok();
}

Status GrblController::start_move_to(const AxisTargets& target_mm, double feed_mm_per_min) {
  if (target_mm.empty()) return ok();
  auto planned = plan_move(target_mm, false, feed_mm_per_min);
  if (!planned) return planned.error();
  // Where the motion ends is known only from the reports from here on.
  commanded_mm_.reset();
  stop_hold_sent_ = false;
  if (auto s = send_line(planned->line); !s) return s;
  return await_motion_ok(planned->line);
}

Status GrblController::halt() {
  auto first = status();
  if (!first) return first.error();
  if (first->status.state == GrblState::kIdle) return ok();
  if (first->status.state == GrblState::kAlarm) return take_alarm("while halting");
  commanded_mm_.reset();
  if (auto w = transport_->write_byte(grbl_rt::kFeedHold); !w) return relabel(w.error());
  // Deceleration takes v / a (tens of milliseconds); poll faster than a move's progress polls.
  const auto poll = std::min<nanoseconds>(options_.poll_period, std::chrono::milliseconds(20));
  std::optional<AxisValues> last_mm;
  nanoseconds unchanged{0};
  while (true) {
    clock_->sleep_for(poll);
    auto st = status();
    if (!st) return st.error();
    if (pending_alarm_ || st->status.state == GrblState::kAlarm) return take_alarm("while halting");
    if (st->status.state == GrblState::kIdle) {
      // The move ended before the hold took: GRBL sits in a hold while idle only if it saw
      // the '!' with motion left; an idle report means there is nothing to drop.
      set_held(false);
      return ok();
    }
    if (st->status.state == GrblState::kHold && st->status.substate == 0) {
      if (auto d = drop_held_motion(); !d) return d;
      if (position_lost_)
        return err(DeviceErrorKind::kPositionLost, "halted, but the controller reported the position lost");
      return ok();
    }
    // A deadline that never fires while the stage still reports progress.
    if (last_mm && *last_mm == st->mpos_mm) {
      unchanged += poll;
      if (unchanged >= options_.stall_timeout)
        return err(DeviceErrorKind::kTimeout,
                   fmt::format("feed hold did not complete within {} of unchanged reports (state {})",
                               seconds_text(options_.stall_timeout), to_string(st->status.state)));
    } else {
      unchanged = nanoseconds::zero();
    }
    last_mm = st->mpos_mm;
  }
}

Status GrblController::hold_if_stop_requested() {
  if (!options_.hold_on_stop || stop_hold_sent_ || !stop_requested()) return ok();
  stop_hold_sent_ = true;
  if (auto w = transport_->write_byte(grbl_rt::kFeedHold); !w) return relabel(w.error());
  return ok();
}

Status GrblController::judge_progress(const GrblSnapshot& s, std::optional<AxisValues>& last_mm,
                                      int& stalled_polls, nanoseconds stall_timeout) {
  if (pending_alarm_) return take_alarm("during motion");
  if (auto h = hold_if_stop_requested(); !h) return h;
  const GrblState state = s.status.state;
  if (state == GrblState::kAlarm)
    return err(DeviceErrorKind::kAlarm, "controller entered alarm state during motion");
  // A hold (or an open door) is the operator's: it waits as long as they do.
  const bool held = state == GrblState::kHold || state == GrblState::kDoor;
  // A stop while held: once the hold has stopped the motion (Hold:0), the move is given up.
  if (state == GrblState::kHold && s.status.substate == 0 && stop_requested()) return abandon_held_move();
  const bool moved = !last_mm || *last_mm != s.mpos_mm;
  last_mm = s.mpos_mm;
  if (held || moved) {
    stalled_polls = 0;
    return ok();
  }
  ++stalled_polls;
  const nanoseconds still = options_.poll_period * stalled_polls;
  if (still < stall_timeout) return ok();
  return err(DeviceErrorKind::kTimeout,
             fmt::format("motion stalled: position X={:.3f} Y={:.3f} Z={:.3f} mm unchanged for {} (state {})",
                         s.mpos_mm[0], s.mpos_mm[1], s.mpos_mm[2], seconds_text(still), to_string(state)));
}

Status GrblController::await_dwell(nanoseconds stall_timeout) {
  std::optional<AxisValues> last_mm;
  int stalled_polls = 0;
  std::string text;
  // Reads until `deadline`: ok (the dwell's) ends the wait, a new report is judged.
  const auto read_until = [&](WallClock::time_point deadline, bool want_report) -> Expected<bool> {
    const std::size_t reports = reports_seen_;
    while (true) {
      auto r = read_and_dispatch(remaining_until(deadline), &text);
      if (!r) {
        if (r.error().kind == DeviceErrorKind::kTimeout) return false;
        return r.error();
      }
      if (pending_alarm_) {
        transport_->drain();
        return take_alarm(fmt::format("while waiting for '{}'", kDwellSync));
      }
      if (reset_seen_) {
        position_lost_ = true;
        return err(DeviceErrorKind::kProtocol,
                   fmt::format("controller reset unexpectedly while waiting for '{}'", kDwellSync));
      }
      if (r->has_value()) {
        if ((*r)->kind == GrblLineKind::kOk) return true;
        return grbl_error((*r)->code, options_.device, kDwellSync);
      }
      if (want_report && reports_seen_ != reports) return false;
    }
  };
  while (true) {
    auto done = read_until(WallClock::now() + options_.poll_period, false);
    if (!done) return done.error();
    if (*done) return ok();
    if (auto w = transport_->write_byte(grbl_rt::kStatusQuery); !w) return relabel(w.error());
    const std::size_t reports = reports_seen_;
    done = read_until(WallClock::now() + options_.status_timeout, true);
    if (!done) return done.error();
    if (*done) return ok();
    if (reports_seen_ == reports)
      return err(
          DeviceErrorKind::kTimeout,
          fmt::format("motion not finished and no status report within {} (controller not answering '?')",
                      seconds_text(options_.status_timeout)));
    if (auto p = judge_progress(*last_, last_mm, stalled_polls, stall_timeout); !p) return p;
  }
}

Status GrblController::wait_until_idle(nanoseconds stall_timeout) {
  if (options_.sync == SyncMode::kDwell) {
    if (auto s = send_line(kDwellSync); !s) return s;
    return await_dwell(stall_timeout);
  }
  std::optional<AxisValues> last_mm;
  int stalled_polls = 0;
  while (true) {
    clock_->sleep_for(options_.poll_period);
    if (take_emergency_request()) return emergency_abort("during motion");
    auto st = status();
    if (!st) {
      if (st.error().kind == DeviceErrorKind::kTimeout)
        return err(
            DeviceErrorKind::kTimeout,
            fmt::format("motion not finished and no status report within {} (controller not answering '?')",
                        seconds_text(options_.status_timeout)));
      return st.error();
    }
    if (pending_alarm_) return take_alarm("during motion");
    if (st->status.state == GrblState::kIdle) return ok();
    if (auto p = judge_progress(*st, last_mm, stalled_polls, stall_timeout); !p) return p;
  }
}

Status GrblController::stream(const std::vector<std::string>& lines, nanoseconds timeout_per_line) {
  for (const auto& l : lines) require_line_fits(l);
  if (pending_alarm_) return take_alarm("raised earlier; stream not sent");
  commanded_mm_.reset();
  std::deque<std::pair<std::size_t, const std::string*>> in_flight;  // bytes incl. '\n', line
  std::size_t buffered = 0;
  std::optional<DeviceError> first_error;
  std::string text;
  const auto await_one = [&]() -> Status {
    const auto deadline = WallClock::now() + timeout_per_line;
    while (true) {
      auto r = read_asking(deadline, &text);
      if (!r) {
        if (r.error().kind == DeviceErrorKind::kTimeout)
          return err(DeviceErrorKind::kTimeout,
                     fmt::format("no reply to streamed '{}' within {}", *in_flight.front().second,
                                 seconds_text(timeout_per_line)));
        return r.error();
      }
      if (pending_alarm_) {
        transport_->drain();
        return take_alarm("while streaming");
      }
      if (!r->has_value()) continue;
      const auto [bytes, sent] = in_flight.front();
      in_flight.pop_front();
      buffered -= bytes;
      if ((*r)->kind == GrblLineKind::kError && !first_error)
        first_error = grbl_error((*r)->code, options_.device, *sent);
      return ok();
    }
  };
  for (const auto& l : lines) {
    if (first_error) break;  // after an error: stop sending; buffered lines still run
    const std::size_t bytes = l.size() + 1;
    while (!in_flight.empty() && buffered + bytes > kGrblRxBufferBytes)
      if (auto s = await_one(); !s) return s;
    if (first_error) break;
    if (auto w = transport_->write_line(l); !w) return w.error();
    in_flight.emplace_back(bytes, &l);
    buffered += bytes;
  }
  while (!in_flight.empty())
    if (auto s = await_one(); !s) return s;
  if (first_error) return *first_error;
  return ok();
}

Status GrblController::home() {
  auto s = send_and_wait_ok("$H", options_.homing_timeout);
  if (!s) return s;
  position_lost_ = false;
  commanded_mm_.reset();
  return ok();
}

Status GrblController::unlock() {
  auto s = send_and_wait_ok("$X", options_.command_timeout);
  commanded_mm_.reset();
  return s;
}

Status GrblController::jog(const AxisTargets& delta_mm, double feed_mm_per_min) {
  require_finite(delta_mm, "jog distance");
  if (delta_mm.empty()) return ok();
  if (auto s = ensure_settings(); !s) return s;
  AxisValues from{};
  if (commanded_mm_) {
    from = *commanded_mm_;
  } else {
    auto p = position_mm();
    if (!p) return p.error();
    from = *p;
  }
  AxisValues to = from;
  for (std::size_t i = 0; i < 3; ++i)
    if (delta_mm[static_cast<int>(i)]) to[i] += *delta_mm[static_cast<int>(i)];
  if (!position_lost_) {
    if (auto c = check_move(to, delta_mm, feed_mm_per_min); !c) return c;
  }
  commanded_mm_.reset();  // a jog runs asynchronously and may be cancelled
  return send_and_wait_ok("$J=G91" + axis_words(delta_mm) + " F" + format_grbl_number(feed_mm_per_min),
                          options_.command_timeout);
}

Status GrblController::jog_cancel() {
  commanded_mm_.reset();
  return transport_->write_byte(grbl_rt::kJogCancel);
}

Status GrblController::feed_hold() {
  commanded_mm_.reset();
  return transport_->write_byte(grbl_rt::kFeedHold);
}

Status GrblController::resume() { return transport_->write_byte(grbl_rt::kCycleStart); }

Status GrblController::emergency_stop() {
  // This reset answers any emergency request standing now.
  if (emergency_ && emergency_->load()) emergency_handled_ = true;
  position_lost_ = true;
  commanded_mm_.reset();
  if (auto w = transport_->write_byte(grbl_rt::kSoftReset); !w) return w;
  auto b = wait_for_banner(options_.reset_timeout);
  if (b) {
    // A banner already on its way when the reset went out (a controller that greets every new
    // connection, as an Arduino reset by the port opening does) ends that wait before GRBL has
    // seen the reset; a status report is answered after it, GRBL taking bytes in order.
    auto st = status();
    if (!st) b = st.error();
  }
  pending_alarm_.reset();  // ALARM:3 is the expected consequence, reported as position lost
  reset_seen_ = false;     // the reset's own banner, when the first one was the greeting
  return b;
}

}  // namespace palp::devices::grbl
