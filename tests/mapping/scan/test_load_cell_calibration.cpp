// The load-cell calibration procedure on the simulator: true gains and offsets that differ
// per channel and from the config's, masses hung by the simulator, every reading through
// the load-cell device.

#include <atomic>
#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/core/notation.hpp"
#include "palp/devices/sim/calibration_weights.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/procedures/load_cell_calibration.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using ::testing::HasSubstr;
using testing::read_fixture;

// Counts the masses asked for; stops after `limit` hangs when given a stop flag.
class StoppingWeights final : public devices::operator_io::CalibrationWeights {
 public:
  StoppingWeights(devices::operator_io::CalibrationWeights& inner, std::atomic<bool>& stop, int limit)
      : inner_(inner), stop_(stop), limit_(limit) {}
  devices::Status hang(int channel, double mass_g) override {
    if (++hangs >= limit_) stop_.store(true);
    return inner_.hang(channel, mass_g);
  }
  devices::Status remove(int channel) override {
    ++removes;
    return inner_.remove(channel);
  }
  int hangs = 0;
  int removes = 0;

 private:
  devices::operator_io::CalibrationWeights& inner_;
  std::atomic<bool>& stop_;
  int limit_;
};

TEST(LoadCellCalibrationProcedure, RecoversPerChannelGainsAndOffsetsThroughTheDevice) {
  // The slow drift (2 g) moves the zero as it would on the rig, and a tare follows it; without
  // it the zero the tare must find is known exactly. The +-10 g reading noise stays.
  const ScanConfig config = parse_scan_config(
      testing::edit(read_fixture("paper_rig.toml"), "load_cell_g = 10", "load_cell_g = 10\ndrift_g = 0"),
      "paper_rig");
  ASSERT_EQ(config.loadcells.gain_g_per_count[0], 1.0);  // what the driver believes
  auto opened = rig::open_robot_only(config);
  ASSERT_TRUE(opened.has_value());
  auto& world = opened->simulator->world();
  devices::sim::SimulatedWeights weights(world);
  procedures::LoadCellCalibrationOptions options;
  options.mass_g = 200.0;
  auto r =
      procedures::run_load_cell_calibration(opened->robot->load_cells(), weights, *opened->clock, options);
  ASSERT_TRUE(r.has_value()) << r.error().describe();
  const auto& truth = world.config().load_cells;
  // Out of contact and straight the cells carry the pretension only: the tare reads
  // offset + pretension / gain (truth read by the test only).
  const Eigen::Vector3d tau_g = core::newtons_to_grams(1.0) * world.tau_true_n();
  for (std::size_t i = 0; i < 3; ++i) {
    const double gain = truth.gain_g_per_count[i];
    const double zero_counts =
        truth.offset_counts[i] + (truth.pretension_g + tau_g[static_cast<int>(i)]) / gain;
    EXPECT_NEAR(r->channels[i].gain_g_per_count, gain, 0.01 * gain) << "channel " << i + 1;
    EXPECT_NEAR(r->channels[i].offset_counts, zero_counts, 2.0) << "channel " << i + 1;
    // Uniform +-10 g: one reading's std is 10 / sqrt(3) g.
    EXPECT_NEAR(r->channels[i].noise_g, 10.0 / std::sqrt(3.0), 0.8) << "channel " << i + 1;
  }
  EXPECT_EQ(world.hung_masses_g(), (std::array<double, 3>{0.0, 0.0, 0.0}));
}

TEST(LoadCellCalibrationProcedure, AStopTakesTheMassOffAndReportsInterrupted) {
  const ScanConfig config = parse_scan_config(read_fixture("paper_rig.toml"), "paper_rig");
  auto opened = rig::open_robot_only(config);
  ASSERT_TRUE(opened.has_value());
  auto& world = opened->simulator->world();
  devices::sim::SimulatedWeights sim_weights(world);
  std::atomic<bool> stop{false};
  StoppingWeights weights(sim_weights, stop, 2);
  procedures::LoadCellCalibrationOptions options;
  options.mass_g = 200.0;
  options.stop = &stop;
  auto r =
      procedures::run_load_cell_calibration(opened->robot->load_cells(), weights, *opened->clock, options);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, devices::DeviceErrorKind::kInterrupted);
  EXPECT_EQ(weights.hangs, 2);
  EXPECT_EQ(weights.removes, 2);
  EXPECT_EQ(world.hung_masses_g(), (std::array<double, 3>{0.0, 0.0, 0.0}));
}

TEST(LoadCellCalibrationProcedure, AChannelThatDoesNotRespondIsNamed) {
  const ScanConfig config = parse_scan_config(read_fixture("paper_rig.toml"), "paper_rig");
  auto opened = rig::open_robot_only(config);
  ASSERT_TRUE(opened.has_value());
  // Masses that never arrive: an operator who confirmed without hanging anything.
  class Nothing final : public devices::operator_io::CalibrationWeights {
   public:
    devices::Status hang(int, double) override { return devices::ok(); }
    devices::Status remove(int) override { return devices::ok(); }
  } weights;
  procedures::LoadCellCalibrationOptions options;
  options.mass_g = 200.0;
  options.readings = 200;
  auto r =
      procedures::run_load_cell_calibration(opened->robot->load_cells(), weights, *opened->clock, options);
  ASSERT_FALSE(r.has_value());
  EXPECT_THAT(r.error().message, HasSubstr("channel 1"));
  EXPECT_THROW((void)procedures::run_load_cell_calibration(opened->robot->load_cells(), weights,
                                                           *opened->clock, {.mass_g = 0.0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace palp::scan
