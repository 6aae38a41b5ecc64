// The kinematic calibration procedure on the simulator: the true robot bends as the paper's
// (kappa 1.169, theta_c 15.21 deg), the model is nominal, the simulated tracker measures with
// 0.2 deg of noise, and the fit recovers the truth from the measurements alone.

#include <atomic>
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/core/config_error.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/sim/optical_tracker.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/procedures/kinematic_calibration.hpp"
#include "palp/mapping/procedures/kinematic_measurements.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using ::testing::HasSubstr;
using testing::read_fixture;

ScanConfig rig_config(int seed) {
  return parse_scan_config(edit(read_fixture("paper_rig.toml"), "[simulator]\nseed = 7",
                                "[simulator]\nseed = " + std::to_string(seed)),
                           "paper_rig");
}

// Counts what the procedure asks of a reader, so a test can see every pose was measured.
class CountingReader final : public devices::operator_io::AngleReader {
 public:
  explicit CountingReader(devices::operator_io::AngleReader& inner,
                          const std::atomic<bool>* stop_after = nullptr, int limit = 0)
      : inner_(inner), limit_(limit), stop_(stop_after) {}
  devices::Expected<double> actual_theta_L_rad(const core::Configuration& desired, int index,
                                               int count) override {
    ++calls;
    if (stop_ && calls >= limit_) const_cast<std::atomic<bool>*>(stop_)->store(true);
    return inner_.actual_theta_L_rad(desired, index, count);
  }
  int calls = 0;

 private:
  devices::operator_io::AngleReader& inner_;
  int limit_;
  const std::atomic<bool>* stop_;
};

procedures::KinematicCalibrationResult calibrate(int seed, double noise_deg = 0.2) {
  const ScanConfig config = rig_config(seed);
  auto opened = rig::open_robot_only(config);
  EXPECT_TRUE(opened.has_value());
  devices::sim::OpticalTracker tracker(opened->simulator->world(), noise_deg,
                                       static_cast<std::uint64_t>(seed));
  procedures::TrackerAngleReader reader(tracker);
  auto result = procedures::run_kinematic_calibration(*opened->robot, *opened->clock, reader, {});
  EXPECT_TRUE(result.has_value()) << (result ? "" : result.error().describe());
  // Ends straight.
  EXPECT_NEAR(opened->simulator->world().psi().theta_L_rad, core::kTheta0, 1e-6);
  return *result;
}

TEST(KinematicCalibrationProcedure, RecoversThePapersRigThroughTheSimulatedTracker) {
  const auto r = calibrate(7);
  EXPECT_NEAR(r.fit.kappa, 1.169, 0.01);
  EXPECT_NEAR(core::rad_to_deg(r.fit.theta_c_rad), 15.21, 0.3);
  EXPECT_EQ(r.fit.points, 28);  // straight once, 9 steps at 3 deltas
  EXPECT_LT(core::rad_to_deg(r.fit.rms_rad), 0.3);
  EXPECT_GT(r.fit.r_squared, 0.999);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(KinematicCalibrationProcedure, RecoversItOnSeveralSeeds) {
  for (int seed : {1, 2, 3, 11, 12345}) {
    const auto r = calibrate(seed);
    EXPECT_NEAR(r.fit.kappa, 1.169, 0.01) << "seed " << seed;
    EXPECT_NEAR(core::rad_to_deg(r.fit.theta_c_rad), 15.21, 0.3) << "seed " << seed;
  }
}

TEST(KinematicCalibrationProcedure, CommandsByTheNominalModelWhateverTheConfiguredCalibration) {
  // A model already calibrated to other values must not change what is measured: the fit is
  // of what the nominal commands do.
  const ScanConfig config = parse_scan_config(edit(read_fixture("paper_rig.toml"), "pitch_radius_mm = 3\n",
                                                   "pitch_radius_mm = 3\nkappa = 1.3\ntheta_c_deg = 5\n"),
                                              "paper_rig");
  auto opened = rig::open_robot_only(config);
  ASSERT_TRUE(opened.has_value());
  devices::sim::OpticalTracker tracker(opened->simulator->world(), 0.0, 1);
  procedures::TrackerAngleReader reader(tracker);
  auto r = procedures::run_kinematic_calibration(*opened->robot, *opened->clock, reader, {});
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->fit.kappa, 1.169, 1e-3);
  EXPECT_NEAR(core::rad_to_deg(r->fit.theta_c_rad), 15.21, 0.05);
}

