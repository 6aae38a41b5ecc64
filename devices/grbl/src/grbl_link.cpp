#include "palp/devices/grbl/grbl_link.hpp"

#include <algorithm>
#include <deque>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

namespace palp::devices::grbl {
namespace {

using std::chrono::duration_cast;
using std::chrono::milliseconds;
using std::chrono::nanoseconds;
using WallClock = std::chrono::steady_clock;

constexpr std::size_t kMessageHistory = 64;
constexpr milliseconds kMinPollPeriod{200};  // never poll faster than 5 Hz

std::string seconds_text(nanoseconds d) {
  return fmt::format("{:.1f} s", std::chrono::duration<double>(d).count());
}

nanoseconds remaining_until(WallClock::time_point deadline) {
  return std::max(duration_cast<nanoseconds>(deadline - WallClock::now()), nanoseconds::zero());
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

GrblLink::GrblLink(std::unique_ptr<LineTransport> transport, GrblLinkOptions options)
    : transport_(std::move(transport)), options_(std::move(options)) {
  if (!transport_) throw std::logic_error("GrblController: null transport");
  options_.poll_period = std::max(options_.poll_period, kMinPollPeriod);
}

DeviceError GrblLink::err(DeviceErrorKind kind, std::string message, int code) const {
  return make_error(kind, options_.device, std::move(message), code);
}

DeviceError GrblLink::relabel(DeviceError e) const {
  e.device = options_.device;
  return e;
}

int GrblLink::take_pending_alarm() { return std::exchange(pending_alarm_, std::nullopt).value_or(0); }

DeviceError GrblLink::take_alarm(std::string_view context) {
  return grbl_alarm(take_pending_alarm(), options_.device, context);
}

Status GrblLink::take_interruption(Moment moment, std::string_view what) {
  switch (moment) {
    case Moment::kBeforeSending:
      // A banner since the last line is no news here: nothing of this call is lost to it.
      if (pending_alarm_) return take_alarm(fmt::format("raised earlier; {} not sent", what));
      return ok();
    case Moment::kAwaitingAnswer:
      // GRBL flushes its buffers on an alarm and on a reset, so the answers may never come.
      if (pending_alarm_) {
        transport_->drain();  // whatever GRBL still says belongs to the flushed commands
        return take_alarm(what);
      }
      if (reset_seen_) {
        position_lost_ = true;
        return err(DeviceErrorKind::kProtocol, fmt::format("controller reset unexpectedly {}", what));
      }
      return ok();
    case Moment::kFollowingMotion:
      // The motion's lines were answered long ago: there is nothing of ours left to drain.
      if (pending_alarm_) return take_alarm(what);
      return ok();
  }
  return ok();
}

void GrblLink::note_push(const GrblLine& line, const std::string& text) {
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
      ++upsets_seen_;
      remember(text);
      break;
    case GrblLineKind::kBanner:
      banner_ = text;
      reset_seen_ = true;
      ++upsets_seen_;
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

void GrblLink::note_snapshot(const GrblSnapshot& snapshot) {
  last_ = snapshot;
  const GrblState state = snapshot.status.state;
  set_held(state == GrblState::kHold || state == GrblState::kDoor);
}

void GrblLink::set_held(bool held) {
  if (held == held_) return;
  held_ = held;
  if (held) ++holds_seen_;
  if (hold_observer_) hold_observer_->on_hold_changed(held);
}

bool GrblLink::take_emergency_request() {
  if (!emergency_ || !emergency_->load()) {
    emergency_handled_ = false;
    return false;
  }
  return !std::exchange(emergency_handled_, true);
}

DeviceError GrblLink::emergency_abort(std::string_view during) {
  // The reset's own wait for the banner reads through here again; the request is handled.
  auto s = emergency_stop();
  if (!s) return relabel(s.error());
  return err(DeviceErrorKind::kPositionLost,
             fmt::format("emergency stop {}: the controller was reset at once; position lost, home before "
                         "moving",
                         during));
}

Expected<std::optional<GrblLine>> GrblLink::read_and_dispatch(nanoseconds timeout) {
  // Every wait for the controller passes here at least once per poll period.
  if (take_emergency_request()) return emergency_abort("while waiting for the controller");
  auto got = transport_->read_line(timeout);
  if (!got) return relabel(got.error());
  text_ = std::move(*got);
  const GrblLine line = classify_grbl_line(text_);
  if (line.kind == GrblLineKind::kOk || line.kind == GrblLineKind::kError)
    return std::optional<GrblLine>(line);
  note_push(line, text_);
  return std::optional<GrblLine>();
}

// Reads the next line by `deadline`, asking '?' every poll period meanwhile (header comment).
Expected<std::optional<GrblLine>> GrblLink::read_asking(WallClock::time_point deadline) {
  while (true) {
    const auto tick = std::min(deadline, WallClock::now() + options_.poll_period);
    auto r = read_and_dispatch(remaining_until(tick));
    if (r || r.error().kind != DeviceErrorKind::kTimeout || WallClock::now() >= deadline) return r;
    if (auto w = write_realtime(grbl_rt::kStatusQuery); !w) return w.error();
  }
}

Status GrblLink::write_realtime(std::uint8_t byte) {
  if (auto w = transport_->write_byte(byte); !w) return relabel(w.error());
  return ok();
}

Status GrblLink::send_command(std::string_view line, nanoseconds timeout) {
  if (auto s = send_line(line); !s) return s;
  return await_ok(line, timeout);
}

Status GrblLink::send_line(std::string_view line) {
  require_line_fits(line);
  const bool leaves_alarm = line == "$X" || line == "$H";
  if (!leaves_alarm) {
    if (auto i = take_interruption(Moment::kBeforeSending, fmt::format("'{}'", line)); !i) return i;
  }
  if (leaves_alarm) pending_alarm_.reset();
  if (auto w = transport_->write_line(line); !w) return relabel(w.error());
  reset_seen_ = false;
  return ok();
}

Status GrblLink::await_ok(std::string_view line, nanoseconds timeout) {
  const auto deadline = WallClock::now() + timeout;
  while (true) {
    auto r = read_asking(deadline);
    if (!r) {
      if (r.error().kind == DeviceErrorKind::kTimeout)
        return err(DeviceErrorKind::kTimeout,
                   fmt::format("no reply to '{}' within {}", line, seconds_text(timeout)));
      return r.error();
    }
    if (auto i = take_interruption(Moment::kAwaitingAnswer, fmt::format("while waiting for '{}'", line)); !i)
      return i;
    if (!r->has_value()) continue;
    if ((*r)->kind == GrblLineKind::kOk) return ok();
    return grbl_error((*r)->code, options_.device, line);
  }
}

Status GrblLink::wait_for_banner(nanoseconds timeout) {
  const auto deadline = WallClock::now() + timeout;
  reset_seen_ = false;
  while (true) {
    auto r = read_asking(deadline);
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

Status GrblLink::read_settings() {
  if (auto w = transport_->write_line("$$"); !w) return w.error();
  const auto deadline = WallClock::now() + options_.command_timeout;
  while (true) {
    auto r = read_asking(deadline);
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

Status GrblLink::ensure_settings() {
  if (settings_read_) return ok();
  if (auto s = read_settings(); !s) return s;
  settings_read_ = true;
  return ok();
}

Status GrblLink::handle_boot_alarm() {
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

Expected<GrblSnapshot> GrblLink::probe() {
  auto st = status();
  if (!st && st.error().kind == DeviceErrorKind::kTimeout && reset_seen_) st = status();
  return st;
}

Status GrblLink::connect() {
  booted_locked_ = false;
  pending_alarm_.reset();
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

Expected<GrblSnapshot> GrblLink::status() {
  // A host that follows a started move polls here instead of waiting in read_and_dispatch.
  if (take_emergency_request()) return emergency_abort("while following the motion");
  if (auto w = write_realtime(grbl_rt::kStatusQuery); !w) return w.error();
  const auto deadline = WallClock::now() + options_.status_timeout;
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

Status GrblLink::stream(const std::vector<std::string>& lines, nanoseconds timeout_per_line) {
  for (const auto& l : lines) require_line_fits(l);
  if (auto i = take_interruption(Moment::kBeforeSending, "stream"); !i) return i;
  reset_seen_ = false;  // a banner before the first line reset nothing of the stream's
  std::deque<std::pair<std::size_t, const std::string*>> in_flight;  // bytes incl. '\n', line
  std::size_t buffered = 0;
  std::optional<DeviceError> first_error;
  const auto await_one = [&]() -> Status {
    const auto deadline = WallClock::now() + timeout_per_line;
    while (true) {
      auto r = read_asking(deadline);
      if (!r) {
        if (r.error().kind == DeviceErrorKind::kTimeout)
          return err(DeviceErrorKind::kTimeout,
                     fmt::format("no reply to streamed '{}' within {}", *in_flight.front().second,
                                 seconds_text(timeout_per_line)));
        return r.error();
      }
      if (auto i = take_interruption(Moment::kAwaitingAnswer, "while streaming"); !i) return i;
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

Status GrblLink::home() {
  auto s = send_command("$H", options_.homing_timeout);
  if (!s) return s;
  position_lost_ = false;
  return ok();
}

Status GrblLink::unlock() { return send_command("$X", options_.command_timeout); }

Status GrblLink::reset_held_motion() {
  // At Hold:0 no step is being generated, so GRBL's reset keeps the position and raises no
  // alarm: the rest of the move (and the dwell behind it) is dropped. An ALARM:3 anyway
  // (the controller was still moving) marks the position lost, as for any reset in motion.
  transport_->drain();
  if (auto w = write_realtime(grbl_rt::kSoftReset); !w) return w;
  if (auto b = wait_for_banner(options_.reset_timeout); !b) return b;
  set_held(false);
  if (take_pending_alarm() != 0) position_lost_ = true;
  return ok();
}

Status GrblLink::emergency_stop() {
  // This reset answers any emergency request standing now.
  if (emergency_ && emergency_->load()) emergency_handled_ = true;
  position_lost_ = true;
  ++upsets_seen_;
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
