#include "palp/devices/grbl/grbl_controller.hpp"

#include <algorithm>
#include <cmath>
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
using Moment = GrblLink::Moment;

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

GrblControllerOptions with_poll_floor(GrblControllerOptions o) {
  o.poll_period = std::max(o.poll_period, kMinPollPeriod);
  return o;
}

GrblLinkOptions link_options(const GrblControllerOptions& o) {
  GrblLinkOptions l;
  l.device = o.device;
  l.boot_alarm = o.boot_alarm;
  l.reset_on_connect = o.reset_on_connect;
  l.reset_timeout = o.reset_timeout;
  l.command_timeout = o.command_timeout;
  l.status_timeout = o.status_timeout;
  l.poll_period = o.poll_period;
  l.homing_timeout = o.homing_timeout;
  return l;
}

}  // namespace

GrblController::GrblController(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
                               GrblControllerOptions options)
    : options_(with_poll_floor(std::move(options))),
      link_(std::move(transport), link_options(options_)),
      clock_(std::move(clock)) {
  if (!clock_) clock_ = make_steady_clock();
}

GrblController::~GrblController() = default;

DeviceError GrblController::err(DeviceErrorKind kind, std::string message, int code) const {
  return link_.err(kind, std::move(message), code);
}

Status GrblController::drop_held_motion() {
  commanded_mm_.reset();
  return link_.reset_held_motion();
}

Status GrblController::abandon_held_move() {
  if (auto d = drop_held_motion(); !d) return d;
  return err(DeviceErrorKind::kInterrupted,
             link_.position_lost()
                 ? "move abandoned during a feed hold; the controller reported the position lost"
                 : "move abandoned during a feed hold (the rest cancelled, position kept)");
}

Status GrblController::await_motion_ok(std::string_view line) {
  auto deadline = WallClock::now() + options_.command_timeout;
  while (true) {
    const auto tick = std::min(deadline, WallClock::now() + options_.poll_period);
    auto r = link_.read_and_dispatch(remaining_until(tick));
    if (!r) {
      if (r.error().kind != DeviceErrorKind::kTimeout) return r.error();
      if (WallClock::now() >= deadline)
        return err(DeviceErrorKind::kTimeout,
                   fmt::format("no reply to '{}' within {}", line, seconds_text(options_.command_timeout)));
      if (auto h = hold_if_stop_requested(); !h) return h;
      if (auto w = link_.write_realtime(grbl_rt::kStatusQuery); !w) return w;
      continue;
    }
    if (auto i =
            link_.take_interruption(Moment::kAwaitingAnswer, fmt::format("while waiting for '{}'", line));
        !i)
      return i;
    if (!r->has_value()) {
      // A report: while held, the line waits for the operator's cycle start.
      if (link_.held()) {
        deadline = WallClock::now() + options_.command_timeout;
        const auto& last = link_.last_snapshot();
        if (stop_requested() && last && last->status.state == GrblState::kHold && last->status.substate == 0)
          return abandon_held_move();
      }
      continue;
    }
    if ((*r)->kind == GrblLineKind::kOk) return ok();
    return grbl_error((*r)->code, options_.device, line);
  }
}

Status GrblController::send_command(std::string_view line, nanoseconds timeout) {
  return link_.send_command(line, timeout);
}

Status GrblController::connect() {
  commanded_mm_.reset();
  return link_.connect();
}

std::pair<double, double> GrblController::travel_range_mm(int axis) const {
  const double t = link_.settings().max_travel_mm[static_cast<std::size_t>(axis)];
  switch (options_.travel_span) {
    case TravelSpan::kPositive: return {0.0, t};
    case TravelSpan::kNegative: return {-t, 0.0};
    case TravelSpan::kCentered: return {-t / 2.0, t / 2.0};
  }
  return {0.0, t};
}

Expected<GrblSnapshot> GrblController::status() { return link_.status(); }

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

Expected<AxisValues> GrblController::start_of_next_move() {
  // An alarm or a reset since the last move ended voids its target (GRBL may have stopped short).
  if (commanded_mm_ && commanded_upsets_ == link_.upsets_seen()) return *commanded_mm_;
  commanded_mm_.reset();
  return position_mm();
}

