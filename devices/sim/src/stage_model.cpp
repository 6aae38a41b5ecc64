#include "palp/devices/sim/stage_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "palp/core/notation.hpp"
#include "palp/devices/grbl/grbl_protocol.hpp"

namespace palp::devices::sim {
namespace {

constexpr double kMinLength_mm = 1e-9;

double seconds(Duration d) { return std::chrono::duration<double>(d).count(); }
Duration from_seconds(double s) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s));
}

// Speed profile along a straight path of length L starting at speed v0 <= vp: accelerate
// at a to vp (or less, triangle), cruise, decelerate at a to rest at L.
struct Profile {
  double v0, vp, a, L;
  double ta = 0, tc = 0, td = 0, sa = 0, sc = 0;

  Profile(double v0_, double vp_, double a_, double L_) : v0(v0_), vp(std::max(vp_, v0_)), a(a_), L(L_) {
    if (L <= 0) return;
    sa = (vp * vp - v0 * v0) / (2 * a);
    double sd = vp * vp / (2 * a);
    if (sa + sd > L) {  // triangle: not enough room to reach vp
      vp = std::max(v0, std::sqrt((2 * a * L + v0 * v0) / 2));
      sa = (vp * vp - v0 * v0) / (2 * a);
      sd = vp * vp / (2 * a);
    }
    sc = std::max(0.0, L - sa - sd);
    ta = (vp - v0) / a;
    tc = vp > 0 ? sc / vp : 0.0;
    td = vp / a;
  }
  double duration() const { return L <= 0 ? 0.0 : ta + tc + td; }
  double s(double tau) const {
    if (L <= 0 || tau <= 0) return 0;
    if (tau < ta) return v0 * tau + a * tau * tau / 2;
    if (tau < ta + tc) return sa + vp * (tau - ta);
    const double u = std::min(tau - ta - tc, td);
    return std::min(L, sa + sc + vp * u - a * u * u / 2);
  }
  double v(double tau) const {
    if (L <= 0 || tau < 0 || tau >= duration()) return 0;
    if (tau < ta) return v0 + a * tau;
    if (tau < ta + tc) return vp;
    return std::max(0.0, vp - a * (tau - ta - tc));
  }
  // Time at which the path length s is reached (s in [0, L]).
  double time_at(double s_target) const {
    if (s_target <= 0) return 0;
    if (s_target >= L) return duration();
    if (s_target < sa) return (-v0 + std::sqrt(v0 * v0 + 2 * a * s_target)) / a;
    if (s_target < sa + sc) return ta + (s_target - sa) / vp;
    const double r = s_target - sa - sc;  // vp u - a u^2/2 = r
    const double disc = std::max(0.0, vp * vp - 2 * a * r);
    return ta + tc + (vp - std::sqrt(disc)) / a;
  }
};

}  // namespace

const char* to_string(StageState state) {
  switch (state) {
    case StageState::kIdle: return "Idle";
    case StageState::kRun: return "Run";
    case StageState::kHold: return "Hold";
    case StageState::kJog: return "Jog";
    case StageState::kHome: return "Home";
    case StageState::kAlarm: return "Alarm";
  }
  return "?";
}

// ---- block helpers (file-local access through a small view) -----------------------------

namespace {

template <typename B>
double path_length(const B& b) {
  return (b.target_mm - b.start_mm).norm();
}
template <typename B>
Profile profile_of(const B& b) {
  return Profile(b.v0_mm_per_s, b.speed_mm_per_s, b.accel_mm_per_s2, path_length(b));
}
template <typename B>
Duration block_len(const B& b) {
  if (b.dwell > Duration::zero()) return b.dwell;
  return from_seconds(profile_of(b).duration());
}
template <typename B>
Duration end_of(const B& b) {
  return b.t0 + block_len(b);
}
template <typename B>
Eigen::Vector3d position_in(const B& b, Duration t) {
  const double L = path_length(b);
  if (L < kMinLength_mm || t <= b.t0) return b.start_mm;
  const double s = profile_of(b).s(seconds(t - b.t0));
  return b.start_mm + (b.target_mm - b.start_mm) * (s / L);
}
template <typename B>
Eigen::Vector3d velocity_in(const B& b, Duration t) {
  const double L = path_length(b);
  if (L < kMinLength_mm || t < b.t0) return Eigen::Vector3d::Zero();
  return (b.target_mm - b.start_mm) / L * profile_of(b).v(seconds(t - b.t0));
}

}  // namespace

