// ProbeCycle on test doubles of the capability interfaces (tests/support): no controller
// protocol and no simulator, only a Positioner, a Robot over an ActuationUnit and
// LoadCells, and a Clock. The sample is a linear spring along the contact normal,
// F_T_B = k (z - z_surface) n for stage z past the surface, and the load cells read the
// actuation forces that hold psi under it (Eq. (15)), so what the cycle finds is exact.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include "fake_actuation_unit.hpp"
#include "fake_load_cells.hpp"
#include "fake_positioner.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/robot_parameters.hpp"
#include "palp/core/statics.hpp"
#include "palp/devices/clock.hpp"
#include "palp/devices/robot.hpp"
#include "palp/mapping/scan/plan/auto_configuration.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"

namespace palp::scan {
namespace {

using devices::DeviceErrorKind;
using devices::FakeActuationUnit;
using devices::FakeLoadCells;
using devices::FakePositioner;
namespace flags = storage::sample_flags;
using ::testing::HasSubstr;

struct SpringRig {
  double surface_z_mm;
  double k_n_per_mm;
  ScanConfig config;
  core::Configuration psi;
  FakePositioner stage{core::Vector3::Zero(), core::Vector3(0.1, 0.1, 0.03),
                       core::Vector3(1000.0, 800.0, 400.0)};
  devices::ManualClock clock;
  std::unique_ptr<devices::Robot> robot;
  std::function<void()> on_read;  // called at every load-cell average

  SpringRig(double surface_z, double k) : surface_z_mm(surface_z), k_n_per_mm(k) {
    config.robot.parameters = core::table_ii_parameters();
    config.geometry.contact_normal_B = core::Vector3(0.0, 0.6, 0.8);
    psi = best_sensing_configuration(config.robot.parameters, config.geometry.contact_normal_B);
    config.robot.configuration = psi;
    config.region.safe_z_mm = 5.0;
    // These fakes read averages, they do not stream: the threshold method's search and
    // indentation are what they test (the curve's stroke is tested on the simulator,
    // test_probe_curve.cpp).
    config.probe.method = ProbeMethod::kThreshold;
    config.tare.policy = TarePolicy::kOnce;
    auto cells = std::make_unique<FakeLoadCells>([this] {
      if (on_read) on_read();
      return tau_N();
    });
    robot = std::make_unique<devices::Robot>(std::make_unique<FakeActuationUnit>(), std::move(cells),
                                             config.robot.parameters);
    if (!robot->set_configuration(psi)) throw std::runtime_error("set_configuration");
  }

