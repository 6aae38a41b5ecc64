#include "palp/mapping/scan/plan/scan_start.hpp"

#include <string>

#include "palp/mapping/scan/plan/auto_configuration.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/sequence_factory.hpp"

namespace palp::scan {

core::Configuration choose_probing_configuration(const ScanConfig& config) {
  return config.robot.configuration
             ? *config.robot.configuration
             : best_sensing_configuration(config.robot.parameters, config.geometry.contact_normal_B);
}

ScanStart prepare_scan(const ScanConfig& config) {
  const ScanPlan plan = plan_scan(config);
  ScanStart start;
  start.sequence = make_probe_sequence(config, plan);
  start.psi = choose_probing_configuration(config);
  return start;
}

std::int64_t create_scan_row(storage::Repository& repository, const ScanConfig& config,
                             const ProbeSequence& sequence, std::string_view software_version) {
  storage::NewScan scan;
  scan.rig = config.scan.rig;
  scan.operator_name = config.scan.operator_name;
  scan.sample_name = config.scan.sample_name;
  scan.notes = config.scan.notes;
  scan.strategy = to_string(config.scan.strategy);
  scan.config_text = config.text;
  scan.software_version = std::string(software_version);
  scan.planned_points = sequence.planned_points();
  scan.kinematics_calibration_id = config.calibration.kinematics_id;
  scan.loadcells_calibration_id = config.calibration.loadcells_id;
  scan.registration_calibration_id = config.calibration.registration_id;
  return repository.create_scan(scan);
}

}  // namespace palp::scan
