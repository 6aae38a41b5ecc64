#pragma once
// Opens a rig's devices by URI and hands them out as capabilities (positioner.hpp,
// robot.hpp), so code above the devices never names a controller family. Which driver
// serves a device is decided here: GRBL 1.1 for the stage and the actuation unit, the
// streaming board for the load cells. Code that needs a family's specifics (the
// `palpate stage` command and its $$ settings, jog, ...) opens that family's class itself.

#include <memory>
#include <string_view>

#include "palp/core/robot_parameters.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/load_cell_board.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/robot.hpp"
#include "palp/devices/transport_factory.hpp"

namespace palp::devices::factory {

// What connecting a stage does when the controller comes up locked (in alarm: it was
// reset, powered up with homing enabled, or stopped by a limit), i.e. its position is not
// known. Unlocking trusts the position as it is; a resumed scan homes instead, since
// its remaining points are positions in the frame the scan started in.
struct PositionerOpenOptions {
  bool home_if_locked = false;  // home (fails if homing is disabled) instead of unlocking
  // Soft-reset the controller on connect even though it answers (aborts whatever it runs;
  // its position may be lost): for a controller known to be left in a bad state.
  bool reset_on_connect = false;
};

// Opens (through `opener`) and connects the stage. Clock: the opener's for the device (a
// simulator's for `sim`), else `clock` (steady when null). Throws core::ConfigError on a
// malformed URI; device failures come back as the error.
Expected<std::unique_ptr<Positioner>> open_positioner(
    std::string_view uri, const std::shared_ptr<Clock>& clock = nullptr,
    const TransportOpener& opener = default_transport_opener(), PositionerOpenOptions options = {});

// Opens and connects both robot devices (actuators first). Throws core::ConfigError on a
// malformed URI, invalid_argument for bad parameters (RobotParameters::validate).
Expected<std::unique_ptr<Robot>> open_robot(std::string_view actuators_uri, std::string_view loadcells_uri,
                                            core::RobotParameters params,
                                            LoadCellOptions load_cell_options = {},
                                            const std::shared_ptr<Clock>& clock = nullptr,
                                            const TransportOpener& opener = default_transport_opener());

}  // namespace palp::devices::factory
