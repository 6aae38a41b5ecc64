// Every loop of a probe ends: the contact search after its range whatever the step, and
// the search and the settling as soon as the stop request (SIGINT/SIGTERM/SIGHUP in
// `palpate scan`) is set, with the tip retracted and nothing measured.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <thread>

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
#include "wait_until.hpp"

namespace palp::scan {
namespace {

using devices::FakeActuationUnit;
using devices::FakeLoadCells;
using devices::FakePositioner;
namespace flags = storage::sample_flags;

// A linear spring along the contact normal past surface_z_mm (see test_probe_cycle_fakes.cpp).
struct SpringRig {
  double surface_z_mm;
  double k_n_per_mm = 0.4;
  ScanConfig config;
  core::Configuration psi;
  FakePositioner stage{core::Vector3::Zero(), core::Vector3(0.1, 0.1, 0.03),
                       core::Vector3(1000.0, 800.0, 400.0)};
  devices::ManualClock clock;
  std::unique_ptr<devices::Robot> robot;

  explicit SpringRig(double surface_z) : surface_z_mm(surface_z) {
    config.robot.parameters = core::table_ii_parameters();
    config.geometry.contact_normal_B = core::Vector3(0.0, 0.6, 0.8);
    psi = best_sensing_configuration(config.robot.parameters, config.geometry.contact_normal_B);
    config.robot.configuration = psi;
    config.region.safe_z_mm = 5.0;
    config.tare.policy = TarePolicy::kOnce;
    auto cells = std::make_unique<FakeLoadCells>([this] { return tau_N(); });
    robot = std::make_unique<devices::Robot>(std::make_unique<FakeActuationUnit>(), std::move(cells),
                                             config.robot.parameters);
    if (!robot->set_configuration(psi)) throw std::runtime_error("set_configuration");
  }
  core::Vector3 tau_N() const {
    const double penetration_mm = std::max(0.0, core::m_to_mm(stage.p_S_m().z()) - surface_z_mm);
    core::Vector6 W_T_B = core::Vector6::Zero();
    W_T_B.head<3>() = k_n_per_mm * penetration_mm * config.geometry.contact_normal_B;
    return core::actuation_forces(config.robot.parameters, psi, W_T_B) + core::Vector3::Constant(2.0);
  }
  rig::Rig rig() { return {stage, *robot, clock}; }
};

// Sets `flag` on a thread of its own once `begun()` says the wait to be stopped is under way.
class StopOnceBegun {
 public:
  template <typename Begun>
  StopOnceBegun(std::atomic<bool>& flag, Begun begun)
      : thread_([&flag, begun] {
          EXPECT_TRUE(::palp::testing::wait_until(begun)) << "what was to be stopped never began";
          flag.store(true);
        }) {}
  ~StopOnceBegun() { thread_.join(); }
  StopOnceBegun(const StopOnceBegun&) = delete;
  StopOnceBegun& operator=(const StopOnceBegun&) = delete;

 private:
  std::thread thread_;
};

// The wall clock, saying when it has been asked to let time pass (a settling has begun).
class WatchedWallClock final : public devices::Clock {
 public:
  Duration now() const override { return wall_->now(); }
  void sleep_for(Duration d) override {
    asked_to_sleep_ = true;
    wall_->sleep_for(d);
  }
  bool asked_to_sleep() const { return asked_to_sleep_; }