  core::Vector3 F_T_B() const {
    const double penetration_mm = std::max(0.0, core::m_to_mm(stage.p_S_m().z()) - surface_z_mm);
    return k_n_per_mm * penetration_mm * config.geometry.contact_normal_B;
  }
  // The actuation forces that hold psi under the spring's force, plus a pretension (common
  // mode, which the sensing ignores).
  core::Vector3 tau_N() const {
    core::Vector6 W_T_B = core::Vector6::Zero();
    W_T_B.head<3>() = F_T_B();
    return core::actuation_forces(config.robot.parameters, psi, W_T_B) + core::Vector3::Constant(2.0);
  }
  rig::Rig rig() { return {stage, *robot, clock}; }
  double threshold_n() const { return core::grams_to_newtons(config.probe.contact_threshold_g); }
};

TEST(ProbeCycleOnFakes, FindsTheSpringSurfaceAndItsStiffness) {
  SpringRig r(12.0, 0.4);
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  auto out = cycle.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(out) << out.error().describe();
  const auto& s = out->sample;
  EXPECT_EQ(s.flags, 0u);
  // Linear force: the interpolated threshold crossing is exact.
  const double contact_z = 12.0 + r.threshold_n() / 0.4;
  EXPECT_NEAR(s.contact_z_mm, contact_z, 1e-6);
  EXPECT_DOUBLE_EQ(s.depth_mm, r.config.probe.depth_mm);
  // Measured at contact + depth: F = threshold + k depth.
  EXPECT_NEAR(s.stiffness_n_per_mm, 0.4 + r.threshold_n() / r.config.probe.depth_mm, 1e-6);
  EXPECT_NEAR(s.normal_force_n, r.threshold_n() + 0.4 * r.config.probe.depth_mm, 1e-6);
  // The instant fakes take no time: the session clock only moved by the settling wait.
  EXPECT_NEAR(s.finished_s - s.started_s, r.config.probe.settle_s, 1e-9);
  // Retracted to clearance above the contact, at the grid point.
  EXPECT_NEAR(core::m_to_mm(r.stage.p_S_m().x()), 40.0, 1e-9);
  EXPECT_NEAR(core::m_to_mm(r.stage.p_S_m().z()), contact_z - r.config.probe.clearance_mm, 1e-9);
}

TEST(ProbeCycleOnFakes, MovesAtThePositionersRatesAndNeverDragsThroughTheSample) {
  SpringRig r(12.0, 0.4);
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  ASSERT_TRUE(cycle.probe(0, 0, 40.0, 30.0, true));
  ASSERT_TRUE(cycle.probe(1, 0, 42.0, 30.0, false));
  const double travel_feed = 800.0;  // min of the positioner's X and Y max rates
  double x_mm = 0.0;
  double z_mm = 0.0;
  int lateral = 0;
  for (const auto& m : r.stage.moves()) {
    const double to_x = core::m_to_mm(m.target_m.x());
    const double to_z = core::m_to_mm(m.target_m.z());
    if (to_x != x_mm) {
      ++lateral;
      EXPECT_DOUBLE_EQ(m.feed_mm_per_min, travel_feed);
      EXPECT_LT(z_mm, 12.0) << "lateral move from inside the sample";
      EXPECT_LT(to_z, 12.0) << "lateral move into the sample";
    }
    if (to_z > 12.0) {
      EXPECT_DOUBLE_EQ(m.feed_mm_per_min, r.config.probe.approach_feed_mm_per_min);
    }
    x_mm = to_x;
    z_mm = to_z;
  }
  EXPECT_EQ(lateral, 2);
  EXPECT_NEAR(x_mm, 42.0, 1e-9);
}

TEST(ProbeCycleOnFakes, SafetyLimitRetractsAndFlags) {
  SpringRig r(12.01, 200.0);  // the first step past the surface already pushes > 500 g
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  auto out = cycle.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_EQ(out->sample.flags, flags::kSafetyLimit);
  EXPECT_FALSE(out->abort_scan);  // on_safety_limit = "skip"
  EXPECT_NEAR(core::m_to_mm(r.stage.p_S_m().z()), r.config.region.safe_z_mm, 1e-9);
}

TEST(ProbeCycleOnFakes, PositionerFailureComesBackTyped) {
  SpringRig r(12.0, 0.4);
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  r.stage.fail_next(devices::make_error(DeviceErrorKind::kDisconnected, "stage", "link down"));
  auto out = cycle.probe(0, 0, 40.0, 30.0, true);
  ASSERT_FALSE(out);
  EXPECT_EQ(out.error().kind, DeviceErrorKind::kDisconnected);
  EXPECT_EQ(out.error().device, "stage");
}

// The indentation target of SpringRig(12, 0.4): contact (threshold crossing) + depth.
double indentation_z_mm(const SpringRig& r) { return 12.0 + r.threshold_n() / 0.4 + r.config.probe.depth_mm; }

bool is_indentation(const SpringRig& r, const core::Vector3& p_S_m) {
  return std::abs(core::m_to_mm(p_S_m.z()) - indentation_z_mm(r)) < 1e-6;
}

TEST(ProbeCycleOnFakes, AHoldDuringTheIndentationMeasuresThePointAgain) {
  SpringRig undisturbed(12.0, 0.4);
  ProbeCycle plain(undisturbed.config, undisturbed.rig(), undisturbed.psi);
  const auto expected = plain.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(expected);

  SpringRig r(12.0, 0.4);
  int indentations = 0;
  r.stage.on_moved([&](const core::Vector3& p_S_m) {
    if (is_indentation(r, p_S_m) && ++indentations == 1)
      r.stage.operator_hold();  // released at the next move
  });
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  auto out = cycle.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_EQ(out->remeasured, 1);
  EXPECT_EQ(indentations, 2) << "indented again after the hold";
  EXPECT_EQ(r.stage.holds_seen(), 1u);
  EXPECT_NEAR(out->sample.stiffness_n_per_mm, expected->sample.stiffness_n_per_mm, 1e-9);
  EXPECT_NEAR(out->sample.contact_z_mm, expected->sample.contact_z_mm, 1e-9);
  EXPECT_EQ(out->sample.flags, 0u);
}

TEST(ProbeCycleOnFakes, AHoldDuringTheLateralMoveDoesNotMeasureAgain) {
  SpringRig r(12.0, 0.4);
  bool pressed = false;
  r.stage.on_moved([&](const core::Vector3&) {
    if (!pressed) r.stage.operator_hold();
    pressed = true;
  });
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  auto out = cycle.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_EQ(out->remeasured, 0);
  EXPECT_EQ(r.stage.holds_seen(), 1u);
}

TEST(ProbeCycleOnFakes, AStopDuringAHoldEndsTheProbeRetracted) {
  SpringRig r(12.0, 0.4);
  std::atomic<bool> stop{false};
  r.stage.set_stop_request(&stop);
  r.stage.on_moved([&](const core::Vector3& p_S_m) {
    if (!is_indentation(r, p_S_m)) return;
    r.stage.operator_hold();
    stop = true;  // Ctrl-C while held: the retract is given up once, then runs unheld
  });
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  cycle.set_stop_request(&stop);
  auto out = cycle.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_TRUE(out->stopped);
  EXPECT_FALSE(r.stage.held());
  EXPECT_LT(core::m_to_mm(r.stage.p_S_m().z()), 12.0) << "retracted out of the sample";
}

TEST(ProbeCycleOnFakes, AStopDuringTheReadingsEndsTheProbeRetracted) {
  SpringRig r(12.0, 0.4);
  std::atomic<bool> stop{false};
  r.robot->set_stop_request(&stop);
  r.on_read = [&] {
    if (is_indentation(r, r.stage.p_S_m())) stop = true;  // mid-average, while indented
  };
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  cycle.set_stop_request(&stop);
  auto out = cycle.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_TRUE(out->stopped);
  EXPECT_LT(core::m_to_mm(r.stage.p_S_m().z()), 12.0);
}

}  // namespace
}  // namespace palp::scan

