// The validation procedure (the paper's Experiment I) on the simulator, measured through the
// devices: with a calibrated model its error is within the paper's 0.34 +- 0.83 g on every
// seed; the nominal model against the paper's miscalibrated robot is clearly worse; a stop
// takes the weights off and returns nothing.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "fixtures.hpp"
#include "palp/core/notation.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/procedures/validation.hpp"
#include "palp/mapping/procedures/validation_plot.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {
namespace {

using ::palp::testing::read_fixture;

ScanConfig config_with_seed(const std::string& name, int seed) {
  std::string text = read_fixture(name);
  const std::string from = "seed = 11";
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, from.size(), "seed = " + std::to_string(seed));
  return parse_scan_config(text, name);
}

procedures::ValidationOutcome validate(const ScanConfig& config,
                                       const procedures::ValidationPlan& plan = procedures::table_iv_plan()) {
  auto devices = rig::open_validation_devices(config, "sim");
  EXPECT_TRUE(devices.has_value()) << (devices ? "" : devices.error().describe());
  if (!devices) return {};
  const std::atomic<bool> stop{false};
  procedures::ValidationOutcome out =
      procedures::run_validation(plan, {*devices->robot, *devices->loader, *devices->clock}, stop);
  // Experiment I is out of contact: only the weights act on the tip.
  EXPECT_FALSE(devices->simulator->world().contact().contact.in_contact);
  EXPECT_EQ(devices->simulator->world().tip_load(), Eigen::Vector3d::Zero()) << "left loaded";
  return out;
}

TEST(Validation, ACalibratedModelIsWithinThePapersFiguresOnEverySeed) {
  for (int seed : {1, 2, 3, 4, 5}) {
    const procedures::ValidationOutcome out = validate(config_with_seed("validate_calibrated.toml", seed));
    ASSERT_EQ(out.end, procedures::ValidationEnd::kComplete) << (out.error ? out.error->describe() : "");
    ASSERT_EQ(out.rows.size(), 18u);
    EXPECT_LE(std::abs(out.summary.error_mean_g), 0.34) << "seed " << seed;
    EXPECT_LE(out.summary.error_std_g, 0.83) << "seed " << seed;
    // The noise is real: the repeats differ, and the error is not zero.
    EXPECT_GT(out.summary.error_std_g, 0.01) << "seed " << seed;
    EXPECT_GT(out.rows.back().spread_g.norm(), 0.0);
  }
}

TEST(Validation, RowsAreTheAppliedLoadsAndTheirSensedAverages) {
  const procedures::ValidationOutcome out = validate(config_with_seed("validate_calibrated.toml", 11));
  ASSERT_EQ(out.end, procedures::ValidationEnd::kComplete);
  const procedures::ValidationRow& r = out.rows[7];  // the second configuration's second load
  EXPECT_EQ(r.theta_deg, 30.0);
  EXPECT_EQ(r.delta_deg, -90.0);
  EXPECT_NEAR(r.load_g, 15.4, 1e-12);
  EXPECT_NEAR(r.actual_g.x(), 15.4 * std::cos(core::deg_to_rad(-31.2)), 1e-9);
  EXPECT_NEAR(r.actual_g.y(), 15.4 * std::sin(core::deg_to_rad(-31.2)), 1e-9);  // Table IV: 13.17, -7.98
  ASSERT_EQ(r.repeats_g.size(), 3u);
  Eigen::Vector2d mean = (r.repeats_g[0] + r.repeats_g[1] + r.repeats_g[2]) / 3.0;
  EXPECT_NEAR((mean - r.sensed_g).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r.actual_g - r.sensed_g - r.error_g).norm(), 0.0, 1e-12);
  EXPECT_LT(r.error_g.norm(), 1.5);
}

TEST(Validation, TheNominalModelOfAMiscalibratedRobotIsClearlyWorse) {
  const procedures::ValidationOutcome calibrated = validate(config_with_seed("validate_calibrated.toml", 3));
  const procedures::ValidationOutcome nominal = validate(config_with_seed("validate_nominal.toml", 3));
  ASSERT_EQ(calibrated.end, procedures::ValidationEnd::kComplete);
  ASSERT_EQ(nominal.end, procedures::ValidationEnd::kComplete);
  const auto spread = [](const procedures::ValidationSummary& s) {
    return std::hypot(s.error_mean_g, s.error_std_g);
  };
  EXPECT_GT(spread(nominal.summary), 3.0 * spread(calibrated.summary));
  EXPECT_GT(spread(nominal.summary), 0.83 + 0.34);  // outside the paper's figures
}