StageModel::StageModel(AxesConfig config, std::string name) : config_(config), name_(std::move(name)) {
  config_.validate(name_);
  rest_mm_ = Eigen::Vector3d(config_.initial_mm[0], config_.initial_mm[1], config_.initial_mm[2]);
}

bool StageModel::inside_travel(const Eigen::Vector3d& p) const {
  constexpr double eps = 1e-9;
  for (int i = 0; i < 3; ++i) {
    if (p[i] < config_.min_mm[i] - eps || p[i] > config_.max_mm[i] + eps) return false;
  }
  return true;
}

void StageModel::limits_for(const Eigen::Vector3d& u, double& vmax, double& amax) const {
  vmax = std::numeric_limits<double>::infinity();
  amax = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double c = std::abs(u[i]);
    if (c < 1e-12) continue;
    vmax = std::min(vmax, core::per_min_to_per_s(config_.max_rate_mm_per_min[i]) / c);
    amax = std::min(amax, config_.acceleration_mm_per_s2[i] / c);
  }
  // s(t) -> s(t / k): speeds scale by 1/k, accelerations by 1/k^2.
  const double k = config_.motion_time_scale;
  vmax /= k;
  amax /= k * k;
}

double StageModel::feed_speed(double feed_mm_per_min) const {
  return core::per_min_to_per_s(feed_mm_per_min) / config_.motion_time_scale;
}

double StageModel::effective_speed(const Block& b) const {
  if (b.type != Block::Type::kMove || b.decelerating) return b.speed_mm_per_s;
  switch (b.kind) {
    case MoveKind::kRapid: return b.nominal_mm_per_s * rapid_override_ / 100.0;
    case MoveKind::kFeed: return std::min(b.nominal_mm_per_s * feed_override_ / 100.0, b.rapid_cap_mm_per_s);
    case MoveKind::kJog: return b.nominal_mm_per_s;
  }
  return b.speed_mm_per_s;
}

Duration StageModel::block_duration(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double feed,
                                    MoveKind kind) const {
  const double L = (to - from).norm();
  if (L < kMinLength_mm) return Duration::zero();
  double vmax, amax;
  limits_for((to - from) / L, vmax, amax);
  const double v = kind == MoveKind::kRapid ? vmax : std::min(vmax, feed_speed(feed));
  return from_seconds(Profile(0.0, v, amax, L).duration());
}

std::optional<StageModel::Fault> StageModel::first_fault() const {
  for (const auto& b : blocks_) {
    if (!b.scheduled) break;
    if (b.fault_s_mm) {
      const double tau = profile_of(b).time_at(*b.fault_s_mm);
      return Fault{b.t0 + from_seconds(tau), &b};
    }
  }
  return std::nullopt;
}

const StageModel::Block* StageModel::active_block(Duration t) const {
  for (const auto& b : blocks_) {
    if (!b.scheduled) return nullptr;
    if (t >= b.t0 && t < end_of(b)) return &b;
    if (t < b.t0) return nullptr;
  }
  return nullptr;
}

Duration StageModel::scheduled_end() const {
  Duration end = last_command_;
  for (const auto& b : blocks_) {
    if (!b.scheduled) break;
    end = std::max(end, end_of(b));
  }
  return end;
}

Eigen::Vector3d StageModel::queue_end_mm() const {
  return blocks_.empty() ? rest_mm_ : blocks_.back().target_mm;
}

Eigen::Vector3d StageModel::position_mm(Duration t) const {
  t = std::max(t, last_command_);
  if (alarm_code_ != 0 || blocks_.empty()) return rest_mm_;
  if (const auto f = first_fault(); f && f->time <= t) return position_in(*f->block, f->time);
  Eigen::Vector3d p = rest_mm_;
  for (const auto& b : blocks_) {
    if (!b.scheduled || t < b.t0) return p;
    if (t < end_of(b)) return position_in(b, t);
    p = b.target_mm;
  }
  return p;
}

Eigen::Vector3d StageModel::velocity_mm_per_s(Duration t) const {
  t = std::max(t, last_command_);
  if (alarm_code_ != 0) return Eigen::Vector3d::Zero();
  if (const auto f = first_fault(); f && f->time <= t) return Eigen::Vector3d::Zero();
  const Block* b = active_block(t);
  return b ? velocity_in(*b, t) : Eigen::Vector3d::Zero();
}