 private:
  std::shared_ptr<devices::Clock> wall_ = devices::make_steady_clock();
  std::atomic<bool> asked_to_sleep_{false};
};

// The search in probe.approach_step_mm from region.safe_z_mm, as find_contact makes it (a
// probe's first search steps by probe.depth_mm until the crossing).
TEST(ProbeCycleStop, AStepTooSmallToMoveZEndsTheSearchAsNoContact) {
  SpringRig r(25.0);  // beyond the search range: no contact
  r.config.probe.approach_step_mm = 1e-200;
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  auto out = cycle.find_contact(40.0, 30.0, true);
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_FALSE(out->has_value());
}

TEST(ProbeCycleStop, AStopRequestEndsATinyStepSearchRetracted) {
  SpringRig r(25.0);
  r.config.probe.approach_step_mm = 1e-12;  // 1e13 steps through the range
  std::atomic<bool> stop{false};
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  cycle.set_stop_request(&stop);
  devices::Expected<std::optional<double>> out = std::optional<double>{};
  // The stop comes from the operator's thread once the search is under way (100 steps down).
  std::atomic<int> steps{0};
  r.stage.on_moved([&](const core::Vector3&) { ++steps; });
  {
    StopOnceBegun stopper(stop, [&] { return steps.load() >= 100; });
    out = cycle.find_contact(40.0, 30.0, true);
  }
  ASSERT_FALSE(out);
  EXPECT_EQ(out.error().kind, devices::DeviceErrorKind::kInterrupted) << out.error().describe();
  EXPECT_LE(core::m_to_mm(r.stage.p_S_m().z()), r.config.region.safe_z_mm + 1e-6);
}

// A probe's first search crosses the threshold in steps of probe.depth_mm, then finds the
// crossing again in probe.approach_step_mm from just above it: the contact as precise as a
// fine search alone, in a tenth of the steps, never deeper than one coarse step past it.
TEST(ProbeCycleStop, AProbesFirstSearchStepsCoarselyThenFinely) {
  SpringRig r(12.0);
  r.config.probe.method = ProbeMethod::kThreshold;
  ProbeCycle coarse_then_fine(r.config, r.rig(), r.psi);
  int probe_moves = 0;
  double deepest_mm = 0.0;
  r.stage.on_moved([&](const core::Vector3& p) {
    ++probe_moves;
    deepest_mm = std::max(deepest_mm, core::m_to_mm(p.z()));
  });
  auto probed = coarse_then_fine.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(probed) << probed.error().describe();
  ASSERT_EQ(probed->sample.flags, 0u);

  SpringRig fine_rig(12.0);
  ProbeCycle fine(fine_rig.config, fine_rig.rig(), fine_rig.psi);
  int search_moves = 0;
  fine_rig.stage.on_moved([&](const core::Vector3&) { ++search_moves; });
  auto found = fine.find_contact(40.0, 30.0, true);
  ASSERT_TRUE(found) << found.error().describe();
  ASSERT_TRUE(found->has_value());
  EXPECT_NEAR(probed->sample.contact_z_mm, **found, 1e-9);
  EXPECT_LT(probe_moves, search_moves / 5) << "7 mm of search in 0.5 mm steps, not 0.05 mm ones";
  EXPECT_LE(deepest_mm, **found + r.config.probe.depth_mm + 1e-9);
}

TEST(ProbeCycleStop, AStopRequestEndsTheSettling) {
  SpringRig r(12.0);
  // On a wall clock, eleven days of it: only the stop can end it (or the test's timeout fails it).
  r.config.probe.method = ProbeMethod::kThreshold;  // the settling is the threshold method's
  r.config.probe.settle_s = 1e6;
  WatchedWallClock wall;
  std::atomic<bool> stop{false};
  ProbeCycle cycle(r.config, rig::Rig{r.stage, *r.robot, wall}, r.psi);
  cycle.set_stop_request(&stop);
  devices::Expected<ProbeOutcome> out = devices::DeviceError{};
  {
    StopOnceBegun stopper(stop, [&] { return wall.asked_to_sleep(); });  // once it is settling
    out = cycle.probe(0, 0, 40.0, 30.0, true);
  }
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_TRUE(out->stopped);
  EXPECT_LT(core::m_to_mm(r.stage.p_S_m().z()), 12.0);  // out of the sample
}

TEST(ProbeCycleStop, AStopRequestSetBeforeTheProbeMeasuresNothing) {
  SpringRig r(12.0);
  std::atomic<bool> stop{true};
  ProbeCycle cycle(r.config, r.rig(), r.psi);
  cycle.set_stop_request(&stop);
  auto out = cycle.probe(0, 0, 40.0, 30.0, true);
  ASSERT_TRUE(out) << out.error().describe();
  EXPECT_TRUE(out->stopped);
}

}  // namespace
}  // namespace palp::scan
