#include "palp/devices/sim/world.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "palp/core/notation.hpp"

namespace palp::devices::sim {
namespace {

Eigen::Vector3d vec(const Array3& a) { return {a[0], a[1], a[2]}; }

}  // namespace

const char* to_string(Unit unit) { return unit == Unit::kStage ? "stage" : "actuators"; }

World::World(WorldConfig config, std::shared_ptr<SimClock> clock)
    : config_((config.validate(), std::move(config))),
      clock_(clock ? std::move(clock) : std::make_shared<SimClock>(config_.clock.mode, config_.clock.factor)),
      stage_(config_.stage, "simulator.stage"),
      actuators_(config_.actuators, "simulator.actuators"),
      phantom_(config_.phantom),
      robot_(config_.robot),
      load_cells_(config_.load_cells, config_.noise),
      R_SK_(Eigen::AngleAxisd(core::deg_to_rad(config_.phantom.yaw_deg), Eigen::Vector3d::UnitZ())
                .toRotationMatrix()) {}

Duration World::note_command() {
  const Duration t = std::max(clock_->now(), last_command_);
  last_command_ = t;
  return t;
}

MoveResult World::queue_move(Unit u, const Eigen::Vector3d& target_mm, double feed, MoveKind kind) {
  std::lock_guard lock(mutex_);
  return unit(u).queue_move(note_command(), target_mm, feed, kind);
}
void World::queue_dwell(Unit u, Duration dwell) {
  std::lock_guard lock(mutex_);
  unit(u).queue_dwell(note_command(), dwell);
}
void World::feed_hold(Unit u) {
  std::lock_guard lock(mutex_);
  unit(u).feed_hold(note_command());
}
void World::resume(Unit u) {
  std::lock_guard lock(mutex_);
  unit(u).resume(note_command());
}
void World::set_overrides(Unit u, int feed_percent, int rapid_percent) {
  std::lock_guard lock(mutex_);
  unit(u).set_overrides(note_command(), feed_percent, rapid_percent);
}
std::pair<int, int> World::overrides(Unit u) const {
  std::lock_guard lock(mutex_);
  return {unit(u).feed_override(), unit(u).rapid_override()};
}
void World::jog_cancel(Unit u) {
  std::lock_guard lock(mutex_);
  unit(u).jog_cancel(note_command());
}
MoveResult World::home(Unit u) {
  std::lock_guard lock(mutex_);
  return unit(u).home(note_command());
}
void World::unlock(Unit u) {
  std::lock_guard lock(mutex_);
  unit(u).unlock(note_command());
}
void World::soft_reset(Unit u) {
  std::lock_guard lock(mutex_);
  unit(u).soft_reset(note_command());
}
void World::raise_alarm(Unit u, int code, bool position_lost) {
  std::lock_guard lock(mutex_);
  unit(u).raise_alarm(note_command(), code, position_lost);
}
void World::schedule_alarm(Unit u, const AlarmFault& fault) {
  std::lock_guard lock(mutex_);
  unit(u).schedule_alarm(note_command(), fault);
}

StageStatus World::status(Unit u) const {
  std::lock_guard lock(mutex_);
  return unit(u).status(clock_->now());
}

Duration World::motion_end_time(Unit u) const {
  std::lock_guard lock(mutex_);
  return unit(u).motion_end_time(clock_->now());
}

bool World::finish_motion(Unit u, std::chrono::steady_clock::duration wall_timeout) {
  const Duration end = motion_end_time(u);
  if (end == Duration::max()) return false;
  if (clock_->advance_to(end)) return true;
  return clock_->wait_until(end, wall_timeout);
}

std::optional<int> World::take_alarm(Unit u) {
  std::lock_guard lock(mutex_);
  const auto event = unit(u).alarm_event(clock_->now());
  auto& reported = alarm_reported_[u == Unit::kStage ? 0 : 1];
  if (!event || event->serial == reported) return std::nullopt;
  reported = event->serial;
  return event->code;
}

Duration World::load_cell_period() const { return load_cells_.period(); }

Duration World::shown_time_locked(Duration sample_time) const {
  // The physics of latency() earlier, but never from before the last command: the models
  // hold no history behind it (a reading due right after a command shows the state it met).
  return std::max(sample_time - load_cells_.latency(), last_command_);
}

LoadCellReading World::read_load_cells() {
  std::lock_guard lock(mutex_);
  const Duration t = clock_->now();
  const std::int64_t k = load_cells_.sample_index(t);
  const Duration shown = shown_time_locked(t);
  return {k, t, load_cells_.counts(cell_load_n(contact_locked(shown)), k, shown)};
}

LoadCellReading World::load_cell_sample(std::int64_t k) {
  std::lock_guard lock(mutex_);
  const Duration t = shown_time_locked(load_cells_.sample_time(k));
  return {k, load_cells_.sample_time(k), load_cells_.counts(cell_load_n(contact_locked(t)), k, t)};
}

void World::set_tip_load(const Eigen::Vector3d& F_load_T_B) {
  if (!F_load_T_B.allFinite()) throw std::invalid_argument("tip load: the force must be finite");
  std::lock_guard lock(mutex_);
  note_command();
  F_load_T_B_ = F_load_T_B;
}

Eigen::Vector3d World::tip_load() const {
  std::lock_guard lock(mutex_);
  return F_load_T_B_;
}

void World::inject_load_cell_fault(int channel, LoadCellFault fault) {
  std::lock_guard lock(mutex_);
  const Duration t = clock_->now();
  const std::int64_t k = load_cells_.sample_index(t);
  const Counts now_counts = load_cells_.counts(cell_load_n(contact_locked(t)), k, t);
  if (channel < 0 || channel > 2) {
    load_cells_.set_fault(channel, fault, 0);  // throws std::out_of_range
  }
  load_cells_.set_fault(channel, fault, now_counts[static_cast<std::size_t>(channel)]);
}

void World::hang_mass(int channel, double mass_g) {
  if (channel < 0 || channel > 2)
    throw std::out_of_range("load cell channel " + std::to_string(channel) + " (0..2)");
  if (!std::isfinite(mass_g) || mass_g < 0.0) {
    throw std::invalid_argument("hung mass must be >= 0 g, got " + std::to_string(mass_g));
  }
  std::lock_guard lock(mutex_);
  note_command();
  hung_mass_g_[static_cast<std::size_t>(channel)] = mass_g;
}

std::array<double, 3> World::hung_masses_g() const {
  std::lock_guard lock(mutex_);
  return hung_mass_g_;
}

Eigen::Vector3d World::cell_load_n(const ContactTruth& c) const {
  return c.tau_n +
         core::grams_to_newtons(1.0) * Eigen::Vector3d(hung_mass_g_[0], hung_mass_g_[1], hung_mass_g_[2]);
}

void World::clear_load_cell_faults() {
  std::lock_guard lock(mutex_);
  load_cells_.clear_faults();
}

ContactTruth World::contact_locked(Duration t) const {
  ContactTruth c;
  c.time = t;
  c.stage_mm = stage_.position_mm(t);
  c.q_mm = actuators_.position_mm(t);
  const Eigen::Vector3d q_m = core::mm_to_m(c.q_mm);
  c.psi = robot_.configuration(q_m);
  const Eigen::Vector3d p_ST_S = robot_.p_ST_S(q_m);
  c.p_ST_S_mm = core::m_to_mm(p_ST_S);
  // K is fixed to the carriage, turned by the yaw: p_KT_K = R_KS (p_ST_S - (MPos + origin)).
  const Eigen::Vector3d p_SK_S_mm = c.stage_mm + vec(config_.phantom.origin_mm);
  c.p_KT_K_mm = R_SK_.transpose() * (c.p_ST_S_mm - p_SK_S_mm);
  // Velocity of the tip relative to the sample (friction direction): the stage's velocity
  // analytically, the tip's from the actuator velocity through the kinematics.
  Eigen::Vector3d v_tip_S = Eigen::Vector3d::Zero();
  const Eigen::Vector3d qdot_mm_per_s = actuators_.velocity_mm_per_s(t);
  if (qdot_mm_per_s.squaredNorm() > 0) {
    constexpr double h = 1e-4;  // s
    const Eigen::Vector3d q2_m = core::mm_to_m(c.q_mm + qdot_mm_per_s * h);
    v_tip_S = (robot_.p_ST_S(q2_m) - p_ST_S) / h;
  }
  const Eigen::Vector3d v_rel_S = v_tip_S - core::mm_to_m(stage_.velocity_mm_per_s(t));
  c.contact =
      phantom_.contact(core::mm_to_m(c.p_KT_K_mm), robot_.tip_radius_m(), R_SK_.transpose() * v_rel_S);
  const Eigen::Matrix3d R_BK = robot_.X_BS().linear() * R_SK_;
  c.F_T_B = R_BK * c.contact.force_K;
  c.normal_B = R_BK * c.contact.normal_K;
  c.F_load_T_B = F_load_T_B_;
  core::Vector6 W_T_B = core::Vector6::Zero();
  // Contact at T and the pulley's thread tied at T: pure forces, no moment (the paper's
  // point-contact model and its Experiment I).
  W_T_B.head<3>() = c.F_T_B + c.F_load_T_B;
  c.tau_n = robot_.actuation_forces_n(c.psi, W_T_B);  // Eq. (15)
  return c;
}

ContactTruth World::contact() const {
  std::lock_guard lock(mutex_);
  return contact_locked(clock_->now());
}

ContactTruth World::contact_at(Duration t) const {
  std::lock_guard lock(mutex_);
  if (t < last_command_ || t > clock_->now())
    throw std::invalid_argument("world: the truth is known from the last command until now only");
  return contact_locked(t);
}

core::Configuration World::psi() const { return contact().psi; }
Eigen::Vector3d World::tau_true_n() const { return contact().tau_n; }
Eigen::Vector3d World::tip_in_stage_mm() const { return contact().p_ST_S_mm; }

Eigen::Vector2d World::stage_xy_over_sample_mm(const Eigen::Vector2d& p_K_mm) const {
  const Eigen::Vector3d tip = tip_in_stage_mm();
  const Eigen::Vector2d p_K_S_mm = R_SK_.topLeftCorner<2, 2>() * p_K_mm;
  return tip.head<2>() - Eigen::Vector2d(config_.phantom.origin_mm[0], config_.phantom.origin_mm[1]) -
         p_K_S_mm;
}

Eigen::Vector2d World::sample_xy_under_tip_mm(const Eigen::Vector2d& stage_xy_mm) const {
  const Eigen::Vector3d tip = tip_in_stage_mm();
  const Eigen::Vector2d p_S_mm = tip.head<2>() -
                                 Eigen::Vector2d(config_.phantom.origin_mm[0], config_.phantom.origin_mm[1]) -
                                 stage_xy_mm;
  return R_SK_.topLeftCorner<2, 2>().transpose() * p_S_mm;
}

std::vector<Eigen::Vector2d> World::inclusion_stage_xy_mm() const {
  std::vector<Eigen::Vector2d> out;
  for (const auto& b : config_.phantom.inclusions) out.push_back(stage_xy_over_sample_mm({b.x_mm, b.y_mm}));
  return out;
}

double World::contact_stage_z_mm(const Eigen::Vector2d& stage_xy_mm) const {
  const Eigen::Vector3d tip = tip_in_stage_mm();
  const Eigen::Vector3d o = vec(config_.phantom.origin_mm);
  const double R_m = robot_.tip_radius_m();
  // The sphere's centre in K: its x, y do not depend on the stage's Z (the yaw is about z).
  const Eigen::Vector2d c_xy_m = core::mm_to_m(sample_xy_under_tip_mm(stage_xy_mm));
  const PhantomSurface& top = phantom_.surface();
  // The centre's height at which it is R from the top along the normal: R / n_z above the
  // top is exact on a plane; on a curved top a few Newton steps on the signed distance
  // (whose derivative along z is n_z at the foot) settle it.
  double cz_m = top.height_m(c_xy_m.x(), c_xy_m.y()) + R_m / top.normal_K(c_xy_m.x(), c_xy_m.y()).z();
  for (int i = 0; i < 8; ++i) {
    const SurfaceFoot foot = top.project({c_xy_m.x(), c_xy_m.y(), cz_m});
    const double step = (R_m - foot.distance_m) / foot.normal_K.z();
    cz_m += step;
    if (std::abs(step) < 1e-12) break;
  }
  return tip.z() - o.z() - core::m_to_mm(cz_m);
}

}  // namespace palp::devices::sim