StageStatus StageModel::status(Duration t) const {
  t = std::max(t, last_command_);
  StageStatus s;
  s.position_mm = position_mm(t);
  s.velocity_mm_per_s = velocity_mm_per_s(t);
  s.feed_mm_per_min = core::per_s_to_per_min(s.velocity_mm_per_s.norm());
  s.homed = homed_;
  s.position_lost = position_lost_;
  const auto f = first_fault();
  if (alarm_code_ != 0 || (f && f->time <= t)) {
    s.state = StageState::kAlarm;
    s.alarm_code = alarm_code_ != 0 ? alarm_code_ : f->block->fault_code;
    s.position_lost = position_lost_ || (alarm_code_ == 0 && f->block->fault_position_lost);
    return s;
  }
  for (const auto& b : blocks_) {
    if (!b.scheduled || end_of(b) > t) ++s.planned_blocks;
  }
  const Block* active = active_block(t);
  if (held_) {
    s.state = StageState::kHold;
    s.hold_complete = active == nullptr || active->type != Block::Type::kMove;
    return s;
  }
  if (!active) {
    s.state = StageState::kIdle;
    // A completed homing that retire() has not applied yet.
    for (const auto& b : blocks_) {
      if (b.type == Block::Type::kHome && end_of(b) <= t) {
        s.homed = true;
        s.position_lost = false;
      }
    }
    return s;
  }
  if (active->type == Block::Type::kHome)
    s.state = StageState::kHome;
  else if (active->kind == MoveKind::kJog)
    s.state = StageState::kJog;
  else
    s.state = StageState::kRun;
  return s;
}

Duration StageModel::motion_end_time(Duration t) const {
  t = std::max(t, last_command_);
  if (alarm_code_ != 0) return t;
  if (const auto f = first_fault()) return std::max(t, f->time);
  if (held_) {
    // Held with something left to do: only a resume ends it.
    for (const auto& b : blocks_) {
      if (!b.scheduled) return Duration::max();
    }
  }
  return std::max(t, scheduled_end());
}

std::optional<StageModel::AlarmEvent> StageModel::alarm_event(Duration t) const {
  t = std::max(t, last_command_);
  if (alarm_code_ != 0) return AlarmEvent{alarm_code_, alarm_time_, alarm_serial_};
  if (const auto f = first_fault(); f && f->time <= t)
    return AlarmEvent{f->block->fault_code, f->time, alarm_serial_ + 1};
  return std::nullopt;
}

// ---- state changes ----------------------------------------------------------------------

void StageModel::latch_alarm(Duration t, int code, bool position_lost) {
  alarm_code_ = code;
  alarm_time_ = t;
  ++alarm_serial_;
  position_lost_ = position_lost_ || position_lost;
  if (position_lost) homed_ = false;
}

void StageModel::retire(Duration t) {
  t = std::max(t, last_command_);
  if (alarm_code_ == 0) {
    if (const auto f = first_fault(); f && f->time <= t) {
      const Block& b = *f->block;
      rest_mm_ = position_in(b, f->time);
      const int code = b.fault_code;
      const bool lost = b.fault_position_lost;
      blocks_.clear();
      held_ = false;
      latch_alarm(f->time, code, lost);
    }
  }
  while (!blocks_.empty() && blocks_.front().scheduled && end_of(blocks_.front()) <= t) {
    const Block& b = blocks_.front();
    rest_mm_ = b.target_mm;
    if (b.type == Block::Type::kHome) {
      homed_ = true;
      position_lost_ = false;
    }
    blocks_.pop_front();
  }
  last_command_ = t;
}

void StageModel::stop_dead(Duration t) {
  rest_mm_ = position_mm(t);
  blocks_.clear();
  held_ = false;
}

void StageModel::schedule_from(Duration t) {
  Duration next = std::max(t, last_command_);
  for (auto& b : blocks_) {
    if (b.scheduled) {
      next = std::max(next, end_of(b));
      continue;
    }
    if (held_) break;
    b.speed_mm_per_s = effective_speed(b);
    b.scheduled = true;
    b.t0 = next;
    next = end_of(b);
  }
}

void StageModel::bind_fault(Block& b, const AlarmFault& f, Duration t) const {
  const double L = path_length(b);
  double s = std::clamp(f.fraction, 0.0, 1.0) * L;
  if (b.scheduled && t > b.t0) {  // already partly run: fire no earlier than now
    const double covered = profile_of(b).s(seconds(t - b.t0));
    s = std::max(s, covered);
  }
  b.fault_s_mm = s;
  b.fault_code = f.code;
  b.fault_position_lost = f.position_lost;
}

