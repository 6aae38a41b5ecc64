// The rig's devices moved to the URIs a command line gives (a resume, a calibration's robot),
// resolved again by the configuration's rule: all of them the simulator, or none.

#include <optional>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "expect_throws_message.hpp"
#include "palp/core/config_error.hpp"
#include "palp/mapping/rig/device_uris.hpp"

namespace palp::rig {
namespace {

using ::testing::ElementsAre;

constexpr const char* kStage = "tcp://127.0.0.1:5023";
constexpr const char* kActuators = "tcp://127.0.0.1:5024";
constexpr const char* kLoadCells = "tcp://127.0.0.1:5025";

DevicesConfig simulated() { return {}; }

DevicesConfig real() {
  DevicesConfig d;
  d.stage = kStage;
  d.actuators = kActuators;
  d.loadcells = kLoadCells;
  d.simulated = false;
  d.named = true;
  return d;
}

TEST(MoveDevices, AllThreeMovedOffTheSimulatorAreRealAndNamed) {
  DevicesConfig d = simulated();
  const auto changes = move_devices(d, {kStage, kActuators, kLoadCells});
  EXPECT_FALSE(d.simulated);
  EXPECT_TRUE(d.named);
  EXPECT_EQ(d.stage, kStage);
  EXPECT_THAT(changes, ElementsAre(std::string("stage sim -> ") + kStage,
                                   std::string("actuators sim -> ") + kActuators,
                                   std::string("loadcells sim -> ") + kLoadCells));
}

TEST(MoveDevices, AllThreeMovedOntoTheSimulatorAreSimulated) {
  DevicesConfig d = real();
  (void)move_devices(d, {"sim", "sim", "sim:loadcells"});
  EXPECT_TRUE(d.simulated);
}

TEST(MoveDevices, NothingGivenOrTheSameURIsChangeNothing) {
  DevicesConfig d = simulated();
  EXPECT_TRUE(move_devices(d, {}).empty());
  EXPECT_TRUE(move_devices(d, {"sim", std::nullopt, "sim"}).empty());
  EXPECT_TRUE(d.simulated);
  EXPECT_FALSE(d.named) << "no URI moved: the devices are still the simulator by default";
}

TEST(MoveDevices, MixingTheSimulatorAndRealDevicesIsRefusedAndChangesNothing) {
  DevicesConfig d = simulated();
  PALP_EXPECT_THROWS_MESSAGE(
      move_devices(d, {kStage, std::nullopt, std::nullopt}), core::ConfigError,
      "--stage/--actuators/--loadcells: the simulator ('sim') cannot be mixed with real devices");
  EXPECT_EQ(d.stage, "sim");
  EXPECT_TRUE(d.simulated);
  DevicesConfig r = real();
  PALP_EXPECT_THROWS_MESSAGE(move_devices(r, {std::nullopt, std::nullopt, "sim"}), core::ConfigError,
                             "the simulator ('sim') cannot be mixed with real devices");
  EXPECT_EQ(r.loadcells, kLoadCells);
}

TEST(MoveDevices, AnEmptyOrMalformedURIIsRefusedNamingTheOption) {
  DevicesConfig d = simulated();
  PALP_EXPECT_THROWS_MESSAGE(move_devices(d, {std::nullopt, "", std::nullopt}), core::ConfigError,
                             "--actuators: empty device URI");
  PALP_EXPECT_THROWS_MESSAGE(move_devices(d, {"bogus://a", kActuators, std::nullopt}), core::ConfigError,
                             "--stage bogus://a: ");
  EXPECT_EQ(d.stage, "sim");
  EXPECT_EQ(d.actuators, "sim");
}

TEST(MoveDevices, TheRobotAloneIsResolvedWithoutTheStage) {
  // A simulated rig's configuration with its robot on real devices (a `palpate sim`'s over TCP):
  // the stage is never opened, so it does not mix.
  DevicesConfig d = simulated();
  (void)move_devices(d, {std::nullopt, kActuators, kLoadCells}, DeviceScope::kRobot);
  EXPECT_FALSE(d.simulated);
  EXPECT_EQ(d.stage, "sim");
  DevicesConfig one = simulated();
  PALP_EXPECT_THROWS_MESSAGE(
      move_devices(one, {std::nullopt, kActuators, std::nullopt}, DeviceScope::kRobot), core::ConfigError,
      "--actuators/--loadcells: the simulator ('sim') cannot be mixed with real devices");
  EXPECT_TRUE(one.simulated);
  EXPECT_THROW(move_devices(one, {kStage, std::nullopt, std::nullopt}, DeviceScope::kRobot),
               std::logic_error);
}

}  // namespace
}  // namespace palp::rig
