#include "palp/devices/factory/device_factory.hpp"

#include "palp/devices/grbl/grbl_actuation_unit.hpp"
#include "palp/devices/grbl/grbl_stage.hpp"

namespace palp::devices::factory {

Expected<std::unique_ptr<Positioner>> open_positioner(std::string_view uri,
                                                      const std::shared_ptr<Clock>& clock,
                                                      const TransportOpener& opener,
                                                      PositionerOpenOptions options) {
  grbl::GrblStageOptions stage_options;
  if (options.home_if_locked) stage_options.grbl.boot_alarm = grbl::BootAlarmPolicy::kHome;
  stage_options.grbl.reset_on_connect = options.reset_on_connect;
  auto stage = grbl::open_grbl_stage(uri, stage_options, clock, opener);
  if (!stage) return stage.error();
  return std::unique_ptr<Positioner>(std::move(*stage));
}

Expected<std::unique_ptr<Robot>> open_robot(std::string_view actuators_uri, std::string_view loadcells_uri,
                                            core::RobotParameters params, LoadCellOptions load_cell_options,
                                            const std::shared_ptr<Clock>& clock,
                                            const TransportOpener& opener) {
  auto act = grbl::open_grbl_actuation_unit(actuators_uri, {}, clock, opener);
  if (!act) return act.error();
  auto cells = open_load_cell_board(loadcells_uri, std::move(load_cell_options), clock, opener);
  if (!cells) return cells.error();
  return std::make_unique<Robot>(std::move(*act), std::move(*cells), params);
}

}  // namespace palp::devices::factory
