#pragma once
// The opener of devices named by URI alone, with no rig configuration (`palpate stage ...`,
// `palpate robot ...`): `sim` URIs are served by a simulator of the paper's rig (the world of
// fixtures/sim_world.toml) on an instant clock, built for this opener alone, so its state is
// not kept from one opener to the next; other URIs by the default opener.

#include <initializer_list>
#include <memory>

#include "palp/devices/clock.hpp"
#include "palp/devices/transport_factory.hpp"
#include "palp/devices/uri.hpp"

namespace palp::devices::sim {
class Simulator;
}

namespace palp::rig {

// Keep it alive while the devices it opened are: their transports must close before it goes.
class DeviceOpener {
 public:
  const devices::TransportOpener& transport_opener() const { return *opener_; }
  // The clock drivers of `uri` wait on (the simulator's for `sim`, else the wall clock).
  std::shared_ptr<devices::Clock> clock_for(const devices::DeviceUri& uri) const {
    return opener_->clock_for(uri);
  }
  // Whether `sim` is served by a simulator of this opener's own.
  bool built_in_simulator() const { return simulator_ != nullptr; }

 private:
  friend DeviceOpener device_opener(std::initializer_list<devices::DeviceUri>,
                                    const devices::TransportOpener*);
  std::shared_ptr<devices::sim::Simulator> simulator_;
  const devices::TransportOpener* opener_ = &devices::default_transport_opener();
};

// The opener of `uris`: `installed` as it is when given (an embedding program's, e.g. a test's
// simulator); else one with its own simulator when any of `uris` is the simulator's; else the
// default opener.
DeviceOpener device_opener(std::initializer_list<devices::DeviceUri> uris,
                           const devices::TransportOpener* installed = nullptr);

}  // namespace palp::rig
