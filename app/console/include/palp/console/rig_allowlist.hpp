#pragma once
// The devices a scan started from the console may open. A configuration reaches the console
// from the page, written by whoever can reach the page; its [devices] URIs are connections the
// console opens and bytes it sends to whatever listens there (a GRBL status query, a soft
// reset). So a console scan opens only the rig its operator named when starting it: the
// devices of `--config` and of the files in the `--configs` folder, each in its own role (a
// stage URI is allowed as devices.stage only), or the in-process simulator (`sim`). Any other
// URI is refused before anything connects.
//
// A device is known by what it reaches (tcp: host and port as written; serial: the device
// path), so a URI that differs only in its options (baud, flow) names the same device.

#include <optional>
#include <set>
#include <string>

#include "palp/console/config_folder.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::console {

class RigAllowlist {
 public:
  RigAllowlist() = default;  // the simulator only
  // `rig_config`: the configuration of --config, if any; `configs`: the --configs folder, read
  // again at each check (the operator may add a file while the console runs).
  RigAllowlist(const std::optional<scan::ScanConfig>& rig_config, ConfigFolder configs);

  // Throws ControlError(403) naming the first of devices.stage, devices.actuators and
  // devices.loadcells whose URI is not the simulator nor one of the operator's.
  void check(const scan::DevicesConfig& devices) const;

 private:
  struct Known {
    std::set<std::string> stage, actuators, loadcells;
  };
  Known known() const;

  Known started_with_;
  ConfigFolder configs_;
};

}  // namespace palp::console
