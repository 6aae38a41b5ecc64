#include <chrono>
#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include "eigen_testing.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/force_sensor.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/statics.hpp"
#include "palp/devices/sim/world.hpp"
#include "palp/devices/sim/world_config_toml.hpp"

namespace palp::devices::sim {
namespace {

using namespace std::chrono_literals;
using Eigen::Vector3d;

const core::Configuration kProbePsi{core::deg_to_rad(60.0), 0.0};

WorldConfig quiet_paper_world() {
  WorldConfig c = paper_world_config();
  c.noise.load_cell_g = 0.0;
  c.noise.drift_g = 0.0;
  c.phantom.modulus_field.relative_std = 0.0;
  return c;
}

// Moves the actuators to the probing configuration and waits (instant clock).
void hold_probe_configuration(World& world) {
  const Vector3d q_mm =
      core::joint_positions(world.robot().parameters(), kProbePsi) / core::kMetresPerMillimetre;
  ASSERT_EQ(world.queue_move(Unit::kActuators, q_mm, 300, MoveKind::kFeed), MoveResult::kQueued);
  ASSERT_TRUE(world.finish_motion(Unit::kActuators));
}

void move_stage(World& world, const Vector3d& target_mm) {
  ASSERT_EQ(world.queue_move(Unit::kStage, target_mm, 1200, MoveKind::kFeed), MoveResult::kQueued);
  ASSERT_TRUE(world.finish_motion(Unit::kStage));
}

Vector3d grams(const Counts& c, const LoadCellConfig& lc) {
  Vector3d g;
  for (int i = 0; i < 3; ++i) g[i] = (c[i] - lc.offset_counts[i]) * lc.gain_g_per_count[i];
  return g;
}

TEST(WorldConfigToml, EmptyTableGivesTheDefaults) {
  const WorldConfig c = world_config_from_toml(toml::table{});
  EXPECT_EQ(c.clock.mode, ClockMode::kInstant);
  EXPECT_EQ(c.stage.max_mm[0], WorldConfig{}.stage.max_mm[0]);
  EXPECT_EQ(c.noise.seed, c.seed + 1);
  EXPECT_TRUE(c.phantom.inclusions.empty());
}

TEST(WorldConfigToml, ErrorsNameTheFullKey) {
  auto key_of = [](const std::string& text) -> std::string {
    const toml::table file = toml::parse(text);
    try {
      (void)world_config_from_toml(*file["simulator"].as_table());
    } catch (const core::ConfigError& e) {
      return e.key();
    }
    return "(no error)";
  };
  EXPECT_EQ(key_of("[simulator.phantom]\ncolour = 'red'\n"), "simulator.phantom.colour");
  EXPECT_EQ(key_of("[simulator.phantom]\nthickness_mm = 'thick'\n"), "simulator.phantom.thickness_mm");
  EXPECT_EQ(key_of("[simulator.phantom]\npoisson_ratio = 0.7\n"), "simulator.phantom.poisson_ratio");
  EXPECT_EQ(key_of("[simulator.stage]\nmax_mm = [1, 2]\n"), "simulator.stage.max_mm");
  EXPECT_EQ(key_of("[simulator.clock]\nmode = 'fast'\n"), "simulator.clock.mode");
  EXPECT_EQ(key_of("[simulator]\nbogus = 1\n"), "simulator.bogus");
  EXPECT_EQ(key_of("[simulator.load_cells]\nadc_bits = 40\n"), "simulator.load_cells.adc_bits");
  EXPECT_EQ(
      key_of("[[simulator.phantom.inclusions]]\nx_mm = 1\ny_mm = 10\ndiameter_mm = 6\ndepth_mm = 0.5\n"),
      "simulator.phantom.inclusions[0].x_mm");
  EXPECT_EQ(key_of("[[simulator.phantom.inclusions]]\nx_mm = 20\ny_mm = 10\ndiameter_mm = 6\n"),
            "simulator.phantom.inclusions[0].depth_mm");
  EXPECT_EQ(key_of("[simulator.robot.mount]\nrpy_deg = [0, 'a', 0]\n"), "simulator.robot.mount.rpy_deg[1]");
}

TEST(WorldConfigToml, FixtureIsThePaperWorld) {
  const WorldConfig c = world_config_from_file(std::string(PALP_FIXTURES_DIR) + "/sim_world.toml");
  const WorldConfig paper = paper_world_config();
  ASSERT_EQ(c.phantom.inclusions.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(c.phantom.inclusions[i].x_mm, paper.phantom.inclusions[i].x_mm);
    EXPECT_EQ(c.phantom.inclusions[i].diameter_mm, paper.phantom.inclusions[i].diameter_mm);
    EXPECT_EQ(c.phantom.inclusions[i].depth_mm, 0.5);
  }
  EXPECT_EQ(c.robot.mount.translation_mm, paper.robot.mount.translation_mm);
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.noise.seed, 8u);
}

TEST(World, ProbeGeometryOfThePaperWorld) {
  World world(quiet_paper_world());
  hold_probe_configuration(world);
  EXPECT_NEAR(world.psi().theta_L_rad, kProbePsi.theta_L_rad, 1e-6);
  EXPECT_MATRIX_NEAR(world.tip_in_stage_mm(), Vector3d(95, 40, 40), 0.1);
  // Contact normal in B is -x_B with the default mount.
  EXPECT_MATRIX_NEAR(world.contact().normal_B, Vector3d(-1, 0, 0), 1e-12);
  const auto balls = world.inclusion_stage_xy_mm();
  ASSERT_EQ(balls.size(), 3u);
  EXPECT_NEAR(balls[0].x(), 75.0, 0.1);
  EXPECT_NEAR(balls[2].x(), 25.0, 0.1);
  EXPECT_NEAR(balls[1].y(), 22.5, 0.1);
  EXPECT_NEAR(world.contact_stage_z_mm({50, 10}), 23.5, 0.1);
}

TEST(World, ContactForceAndTauFollowTheIndentation) {
  WorldConfig cfg = quiet_paper_world();
  World world(cfg);
  hold_probe_configuration(world);
  const Eigen::Vector2d xy(60.0, 12.0);  // background, away from the balls
  const double z0 = world.contact_stage_z_mm(xy);
  move_stage(world, {xy.x(), xy.y(), z0 - 2.0});
  const ContactTruth free = world.contact();
  EXPECT_FALSE(free.contact.in_contact);
  EXPECT_EQ(free.F_T_B.norm(), 0.0);
  // Out of contact, tau is Eq. (15) with no wrench, and the cells add the pretension.
  const Vector3d tau0 = core::actuation_forces(world.robot().parameters(), free.psi, core::Vector6::Zero());
  EXPECT_MATRIX_NEAR(free.tau_n, tau0, 1e-12);
  const Vector3d g0 = grams(world.read_load_cells().counts, cfg.load_cells);
  const Vector3d expected_g = (tau0 / core::kNewtonsPerGramForce).array() + cfg.load_cells.pretension_g;
  EXPECT_MATRIX_NEAR(g0, expected_g, 0.5 + 1e-9);

  double previous = 0.0;
  for (double depth : {0.1, 0.25, 0.5}) {
    move_stage(world, {xy.x(), xy.y(), z0 + depth});
    const ContactTruth c = world.contact();
    ASSERT_TRUE(c.contact.in_contact);
    EXPECT_NEAR(c.contact.penetration_m, core::mm_to_m(depth), 1e-6);
    EXPECT_GT(c.contact.normal_force_n, previous);
    previous = c.contact.normal_force_n;
    EXPECT_EQ(c.contact.friction_force_K.norm(), 0.0);  // at rest
    core::Vector6 W = core::Vector6::Zero();
    W.head<3>() = c.F_T_B;
    EXPECT_MATRIX_NEAR(c.tau_n, core::actuation_forces(world.robot().parameters(), c.psi, W), 1e-12);
  }
  const double force_g = core::newtons_to_grams(previous);
  EXPECT_GT(force_g, 3.0);
  EXPECT_LT(force_g, 40.0);
}

TEST(World, SensorRecoversTheNormalForceWithinNoise) {
  WorldConfig cfg = paper_world_config();  // +-10 g noise, drift, random modulus
  World world(cfg);
  hold_probe_configuration(world);
  const core::IntrinsicForceSensor sensor(world.robot().parameters());
  const auto average_tau = [&](int n) {
    Vector3d sum = Vector3d::Zero();
    for (int i = 0; i < n; ++i) {
      world.clock()->sleep_for(world.load_cell_period());
      sum += grams(world.read_load_cells().counts, cfg.load_cells);
    }
    return Vector3d(sum / n * core::kNewtonsPerGramForce);
  };
  for (const Eigen::Vector2d& xy : {Eigen::Vector2d(50.0, 22.5), Eigen::Vector2d(60.0, 12.0)}) {
    const double z0 = world.contact_stage_z_mm(xy);
    move_stage(world, {xy.x(), xy.y(), z0 - 1.0});
    const Vector3d tare = average_tau(40);
    move_stage(world, {xy.x(), xy.y(), z0 + 0.5});
    const ContactTruth truth = world.contact();
    const Vector3d tau = average_tau(40);
    const auto sensed =
        sensor.sense(world.psi(), tau, core::WrenchPrior::frictionless_normal(truth.normal_B), tare);
    const double estimated_g = core::newtons_to_grams(sensed.force_B().dot(truth.normal_B));
    const double true_g = core::newtons_to_grams(truth.contact.normal_force_n);
    EXPECT_NEAR(estimated_g, true_g, 2.5) << "at stage " << xy.transpose();
  }
}

TEST(World, LoadCellsAreDeterministicQuantisedAndFaultable) {
  WorldConfig cfg = paper_world_config();
  World world(cfg);
  const LoadCellReading a = world.load_cell_sample(17);
  const LoadCellReading b = world.load_cell_sample(17);
  EXPECT_EQ(a.counts, b.counts);
  EXPECT_EQ(a.time, world.load_cell_period() * 17);
  world.inject_load_cell_fault(1, LoadCellFault::kSaturated);
  world.inject_load_cell_fault(2, LoadCellFault::kStuck);
  const Counts stuck = world.read_load_cells().counts;
  EXPECT_EQ(stuck[1], world.load_cells().adc_max());
  bool channel0_changes = false;
  for (int i = 0; i < 20; ++i) {
    world.clock()->sleep_for(world.load_cell_period());
    const Counts c = world.read_load_cells().counts;
    EXPECT_EQ(c[2], stuck[2]);
    EXPECT_EQ(c[1], 2047);
    channel0_changes = channel0_changes || c[0] != stuck[0];
  }
  EXPECT_TRUE(channel0_changes);  // +-10 g noise at 1 g per count
  world.clear_load_cell_faults();
  EXPECT_LT(world.read_load_cells().counts[1], 2047);
  EXPECT_THROW(world.inject_load_cell_fault(3, LoadCellFault::kStuck), std::out_of_range);
  // Saturation of a real overload: a huge pretension pins every channel at the ADC limit.
  cfg.load_cells.pretension_g = 1e5;
  World overloaded(cfg);
  EXPECT_EQ(overloaded.read_load_cells().counts, (Counts{2047, 2047, 2047}));
}

TEST(World, ScheduledAlarmIsReportedOnce) {
  World world(quiet_paper_world());
  world.schedule_alarm(Unit::kStage, AlarmFault{1, 0, 0.5, true});
  ASSERT_EQ(world.queue_move(Unit::kStage, {50, 45, 0}, 600, MoveKind::kFeed), MoveResult::kQueued);
  EXPECT_FALSE(world.take_alarm(Unit::kStage).has_value());
  ASSERT_TRUE(world.finish_motion(Unit::kStage));
  EXPECT_EQ(world.take_alarm(Unit::kStage), std::optional<int>(1));
  EXPECT_FALSE(world.take_alarm(Unit::kStage).has_value());
  const StageStatus s = world.status(Unit::kStage);
  EXPECT_EQ(s.state, StageState::kAlarm);
  EXPECT_NEAR(s.position_mm.y(), 35.0, 1e-6);
  EXPECT_GT(world.now(), 1s);  // simulated time accounted
  world.unlock(Unit::kStage);
  EXPECT_EQ(world.queue_move(Unit::kStage, {50, 60, 0}, 600, MoveKind::kFeed), MoveResult::kSoftLimitAlarm);
  EXPECT_EQ(world.take_alarm(Unit::kStage), std::optional<int>(2));
}

}  // namespace
}  // namespace palp::devices::sim
