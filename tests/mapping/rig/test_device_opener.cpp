// The opener of devices named by URI alone (the stage and robot commands): a simulator of its
// own for `sim` URIs, the default opener otherwise, an installed one as it is.

#include <chrono>
#include <memory>

#include <gtest/gtest.h>

#include "palp/devices/sim/clock.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/devices/transport_factory.hpp"
#include "palp/mapping/rig/device_opener.hpp"

namespace palp::rig {
namespace {

devices::TransportOptions stage_options() {
  devices::TransportOptions o;
  o.device = "stage";
  return o;
}

const devices::DeviceUri kSim = devices::parse_device_uri("sim");
const devices::DeviceUri kTcp = devices::parse_device_uri("tcp://127.0.0.1:5023");

TEST(DeviceOpener, ASimURIGetsASimulatorOfItsOwnOnAnInstantClock) {
  ASSERT_FALSE(devices::default_transport_opener().open(kSim, stage_options()));
  const DeviceOpener d = device_opener({kTcp, kSim});
  EXPECT_TRUE(d.built_in_simulator());
  EXPECT_NE(&d.transport_opener(), &devices::default_transport_opener());
  auto stage = d.transport_opener().open(kSim, stage_options());
  ASSERT_TRUE(stage) << stage.error().describe();
  // Its clock is the simulator's, instant: time moves when asked, no waiting.
  auto* clock = dynamic_cast<devices::sim::SimClock*>(d.clock_for(kSim).get());
  ASSERT_NE(clock, nullptr);
  EXPECT_TRUE(clock->advance_to(std::chrono::hours(1)));
  // A real device next to it keeps the wall clock.
  EXPECT_EQ(dynamic_cast<devices::sim::SimClock*>(d.clock_for(kTcp).get()), nullptr);
}

TEST(DeviceOpener, EachOpenerHasItsOwnSimulator) {
  const DeviceOpener first = device_opener({kSim});
  const DeviceOpener second = device_opener({kSim});
  EXPECT_NE(&first.transport_opener(), &second.transport_opener());
  EXPECT_NE(first.clock_for(kSim), second.clock_for(kSim));
}

TEST(DeviceOpener, NoSimURIGetsTheDefaultOpener) {
  const DeviceOpener d = device_opener({kTcp});
  EXPECT_FALSE(d.built_in_simulator());
  EXPECT_EQ(&d.transport_opener(), &devices::default_transport_opener());
  EXPECT_FALSE(device_opener({}).built_in_simulator());
}

TEST(DeviceOpener, AnInstalledOpenerIsUsedAsItIs) {
  devices::sim::Simulator sim(devices::sim::SimulatorConfig{});
  const DeviceOpener d = device_opener({kSim}, &sim.opener());
  EXPECT_FALSE(d.built_in_simulator());
  EXPECT_EQ(&d.transport_opener(), &sim.opener());
  EXPECT_EQ(d.clock_for(kSim), sim.clock());
}

TEST(DeviceOpener, MovedItKeepsServingTheSimulator) {
  DeviceOpener moved = device_opener({kSim});
  const DeviceOpener d = std::move(moved);
  EXPECT_TRUE(d.built_in_simulator());
  EXPECT_TRUE(d.transport_opener().open(kSim, stage_options()));
}

}  // namespace
}  // namespace palp::rig