Expected<GrblController::MoveLine> GrblController::plan_move(const AxisTargets& words_mm, bool relative,
                                                             double feed_mm_per_min) {
  if (link_.take_emergency_request()) return link_.emergency_abort("before a move");
  if (link_.position_lost())
    return err(DeviceErrorKind::kPositionLost, "position lost (emergency stop or alarm); home before moving");
  if (auto s = link_.ensure_settings(); !s) return s.error();
  auto from = start_of_next_move();
  if (!from) return from.error();
  MoveLine m{"", *from};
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
    if (auto s = link_.send_line(line); !s) return s;
    if (auto s = link_.send_line(kDwellSync); !s) return s;
    if (auto s = await_motion_ok(line); !s) {
      // error:N for the move: its dwell still answers; consume that so replies stay paired.
      if (s.error().kind == DeviceErrorKind::kDeviceError)
        (void)link_.await_ok(kDwellSync, options_.command_timeout);
      return s;
    }
    if (auto w = await_dwell(options_.stall_timeout); !w) return w;
  } else {
    if (auto s = link_.send_line(line); !s) return s;
    if (auto s = await_motion_ok(line); !s) return s;
    if (auto w = wait_until_idle(options_.stall_timeout); !w) return w;
  }
  if (stop_hold_sent_) {
    // The move ended before the hold took: GRBL then sits in a hold while idle.
    auto st = status();
    if (!st) return st.error();
    if (st->status.state == GrblState::kHold) {
      if (auto w = link_.write_realtime(grbl_rt::kCycleStart); !w) return w;
    }
  }
  commanded_mm_ = to;
  commanded_upsets_ = link_.upsets_seen();
  return ok();
}

Status GrblController::start_move_to(const AxisTargets& target_mm, double feed_mm_per_min) {
  if (target_mm.empty()) return ok();
  auto planned = plan_move(target_mm, false, feed_mm_per_min);
  if (!planned) return planned.error();
  // Where the motion ends is known only from the reports from here on.
  commanded_mm_.reset();
  stop_hold_sent_ = false;
  if (auto s = link_.send_line(planned->line); !s) return s;
  return await_motion_ok(planned->line);
}