TEST(KinematicCalibrationProcedure, AStopEndsItStraightWithNothingFitted) {
  const ScanConfig config = rig_config(7);
  auto opened = rig::open_robot_only(config);
  ASSERT_TRUE(opened.has_value());
  devices::sim::OpticalTracker tracker(opened->simulator->world(), 0.2, 7);
  procedures::TrackerAngleReader inner(tracker);
  std::atomic<bool> stop{false};
  CountingReader reader(inner, &stop, 5);
  procedures::KinematicCalibrationOptions options;
  options.stop = &stop;
  auto r = procedures::run_kinematic_calibration(*opened->robot, *opened->clock, reader, options);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().kind, devices::DeviceErrorKind::kInterrupted);
  EXPECT_EQ(reader.calls, 5);
  EXPECT_NEAR(opened->simulator->world().psi().theta_L_rad, core::kTheta0, 1e-6);
}

TEST(KinematicCalibrationProcedure, DefaultPlanSweepsFromStraightToThetaLMin) {
  const auto poses = procedures::default_kinematic_poses(core::deg_to_rad(20.0), 8, {0.0, 1.0});
  ASSERT_EQ(poses.size(), 17u);
  EXPECT_DOUBLE_EQ(poses.front().theta_L_rad, core::kTheta0);
  EXPECT_NEAR(core::rad_to_deg(poses[8].theta_L_rad), 20.0, 1e-12);
  EXPECT_NEAR(core::rad_to_deg(poses[1].theta_L_rad), 81.25, 1e-12);
  EXPECT_DOUBLE_EQ(poses[9].delta_rad, 1.0);
  EXPECT_THROW(procedures::default_kinematic_poses(0.0, 7), std::invalid_argument);
  EXPECT_THROW(procedures::default_kinematic_poses(0.0, 8, {}), std::invalid_argument);
}

TEST(KinematicMeasurements, ParsesColumnsInAnyOrder) {
  const auto points = procedures::parse_kinematic_measurements(
      "# from the camera\nmeasured_deg, delta_deg ,desired_deg\n90.1,0,90\n\n82.4,120,80\n73,240,70\n",
      "m.csv");
  ASSERT_EQ(points.size(), 3u);
  EXPECT_NEAR(core::rad_to_deg(points[1].actual_rad), 82.4, 1e-12);
  EXPECT_NEAR(core::rad_to_deg(points[1].desired_rad), 80.0, 1e-12);
  EXPECT_NEAR(core::rad_to_deg(points[2].delta_rad), 240.0, 1e-12);
}

TEST(KinematicMeasurements, ErrorsNameTheLine) {
  const auto message = [](const std::string& text) {
    try {
      procedures::parse_kinematic_measurements(text, "m.csv");
    } catch (const core::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message("desired_deg,measured_deg\n90,90\n80,abc\n70,71\n"), HasSubstr("m.csv:3"));
  EXPECT_THAT(message("desired_deg,measured_deg\n90,90\n80\n70,71\n"), HasSubstr("m.csv:3: 1 cells"));
  EXPECT_THAT(message("desired_deg,angle\n90,90\n"), HasSubstr("m.csv:1: unknown column 'angle'"));
  EXPECT_THAT(message("desired_deg,delta_deg\n90,0\n"), HasSubstr("m.csv:1"));
  EXPECT_THAT(message("desired_deg,measured_deg\n90,90\n80,nan\n70,71\n"), HasSubstr("m.csv:3"));
  EXPECT_THAT(message("desired_deg,measured_deg\n90,90\n"), HasSubstr("at least 3"));
  EXPECT_THAT(message(""), HasSubstr("no header"));
}

}  // namespace
}  // namespace palp::scan