TEST(Validation, AStopTakesTheWeightsOffAndReturnsNothing) {
  auto devices = rig::open_validation_devices(config_with_seed("validate_calibrated.toml", 1), "sim");
  ASSERT_TRUE(devices.has_value());
  std::atomic<bool> stop{false};
  int steps = 0;
  bool loaded_at_stop = false;
  const procedures::ValidationOutcome out = procedures::run_validation(
      procedures::table_iv_plan(), {*devices->robot, *devices->loader, *devices->clock}, stop,
      [&](const procedures::ValidationStep& step) {
        // The fifth load of the first repeat: the fourth hangs now.
        if (++steps == 6 && step.load == 4) {
          loaded_at_stop = devices->simulator->world().tip_load().norm() > 0.0;
          stop = true;
        }
      });
  EXPECT_TRUE(loaded_at_stop);
  EXPECT_EQ(out.end, procedures::ValidationEnd::kInterrupted);
  EXPECT_TRUE(out.rows.empty());
  EXPECT_FALSE(out.unload_error.has_value());
  EXPECT_EQ(devices->simulator->world().tip_load(), Eigen::Vector3d::Zero());
}

// Whoever hangs the weights may fail or be stopped at any step: the weights come off.
class ScriptedLoader final : public devices::operator_io::TipLoader {
 public:
  explicit ScriptedLoader(devices::DeviceErrorKind fail_with) : fail_with_(fail_with) {}
  devices::Status apply(double, double) override {
    if (++applied_ == 3) return devices::make_error(fail_with_, "weights", "scripted");
    return devices::ok();
  }
  devices::Status remove() override {
    ++removed_;
    return devices::ok();
  }
  int applied_ = 0;
  int removed_ = 0;

 private:
  devices::DeviceErrorKind fail_with_;
};

TEST(Validation, AFailingOrStoppedLoaderEndsItWithTheWeightsOff) {
  for (const auto kind : {devices::DeviceErrorKind::kTimeout, devices::DeviceErrorKind::kInterrupted}) {
    auto devices = rig::open_validation_devices(config_with_seed("validate_calibrated.toml", 1), "sim");
    ASSERT_TRUE(devices.has_value());
    ScriptedLoader loader(kind);
    const std::atomic<bool> stop{false};
    const procedures::ValidationOutcome out = procedures::run_validation(
        procedures::table_iv_plan(), {*devices->robot, loader, *devices->clock}, stop);
    EXPECT_EQ(out.end, kind == devices::DeviceErrorKind::kTimeout ? procedures::ValidationEnd::kDeviceFailure
                                                                  : procedures::ValidationEnd::kInterrupted);
    EXPECT_EQ(out.error.has_value(), kind == devices::DeviceErrorKind::kTimeout);
    EXPECT_TRUE(out.rows.empty());
    EXPECT_EQ(loader.applied_, 3);
    EXPECT_EQ(loader.removed_, 2);  // before the first configuration, and after the failure
  }
}

TEST(Validation, ConfigurationsOutsideTheRobotsRangeAreRefusedBeforeAnythingMoves) {
  ScanConfig config = config_with_seed("validate_calibrated.toml", 1);
  config.robot.parameters.theta_L_min_rad = core::deg_to_rad(40.0);
  auto devices = rig::open_validation_devices(config, "sim");
  ASSERT_TRUE(devices.has_value());
  const std::atomic<bool> stop{false};
  EXPECT_THROW((void)procedures::run_validation(procedures::table_iv_plan(),
                                                {*devices->robot, *devices->loader, *devices->clock}, stop),
               std::invalid_argument);
}

TEST(Validation, SummaryIsOverEveryComponent) {
  procedures::ValidationRow a;
  a.error_g = {1.0, 2.0};
  procedures::ValidationRow b;
  b.error_g = {3.0, -2.0};
  const procedures::ValidationSummary s = procedures::summarize({a, b});
  EXPECT_DOUBLE_EQ(s.error_mean_g, 1.0);
  EXPECT_DOUBLE_EQ(s.error_std_g, std::sqrt((0.0 + 1.0 + 4.0 + 9.0) / 3.0));
  EXPECT_THROW((void)procedures::summarize({}), std::invalid_argument);
}

TEST(Validation, ThePlotIsAPng) {
  procedures::ValidationRow a;
  a.theta_deg = 60;
  a.actual_g = {5.0, -1.0};
  a.sensed_g = {5.2, -0.8};
  procedures::ValidationRow b = a;
  b.theta_deg = 30;
  b.actual_g = {40.0, 30.0};
  b.sensed_g = {39.0, 31.0};
  const std::string png = procedures::render_validation_plot({a, b}, {0.1, 0.5}, "test");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_THROW((void)procedures::render_validation_plot({}, {}, "t"), std::invalid_argument);
}

}  // namespace
}  // namespace palp::scan