namespace palp::scan {
namespace {

// find_contact: the probe's search without the indentation.

double max_commanded_z_mm(const FakePositioner& stage) {
  double z = -1e9;
  for (const auto& m : stage.moves()) z = std::max(z, core::m_to_mm(m.target_m.z()));
  return z;
}

TEST(ProbeCycleFindContact, FindsTheSpringSurfaceWithoutIndenting) {
  SpringRig r(12.0, 0.4);
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  auto z = cycle.find_contact(40.0, 30.0, true);
  ASSERT_TRUE(z) << z.error().describe();
  ASSERT_TRUE(z->has_value());
  const double contact_z = 12.0 + r.threshold_n() / 0.4;
  EXPECT_NEAR(**z, contact_z, 1e-6);
  // Never further than the search step that crossed the threshold: no indentation.
  EXPECT_LE(max_commanded_z_mm(r.stage), contact_z + r.config.probe.approach_step_mm + 1e-9);
  EXPECT_TRUE(cycle.tare_tau_N().has_value());
  // Retracted to clearance above the contact, at the point.
  EXPECT_NEAR(core::m_to_mm(r.stage.p_S_m().x()), 40.0, 1e-9);
  EXPECT_NEAR(core::m_to_mm(r.stage.p_S_m().z()), contact_z - r.config.probe.clearance_mm, 1e-9);
}

TEST(ProbeCycleFindContact, NoSurfaceWithinTheSearchRangeIsEmpty) {
  SpringRig r(25.0, 0.4);  // safe_z 5 + search range 10 stops short of it
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  auto z = cycle.find_contact(40.0, 30.0, true);
  ASSERT_TRUE(z) << z.error().describe();
  EXPECT_FALSE(z->has_value());
  EXPECT_LE(core::m_to_mm(r.stage.p_S_m().z()), r.config.region.safe_z_mm + 1e-9);
}

TEST(ProbeCycleFindContact, APredictionLowersTheLateralMoveAndStartsTheSearchBelowIt) {
  SpringRig r(12.0, 0.4);
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  ASSERT_TRUE(cycle.find_contact(40.0, 30.0, true));
  const std::size_t before = r.stage.moves().size();
  auto z = cycle.find_contact(50.0, 30.0, false, 9.0);  // predicted 3 mm nearer than the last
  ASSERT_TRUE(z && z->has_value());
  EXPECT_NEAR(**z, 12.0 + r.threshold_n() / 0.4, 1e-6);
  // The move to x = 50 went at 1 mm (clearance) below the prediction, not below the last contact.
  bool lateral_seen = false;
  for (std::size_t i = before; i < r.stage.moves().size(); ++i) {
    const auto& m = r.stage.moves()[i];
    if (std::abs(core::m_to_mm(m.target_m.x()) - 50.0) < 1e-9 && !lateral_seen) {
      lateral_seen = true;
      EXPECT_NEAR(core::m_to_mm(m.target_m.z()), 9.0 - r.config.probe.clearance_mm, 1e-9);
    }
  }
  EXPECT_TRUE(lateral_seen);
}

TEST(ProbeCycleFindContact, TheSafetyLimitEndsItRetractedWithATypedError) {
  SpringRig r(12.01, 200.0);  // the first step past the surface already pushes > 500 g
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  auto z = cycle.find_contact(40.0, 30.0, true);
  ASSERT_FALSE(z);
  EXPECT_EQ(z.error().kind, DeviceErrorKind::kLimit);
  EXPECT_THAT(z.error().message, HasSubstr("probe.safety_force_limit_g = 500")) << z.error().describe();
  EXPECT_NEAR(core::m_to_mm(r.stage.p_S_m().z()), r.config.region.safe_z_mm, 1e-9);
}

TEST(ProbeCycleFindContact, AStopRequestEndsItRetractedAsInterrupted) {
  SpringRig r(12.0, 0.4);
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  ASSERT_TRUE(cycle.find_contact(40.0, 30.0, true));
  std::atomic<bool> stop{false};
  cycle.set_stop_request(&stop);
  int reads = 0;
  r.on_read = [&] {
    if (++reads == 3) stop.store(true);  // mid-search
  };
  auto z = cycle.find_contact(42.0, 30.0, false);
  ASSERT_FALSE(z);
  EXPECT_EQ(z.error().kind, DeviceErrorKind::kInterrupted);
  EXPECT_LT(core::m_to_mm(r.stage.p_S_m().z()), 12.0);
}

TEST(ProbeCycleFindContact, PositionerFailureComesBackTyped) {
  SpringRig r(12.0, 0.4);
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  r.stage.fail_next(devices::make_error(DeviceErrorKind::kDisconnected, "stage", "link down"));
  auto z = cycle.find_contact(40.0, 30.0, true);
  ASSERT_FALSE(z);
  EXPECT_EQ(z.error().kind, DeviceErrorKind::kDisconnected);
}

}  // namespace
}  // namespace palp::scan
