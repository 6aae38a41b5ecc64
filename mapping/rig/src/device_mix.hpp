#pragma once
// The rule for a rig's devices, in one place for the configuration's reader (rig_config.cpp)
// and a move of the devices (device_uris.cpp): all of them the in-process simulator, or none.

#include <cstddef>

#include "palp/devices/uri.hpp"

namespace palp::rig::detail {

class DeviceMix {
 public:
  void add(const devices::DeviceUri& uri) {
    if (uri.scheme == devices::DeviceUri::Scheme::kSim) {
      ++simulated_;
    } else if (first_real_ == kNone) {
      first_real_ = total_;
    }
    ++total_;
  }
  bool all_simulated() const { return simulated_ == total_; }
  bool mixed() const { return simulated_ != 0 && simulated_ != total_; }
  // The index (in the order added) of the first device that is not the simulator.
  std::size_t first_real() const { return first_real_; }

 private:
  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::size_t simulated_ = 0;
  std::size_t total_ = 0;
  std::size_t first_real_ = kNone;
};

}  // namespace palp::rig::detail
