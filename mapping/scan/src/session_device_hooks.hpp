#pragma once
// A session's hold watch and stop request on the rig's devices, for as long as it runs: the
// stage tells the watch of feed holds, and every device wait ends on the stop request.

#include <atomic>

#include "palp/devices/positioner.hpp"
#include "palp/mapping/scan/probe_cycle.hpp"

namespace palp::mapping::detail {

class SessionDeviceHooks {
 public:
  SessionDeviceHooks(Rig rig, devices::HoldObserver* watch, const std::atomic<bool>* stop) : rig_(rig) {
    rig_.stage.set_hold_observer(watch);
    rig_.stage.set_stop_request(stop);
    rig_.robot.set_stop_request(stop);
  }
  ~SessionDeviceHooks() {
    rig_.stage.set_hold_observer(nullptr);
    rig_.stage.set_stop_request(nullptr);
    rig_.robot.set_stop_request(nullptr);
  }
  SessionDeviceHooks(const SessionDeviceHooks&) = delete;
  SessionDeviceHooks& operator=(const SessionDeviceHooks&) = delete;

 private:
  Rig rig_;
};

}  // namespace palp::mapping::detail
