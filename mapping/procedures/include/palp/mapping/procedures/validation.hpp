#pragma once
// The validation of the intrinsic force sensing against known tip loads, the paper's
// Experiment I (Section IV-A, Table IV, Fig. 13). For each configuration of the plan: bend
// the robot there (calibrated inverse kinematics), then for each repeat take the unloaded
// baseline (tare, out of contact), hang each load in turn, read the load cells and sense the
// tip force with the xy-plane prior (the force is known to lie in the base XY-plane, no
// moment: S_e = diag(0,0,1,1,1,1), W_se = [1 1 0 0 0 0]^T), and take the weights off.
// The sensed forces are averaged over the repeats; error = actual - sensed, as in Table IV.
//
// It measures through the devices only (the robot and the TipLoader); whoever hangs the
// weights, the procedure never knows what the load cells "should" read.

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "palp/devices/clock.hpp"
#include "palp/devices/device_error.hpp"
#include "palp/devices/operator_io/tip_loader.hpp"
#include "palp/devices/robot.hpp"
#include "palp/mapping/scan/validation_plan.hpp"

namespace palp::procedures {

struct ValidationRig {
  devices::Robot& robot;  // its parameters are the model the sensor believes
  devices::operator_io::TipLoader& loader;
  devices::Clock& clock;
};

struct ValidationRow {
  double theta_deg = 0.0;
  double delta_deg = 0.0;
  double direction_deg = 0.0;
  double load_g = 0.0;
  Eigen::Vector2d actual_g = Eigen::Vector2d::Zero();  // the applied force, base XY-plane, grams-force
  Eigen::Vector2d sensed_g = Eigen::Vector2d::Zero();  // mean over the repeats
  Eigen::Vector2d error_g = Eigen::Vector2d::Zero();   // actual - sensed
  Eigen::Vector2d spread_g = Eigen::Vector2d::Zero();  // sample std of the repeats (0 for one)
  std::vector<Eigen::Vector2d> repeats_g;              // each repeat's sensed force
};

// The paper's summary: mean and sample standard deviation over every component (x and y) of
// every row's error. Throws std::invalid_argument for no rows.
struct ValidationSummary {
  double error_mean_g = 0.0;
  double error_std_g = 0.0;
};
ValidationSummary summarize(const std::vector<ValidationRow>& rows);

// Where a step of the procedure is, for the operator's log.
struct ValidationStep {
  int configuration = 0;  // 0-based
  int repeat = 0;
  int load = 0;
  std::string what;  // "configuration 1/3: theta 60 deg, delta 0 deg", ...
};

enum class ValidationEnd { kComplete, kInterrupted, kDeviceFailure };

struct ValidationOutcome {
  ValidationEnd end = ValidationEnd::kComplete;
  std::vector<ValidationRow> rows;                   // every row of the plan, only when complete
  ValidationSummary summary;                         // only when complete
  std::optional<devices::DeviceError> error;         // what failed (kDeviceFailure)
  std::optional<devices::DeviceError> unload_error;  // taking the weights off after a stop or failure failed
};

// Runs the plan. `stop` is checked between steps and in the settling waits: the weights come
// off and the outcome is kInterrupted. A device failure takes the weights off if it can and
// ends in kDeviceFailure. Throws std::invalid_argument for a configuration outside the
// robot's range (checked before anything moves).
ValidationOutcome run_validation(const ValidationPlan& plan, ValidationRig rig, const std::atomic<bool>& stop,
                                 const std::function<void(const ValidationStep&)>& on_step = {});

}  // namespace palp::procedures
