#include "palp/devices/grbl/grbl_stage.hpp"

#include "palp/core/notation.hpp"

namespace palp::devices::grbl {

GrblStage::GrblStage(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
                     GrblStageOptions options)
    : options_(std::move(options)), grbl_(std::move(transport), std::move(clock), options_.grbl) {}

Expected<core::Vector3> GrblStage::position_m() {
  auto p = grbl_.position_mm();
  if (!p) return p.error();
  return core::Vector3(core::mm_to_m((*p)[0]), core::mm_to_m((*p)[1]), core::mm_to_m((*p)[2]));
}

Status GrblStage::move_to(const core::Vector3& p_S_m, double feed_mm_per_min) {
  return grbl_.move_to(
      AxisTargets::all({core::m_to_mm(p_S_m.x()), core::m_to_mm(p_S_m.y()), core::m_to_mm(p_S_m.z())}),
      feed_mm_per_min);
}

Status GrblStage::start_move_to(const core::Vector3& p_S_m, double feed_mm_per_min) {
  return grbl_.start_move_to(
      AxisTargets::all({core::m_to_mm(p_S_m.x()), core::m_to_mm(p_S_m.y()), core::m_to_mm(p_S_m.z())}),
      feed_mm_per_min);
}

Expected<StageReport> GrblStage::report() {
  const auto asked = grbl_.clock().now();
  auto st = grbl_.status();
  if (!st) return st.error();
  const auto answered = grbl_.clock().now();
  StageReport r;
  r.time = asked + (answered - asked) / 2;
  const auto& mm = st->mpos_mm;
  r.p_SO_S = core::Vector3(core::mm_to_m(mm[0]), core::mm_to_m(mm[1]), core::mm_to_m(mm[2]));
  switch (st->status.state) {
    case GrblState::kIdle: r.motion = StageReport::Motion::kIdle; break;
    case GrblState::kRun:
    case GrblState::kJog:
    case GrblState::kHome: r.motion = StageReport::Motion::kMoving; break;
    case GrblState::kHold:
    case GrblState::kDoor: r.motion = StageReport::Motion::kHeld; break;
    case GrblState::kAlarm: r.motion = StageReport::Motion::kAlarm; break;
    default: r.motion = StageReport::Motion::kOther; break;
  }
  return r;
}

Status GrblStage::move_by(const core::Vector3& d_S_m, double feed_mm_per_min) {
  AxisTargets d;
  // Axes that do not move are left out of the G-code line.
  for (int i = 0; i < 3; ++i)
    if (d_S_m(i) != 0.0) d[i] = core::m_to_mm(d_S_m(i));
  return grbl_.move_by(d, feed_mm_per_min);
}

Expected<bool> GrblStage::poll_hold() {
  auto st = grbl_.status();
  if (!st) return st.error();
  return grbl_.held();
}

std::pair<core::Vector3, core::Vector3> GrblStage::travel_m() const {
  core::Vector3 lo, hi;
  for (int i = 0; i < 3; ++i) {
    const auto [a, b] = grbl_.travel_range_mm(i);
    lo(i) = core::mm_to_m(a);
    hi(i) = core::mm_to_m(b);
  }
  return {lo, hi};
}

core::Vector3 GrblStage::max_rate_mm_per_min() const {
  const auto& rates = grbl_.settings().max_rate_mm_per_min;
  return {rates[0], rates[1], rates[2]};
}

Expected<std::unique_ptr<GrblStage>> open_grbl_stage(std::string_view uri, GrblStageOptions options,
                                                     const std::shared_ptr<Clock>& clock,
                                                     const TransportOpener& opener) {
  const DeviceUri parsed = parse_device_uri(uri);
  TransportOptions topts;
  topts.device = options.grbl.device;
  auto t = opener.open(parsed, topts);
  if (!t) return t.error();
  auto stage =
      std::make_unique<GrblStage>(std::move(*t), opener.clock_for(parsed, clock), std::move(options));
  if (auto c = stage->connect(); !c) return c.error();
  return stage;
}

}  // namespace palp::devices::grbl
