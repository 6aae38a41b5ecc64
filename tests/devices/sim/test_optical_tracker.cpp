// The simulated optical tracker (the true robot's end disk, with orientation noise) and the
// calibration masses the simulator hangs on a backbone.

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "palp/core/kinematic_calibration.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/sim/calibration_weights.hpp"
#include "palp/devices/sim/optical_tracker.hpp"
#include "palp/devices/sim/world.hpp"

namespace palp::devices::sim {
namespace {

// The true robot of the paper's rig, commanded by the nominal model to theta_L = 40 deg.
std::unique_ptr<World> bent_paper_robot() {
  WorldConfig c = paper_world_config();
  c.robot.kappa = 1.169;
  c.robot.theta_c_deg = 15.21;
  auto world = std::make_unique<World>(c);
  core::RobotParameters nominal = core::table_ii_parameters();
  const Eigen::Vector3d q_mm =
      core::joint_positions(nominal, {core::deg_to_rad(40.0), core::deg_to_rad(30.0)}) /
      core::kMetresPerMillimetre;
  EXPECT_EQ(world->queue_move(Unit::kActuators, q_mm, 300, MoveKind::kFeed), MoveResult::kQueued);
  EXPECT_TRUE(world->finish_motion(Unit::kActuators));
  return world;
}

TEST(OpticalTracker, MeasuresTheTrueRobotNotTheCommand) {
  const auto owned = bent_paper_robot();
  const World& world = *owned;
  OpticalTracker tracker(world, 0.0, 1, 0.0);
  auto pose = tracker.measure();
  ASSERT_TRUE(pose.has_value());
  // Eq. (32): the nominal command for 40 deg bends the true robot to (40 + 15.21) / 1.169.
  EXPECT_NEAR(core::rad_to_deg(core::theta_L_from_end_disk(pose->R_BE)), (40.0 + 15.21) / 1.169, 1e-6);
}

TEST(OpticalTracker, NoiseHasTheConfiguredSpreadAndIsSeeded) {
  const auto owned = bent_paper_robot();
  const World& world = *owned;
  const double truth = (40.0 + 15.21) / 1.169;
  OpticalTracker tracker(world, 0.2, 5);
  double sum = 0.0, sum2 = 0.0;
  constexpr int n = 2000;
  std::vector<double> first;
  for (int i = 0; i < n; ++i) {
    const double e = core::rad_to_deg(core::theta_L_from_end_disk(tracker.measure()->R_BE)) - truth;
    if (i < 5) first.push_back(e);
    sum += e;
    sum2 += e * e;
  }
  const double mean = sum / n;
  const double std = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.02);
  EXPECT_NEAR(std, 0.2, 0.02);
  OpticalTracker again(world, 0.2, 5);
  OpticalTracker other(world, 0.2, 6);
  for (int i = 0; i < 5; ++i) {
    const double e = core::rad_to_deg(core::theta_L_from_end_disk(again.measure()->R_BE)) - truth;
    EXPECT_DOUBLE_EQ(e, first[static_cast<std::size_t>(i)]);
  }
  EXPECT_NE(core::rad_to_deg(core::theta_L_from_end_disk(other.measure()->R_BE)) - truth, first[0]);
  EXPECT_THROW(OpticalTracker(world, -0.1), std::invalid_argument);
}

TEST(SimulatedWeights, AHungMassLoadsOnlyItsCell) {
  WorldConfig c = paper_world_config();
  c.noise.load_cell_g = 0.0;
  c.noise.drift_g = 0.0;
  c.load_cells.gain_g_per_count = {0.5, 0.25, 2.0};
  World world(c);
  SimulatedWeights weights(world);
  const Counts before = world.read_load_cells().counts;
  ASSERT_TRUE(weights.hang(1, 100.0).has_value());
  const Counts loaded = world.read_load_cells().counts;
  EXPECT_EQ(loaded[0], before[0]);
  EXPECT_EQ(loaded[1] - before[1], 400);  // 100 g at 0.25 g/count
  EXPECT_EQ(loaded[2], before[2]);
  EXPECT_EQ(world.hung_masses_g()[1], 100.0);
  ASSERT_TRUE(weights.remove(1).has_value());
  EXPECT_EQ(world.read_load_cells().counts, before);
  EXPECT_THROW(world.hang_mass(3, 1.0), std::out_of_range);
  EXPECT_THROW(world.hang_mass(0, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace palp::devices::sim