MoveResult StageModel::queue_move(Duration t, const Eigen::Vector3d& target, double feed, MoveKind kind) {
  retire(t);
  if (alarm_code_ != 0) return MoveResult::kLocked;
  if (kind != MoveKind::kRapid && !(std::isfinite(feed) && feed > 0.0)) return MoveResult::kBadFeed;
  if (!target.allFinite()) return MoveResult::kBadFeed;
  const bool inside = inside_travel(target);
  if (!inside && kind == MoveKind::kJog) return MoveResult::kJogOutOfTravel;
  if (!inside && config_.soft_limits) {
    stop_dead(t);
    latch_alarm(t, grbl::grbl_code(grbl::GrblAlarm::kSoftLimit), false);
    return MoveResult::kSoftLimitAlarm;
  }
  Block b;
  b.type = Block::Type::kMove;
  b.kind = kind;
  b.start_mm = queue_end_mm();
  b.target_mm = target;
  const double L = path_length(b);
  if (L < kMinLength_mm) return MoveResult::kQueued;  // GRBL drops zero-length blocks
  limits_for((target - b.start_mm) / L, b.rapid_cap_mm_per_s, b.accel_mm_per_s2);
  b.nominal_mm_per_s = b.rapid_cap_mm_per_s;
  if (kind != MoveKind::kRapid) b.nominal_mm_per_s = std::min(b.rapid_cap_mm_per_s, feed_speed(feed));
  b.speed_mm_per_s = b.nominal_mm_per_s;
  if (!inside) {
    // No soft limits: the machine runs into the hard limit where the path leaves travel.
    double s_exit = L;
    const Eigen::Vector3d u = (target - b.start_mm) / L;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(u[i]) < 1e-12) continue;
      const double bound = u[i] > 0 ? config_.max_mm[i] : config_.min_mm[i];
      s_exit = std::min(s_exit, std::max(0.0, (bound - b.start_mm[i]) / u[i]));
    }
    b.fault_s_mm = s_exit;
    b.fault_code = grbl::grbl_code(grbl::GrblAlarm::kHardLimit);
    b.fault_position_lost = true;
  }
  if (!pending_faults_.empty() && !b.fault_s_mm) {
    auto& f = pending_faults_.front();
    if (f.move_index <= 0) {
      bind_fault(b, f, t);
      pending_faults_.pop_front();
    }
  }
  for (auto& f : pending_faults_) --f.move_index;
  blocks_.push_back(b);
  schedule_from(t);
  return MoveResult::kQueued;
}

void StageModel::queue_dwell(Duration t, Duration dwell) {
  retire(t);
  if (alarm_code_ != 0 || dwell <= Duration::zero()) return;
  Block b;
  b.type = Block::Type::kDwell;
  b.start_mm = b.target_mm = queue_end_mm();
  b.dwell = dwell;
  blocks_.push_back(b);
  schedule_from(t);
}

void StageModel::feed_hold(Duration t) {
  retire(t);
  if (held_ || alarm_code_ != 0) return;
  if (blocks_.empty()) {
    held_ = true;  // GRBL: a hold while idle is complete at once
    return;
  }
  Block& front = blocks_.front();
  if (front.type == Block::Type::kHome) return;  // homing ignores feed hold
  held_ = true;
  for (std::size_t i = 1; i < blocks_.size(); ++i) blocks_[i].scheduled = false;
  if (front.type != Block::Type::kMove || t < front.t0) {
    if (t < front.t0) front.scheduled = false;
    return;  // a dwell finishes; nothing else starts until resume
  }
  const double L = path_length(front);
  const Profile prof = profile_of(front);
  const double tau = seconds(t - front.t0);
  const double s_h = prof.s(tau);
  const double v_h = prof.v(tau);
  const Eigen::Vector3d u = (front.target_mm - front.start_mm) / L;
  const double a = front.accel_mm_per_s2;
  const double s_stop = std::min(L, s_h + v_h * v_h / (2 * a));

  Block decel = front;
  decel.start_mm = front.start_mm + u * s_h;
  decel.target_mm = front.start_mm + u * s_stop;
  decel.v0_mm_per_s = v_h;
  decel.speed_mm_per_s = v_h;
  decel.decelerating = true;
  decel.t0 = t;
  decel.scheduled = true;
  decel.fault_s_mm.reset();
  Block rest = front;
  rest.start_mm = decel.target_mm;
  rest.v0_mm_per_s = 0;
  rest.decelerating = false;
  rest.scheduled = false;
  rest.fault_s_mm.reset();
  if (front.fault_s_mm) {
    const double fs = *front.fault_s_mm;
    if (fs <= s_stop)
      decel.fault_s_mm = std::max(0.0, fs - s_h);
    else
      rest.fault_s_mm = fs - s_stop;
  }
  blocks_.pop_front();
  if (L - s_stop > kMinLength_mm) blocks_.push_front(rest);
  if (s_stop - s_h > kMinLength_mm || decel.fault_s_mm) blocks_.push_front(decel);
}

