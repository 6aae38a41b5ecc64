#pragma once
// The rig as the procedures drive it: the stage that carries the sample, the robot (actuation
// unit and load cells) and the clock both are timed by. Borrowed, never owned: open_rig
// (rig_factory.hpp) owns what it opened, and tests hand in fakes. Every procedure of the scan
// and of the rig procedures sees the devices through these capability interfaces only.

#include "palp/devices/clock.hpp"
#include "palp/devices/positioner.hpp"
#include "palp/devices/robot.hpp"

namespace palp::rig {

struct Rig {
  devices::Positioner& stage;
  devices::Robot& robot;
  devices::Clock& clock;
};

}  // namespace palp::rig
