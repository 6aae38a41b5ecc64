#include "palp/devices/grbl/grbl_actuation_unit.hpp"

#include "palp/core/notation.hpp"

namespace palp::devices::grbl {

GrblActuationUnit::GrblActuationUnit(std::unique_ptr<LineTransport> transport, std::shared_ptr<Clock> clock,
                                     GrblActuationUnitOptions options)
    : options_(std::move(options)), grbl_(std::move(transport), std::move(clock), options_.grbl) {}

Expected<core::Vector3> GrblActuationUnit::joint_positions_m() {
  auto p = grbl_.position_mm();
  if (!p) return p.error();
  // Axis X, Y, Z = backbone 1, 2, 3; axis position = q_i (Eq. (1)/(33)).
  return core::Vector3(core::mm_to_m((*p)[0]), core::mm_to_m((*p)[1]), core::mm_to_m((*p)[2]));
}

Status GrblActuationUnit::set_joint_positions_m(const core::Vector3& q_m, double feed_mm_per_min) {
  return grbl_.move_to(
      AxisTargets::all({core::m_to_mm(q_m(0)), core::m_to_mm(q_m(1)), core::m_to_mm(q_m(2))}),
      feed_mm_per_min);
}

Expected<std::unique_ptr<GrblActuationUnit>> open_grbl_actuation_unit(std::string_view uri,
                                                                      GrblActuationUnitOptions options,
                                                                      const std::shared_ptr<Clock>& clock,
                                                                      const TransportOpener& opener) {
  const DeviceUri parsed = parse_device_uri(uri);
  TransportOptions topts;
  topts.device = options.grbl.device;
  auto t = opener.open(parsed, topts);
  if (!t) return t.error();
  auto unit =
      std::make_unique<GrblActuationUnit>(std::move(*t), opener.clock_for(parsed, clock), std::move(options));
  if (auto c = unit->connect(); !c) return c.error();
  return unit;
}

}  // namespace palp::devices::grbl
