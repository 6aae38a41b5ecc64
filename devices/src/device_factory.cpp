#include "palp/devices/device_factory.hpp"

#include "palp/devices/grbl_actuation_unit.hpp"
#include "palp/devices/grbl_stage.hpp"

namespace palp::devices {

Expected<std::unique_ptr<Positioner>> open_positioner(std::string_view uri, std::shared_ptr<Clock> clock,
                                                      const TransportOpener& opener,
                                                      PositionerOpenOptions options) {
  GrblStageOptions grbl;
  if (options.home_if_locked) grbl.grbl.boot_alarm = BootAlarmPolicy::kHome;
  grbl.grbl.reset_on_connect = options.reset_on_connect;
  auto stage = open_grbl_stage(uri, grbl, std::move(clock), opener);
  if (!stage) return stage.error();
  return std::unique_ptr<Positioner>(std::move(*stage));
}

Expected<std::unique_ptr<Robot>> open_robot(std::string_view actuators_uri, std::string_view loadcells_uri,
                                            core::RobotParameters params, LoadCellOptions load_cell_options,
                                            const std::shared_ptr<Clock>& clock,
                                            const TransportOpener& opener) {
  auto act = open_grbl_actuation_unit(actuators_uri, {}, clock, opener);
  if (!act) return act.error();
  auto cells = open_load_cell_board(loadcells_uri, std::move(load_cell_options), clock, opener);
  if (!cells) return cells.error();
  return std::make_unique<Robot>(std::move(*act), std::move(*cells), params);
}

}  // namespace palp::devices