void StageModel::resume(Duration t) {
  retire(t);
  const Block* active = active_block(t);
  if (!held_ || (active && active->type == Block::Type::kMove))
    return;  // still decelerating: GRBL ignores it
  held_ = false;
  schedule_from(t);
}

void StageModel::set_overrides(Duration t, int feed_percent, int rapid_percent) {
  retire(t);
  feed_percent = std::clamp(feed_percent, 10, 200);
  rapid_percent = rapid_percent >= 100 ? 100 : (rapid_percent >= 50 ? 50 : 25);
  if (feed_percent == feed_override_ && rapid_percent == rapid_override_) return;
  feed_override_ = feed_percent;
  rapid_override_ = rapid_percent;
  if (alarm_code_ != 0 || blocks_.empty() || held_) return;  // a held queue is replanned at resume
  for (std::size_t i = 1; i < blocks_.size(); ++i) blocks_[i].scheduled = false;
  Block& front = blocks_.front();
  const double speed = effective_speed(front);
  if (front.type == Block::Type::kMove && front.scheduled && !front.decelerating && t >= front.t0 &&
      t < end_of(front) && speed != front.speed_mm_per_s) {
    const double L = path_length(front);
    const Profile prof = profile_of(front);
    const double tau = seconds(t - front.t0);
    const double s_done = prof.s(tau);
    if (L - s_done > kMinLength_mm) {
      const Eigen::Vector3d u = (front.target_mm - front.start_mm) / L;
      Block rest = front;
      rest.start_mm = front.start_mm + u * s_done;
      rest.speed_mm_per_s = speed;
      rest.v0_mm_per_s = std::min(prof.v(tau), speed);
      rest.t0 = t;
      if (front.fault_s_mm) rest.fault_s_mm = std::max(0.0, *front.fault_s_mm - s_done);
      front = rest;
    }
  }
  schedule_from(t);
}

void StageModel::jog_cancel(Duration t) {
  retire(t);
  if (blocks_.empty() || blocks_.front().kind != MoveKind::kJog) return;
  held_ = false;
  feed_hold(t);  // decelerate the running jog, unschedule the rest
  // Drop every jog block that has not started; keep the deceleration.
  std::deque<Block> kept;
  for (auto& b : blocks_) {
    if (b.scheduled || b.kind != MoveKind::kJog) kept.push_back(b);
  }
  blocks_ = std::move(kept);
  held_ = false;
  schedule_from(t);
}

MoveResult StageModel::home(Duration t) {
  retire(t);
  stop_dead(t);
  alarm_code_ = 0;
  Block b;
  b.type = Block::Type::kHome;
  b.kind = MoveKind::kFeed;
  b.start_mm = rest_mm_;
  b.target_mm = Eigen::Vector3d(config_.home_mm[0], config_.home_mm[1], config_.home_mm[2]);
  const double L = path_length(b);
  if (L < kMinLength_mm) {
    homed_ = true;
    position_lost_ = false;
    rest_mm_ = b.target_mm;
    return MoveResult::kQueued;
  }
  limits_for((b.target_mm - b.start_mm) / L, b.speed_mm_per_s, b.accel_mm_per_s2);
  b.speed_mm_per_s = std::min(b.speed_mm_per_s, feed_speed(config_.homing_feed_mm_per_min));
  blocks_.push_back(b);
  schedule_from(t);
  return MoveResult::kQueued;
}

void StageModel::unlock(Duration t) {
  retire(t);
  alarm_code_ = 0;
}

void StageModel::soft_reset(Duration t) {
  retire(t);
  const Block* a = active_block(t);
  const bool moving = alarm_code_ == 0 && a && a->type != Block::Type::kDwell;
  stop_dead(t);
  if (moving) latch_alarm(t, grbl::grbl_code(grbl::GrblAlarm::kAbortCycle), true);
}

void StageModel::raise_alarm(Duration t, int code, bool position_lost) {
  retire(t);
  stop_dead(t);
  latch_alarm(t, code, position_lost);
}

void StageModel::schedule_alarm(Duration t, const AlarmFault& fault) {
  retire(t);
  int index = fault.move_index;
  for (auto& b : blocks_) {
    if (b.type != Block::Type::kMove) continue;
    if (index == 0) {
      if (!b.fault_s_mm) bind_fault(b, fault, t);
      return;
    }
    --index;
  }
  AlarmFault rest = fault;
  rest.move_index = index;
  pending_faults_.push_back(rest);
}

}  // namespace palp::devices::sim