Status GrblController::halt() {
  auto first = status();
  if (!first) return first.error();
  if (first->status.state == GrblState::kIdle) return ok();
  if (first->status.state == GrblState::kAlarm) return link_.take_alarm("while halting");
  commanded_mm_.reset();
  if (auto w = link_.write_realtime(grbl_rt::kFeedHold); !w) return w;
  // Deceleration takes v / a (tens of milliseconds); poll faster than a move's progress polls.
  const auto poll = std::min<nanoseconds>(options_.poll_period, std::chrono::milliseconds(20));
  std::optional<AxisValues> last_mm;
  nanoseconds unchanged{0};
  while (true) {
    clock_->sleep_for(poll);
    auto st = status();
    if (!st) return st.error();
    if (auto i = link_.take_interruption(Moment::kFollowingMotion, "while halting"); !i) return i;
    if (st->status.state == GrblState::kAlarm) return link_.take_alarm("while halting");
    if (st->status.state == GrblState::kIdle) {
      // The move ended before the hold took: GRBL sits in a hold while idle only if it saw
      // the '!' with motion left; an idle report means there is nothing to drop.
      link_.note_unheld();
      return ok();
    }
    if (st->status.state == GrblState::kHold && st->status.substate == 0) {
      if (auto d = drop_held_motion(); !d) return d;
      if (link_.position_lost())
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
  return link_.write_realtime(grbl_rt::kFeedHold);
}

Status GrblController::judge_progress(const GrblSnapshot& s, std::optional<AxisValues>& last_mm,
                                      int& stalled_polls, nanoseconds stall_timeout) {
  if (auto i = link_.take_interruption(Moment::kFollowingMotion, "during motion"); !i) return i;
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
  const std::string waiting_for = fmt::format("while waiting for '{}'", kDwellSync);
  // Reads until `deadline`: ok (the dwell's) ends the wait, a new report is judged.
  const auto read_until = [&](WallClock::time_point deadline, bool want_report) -> Expected<bool> {
    const std::size_t reports = link_.reports_seen();
    while (true) {
      auto r = link_.read_and_dispatch(remaining_until(deadline));
      if (!r) {
        if (r.error().kind == DeviceErrorKind::kTimeout) return false;
        return r.error();
      }
      if (auto i = link_.take_interruption(Moment::kAwaitingAnswer, waiting_for); !i) return i.error();
      if (r->has_value()) {
        if ((*r)->kind == GrblLineKind::kOk) return true;
        return grbl_error((*r)->code, options_.device, kDwellSync);
      }
      if (want_report && link_.reports_seen() != reports) return false;
    }
  };
  while (true) {
    auto done = read_until(WallClock::now() + options_.poll_period, false);
    if (!done) return done.error();
    if (*done) return ok();
    if (auto w = link_.write_realtime(grbl_rt::kStatusQuery); !w) return w;
    const std::size_t reports = link_.reports_seen();
    done = read_until(WallClock::now() + options_.status_timeout, true);
    if (!done) return done.error();
    if (*done) return ok();
    if (link_.reports_seen() == reports)
      return err(
          DeviceErrorKind::kTimeout,
          fmt::format("motion not finished and no status report within {} (controller not answering '?')",
                      seconds_text(options_.status_timeout)));
    if (auto p = judge_progress(*link_.last_snapshot(), last_mm, stalled_polls, stall_timeout); !p) return p;
  }
}

Status GrblController::wait_until_idle(nanoseconds stall_timeout) {
  if (options_.sync == SyncMode::kDwell) {
    if (auto s = link_.send_line(kDwellSync); !s) return s;
    return await_dwell(stall_timeout);
  }
  std::optional<AxisValues> last_mm;
  int stalled_polls = 0;
  while (true) {
    clock_->sleep_for(options_.poll_period);
    if (link_.take_emergency_request()) return link_.emergency_abort("during motion");
    auto st = status();
    if (!st) {
      if (st.error().kind == DeviceErrorKind::kTimeout)
        return err(
            DeviceErrorKind::kTimeout,
            fmt::format("motion not finished and no status report within {} (controller not answering '?')",
                        seconds_text(options_.status_timeout)));
      return st.error();
    }
    if (auto i = link_.take_interruption(Moment::kFollowingMotion, "during motion"); !i) return i;
    if (st->status.state == GrblState::kIdle) return ok();
    if (auto p = judge_progress(*st, last_mm, stalled_polls, stall_timeout); !p) return p;
  }
}

Status GrblController::stream(const std::vector<std::string>& lines, nanoseconds timeout_per_line) {
  auto s = link_.stream(lines, timeout_per_line);
  commanded_mm_.reset();
  return s;
}

Status GrblController::home() {
  auto s = link_.home();
  if (!s) return s;
  commanded_mm_.reset();
  return ok();
}

Status GrblController::unlock() {
  auto s = link_.unlock();
  commanded_mm_.reset();
  return s;
}

Status GrblController::jog(const AxisTargets& delta_mm, double feed_mm_per_min) {
  require_finite(delta_mm, "jog distance");
  if (delta_mm.empty()) return ok();
  if (auto s = link_.ensure_settings(); !s) return s;
  auto from = start_of_next_move();
  if (!from) return from.error();
  AxisValues to = *from;
  for (std::size_t i = 0; i < 3; ++i)
    if (delta_mm[static_cast<int>(i)]) to[i] += *delta_mm[static_cast<int>(i)];
  if (!link_.position_lost()) {
    if (auto c = check_move(to, delta_mm, feed_mm_per_min); !c) return c;
  }
  commanded_mm_.reset();  // a jog runs asynchronously and may be cancelled
  return link_.send_command("$J=G91" + axis_words(delta_mm) + " F" + format_grbl_number(feed_mm_per_min),
                            options_.command_timeout);
}

Status GrblController::jog_cancel() {
  commanded_mm_.reset();
  return link_.transport().write_byte(grbl_rt::kJogCancel);
}

Status GrblController::feed_hold() {
  commanded_mm_.reset();
  return link_.transport().write_byte(grbl_rt::kFeedHold);
}

Status GrblController::resume() { return link_.transport().write_byte(grbl_rt::kCycleStart); }

Status GrblController::emergency_stop() {
  commanded_mm_.reset();
  return link_.emergency_stop();
}

}  // namespace palp::devices::grbl
