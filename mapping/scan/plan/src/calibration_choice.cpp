#include "palp/mapping/scan/plan/calibration_choice.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <system_error>

#include <fmt/format.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/plan/scan_start.hpp"
#include "palp/storage/database.hpp"

namespace palp::scan {
namespace {

using nlohmann::json;
using storage::CalibrationKind;

std::array<double, 3> read_triple(const json& j, const char* name) {
  const json& v = j.at(name);
  if (!v.is_array() || v.size() != 3) throw std::invalid_argument(fmt::format("{} is not 3 numbers", name));
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) out[i] = v.at(i).get<double>();
  return out;
}

storage::CalibrationRecord find(storage::CalibrationRepository* repo, const CalibrationChoice& choice,
                                CalibrationKind kind, const std::string& rig, const char* key,
                                const std::string& database) {
  std::optional<storage::CalibrationRecord> record;
  if (repo)
    record = choice.mode == CalibrationChoice::Mode::kLatest ? repo->latest(kind, rig) : repo->get(choice.id);
  if (!record) {
    if (choice.mode == CalibrationChoice::Mode::kLatest) {
      throw core::ConfigError(key,
                              fmt::format("no {} calibration of rig '{}' in {}; run palpate calibrate {} "
                                          "first",
                                          storage::to_string(kind), rig, database, storage::to_string(kind)));
    }
    throw core::ConfigError(key, fmt::format("no calibration {} in {}", choice.id, database));
  }
  if (record->kind != kind) {
    throw core::ConfigError(key, fmt::format("calibration {} is a {} calibration, not {}", record->id,
                                             storage::to_string(record->kind), storage::to_string(kind)));
  }
  if (record->rig != rig) {
    throw core::ConfigError(key, fmt::format("calibration {} belongs to rig '{}', not '{}' (calibration.rig)",
                                             record->id, record->rig, rig));
  }
  return *record;
}

void apply_kinematics(ScanConfig& config, const storage::CalibrationRecord& r) {
  try {
    const json v = json::parse(r.values_json);
    core::RobotParameters p = config.robot.parameters;
    p.kappa = v.at("kappa").get<double>();
    p.theta_c_rad = core::deg_to_rad(v.at("theta_c_deg").get<double>());
    p.validate();
    config.robot.parameters = p;
    config.calibration.kinematics_id = r.id;
  } catch (const std::exception& e) {
    throw core::ConfigError("calibration.kinematics",
                            fmt::format("calibration {} has unusable values: {}", r.id, e.what()));
  }
}

void apply_load_cells(ScanConfig& config, const storage::CalibrationRecord& r) {
  try {
    const json v = json::parse(r.values_json);
    const auto gains = read_triple(v, "gain_g_per_count");
    const auto offsets = read_triple(v, "offset_counts");
    for (double g : gains) {
      if (!std::isfinite(g) || g == 0.0) throw std::invalid_argument(fmt::format("a gain of {:g}", g));
    }
    config.loadcells.gain_g_per_count = gains;
    config.loadcells.offset_counts = offsets;
    config.calibration.loadcells_id = r.id;
  } catch (const std::exception& e) {
    throw core::ConfigError("calibration.loadcells",
                            fmt::format("calibration {} has unusable values: {}", r.id, e.what()));
  }
}

Eigen::Vector2d read_pair(const json& j, const char* name) {
  const json& v = j.at(name);
  if (!v.is_array() || v.size() != 2) throw std::invalid_argument(fmt::format("{} is not 2 numbers", name));
  const Eigen::Vector2d out(v.at(0).get<double>(), v.at(1).get<double>());
  if (!out.allFinite()) throw std::invalid_argument(fmt::format("{} is not finite", name));
  return out;
}

// The tip's place over the stage depends on the robot's configuration: a registration made
// at another one would put every point off by the difference.
constexpr double kSameConfigurationTolRad = 1e-4;

void apply_registration(ScanConfig& config, const storage::CalibrationRecord& r) {
  read_registration(r, config.calibration);
  const core::Configuration psi = choose_probing_configuration(config);
  const core::Configuration& at = *config.calibration.registration_psi;
  if (std::abs(psi.theta_L_rad - at.theta_L_rad) > kSameConfigurationTolRad ||
      std::abs(std::remainder(psi.delta_rad - at.delta_rad, 2.0 * std::numbers::pi)) >
          kSameConfigurationTolRad) {
    throw core::ConfigError(
        "calibration.registration",
        fmt::format(
            "registration {} was made with the robot at theta_L = {:.2f} deg, delta = {:.2f} deg, but "
            "this scan probes at theta_L = {:.2f} deg, delta = {:.2f} deg: register again with this "
            "configuration",
            r.id, core::rad_to_deg(at.theta_L_rad), core::rad_to_deg(at.delta_rad),
            core::rad_to_deg(psi.theta_L_rad), core::rad_to_deg(psi.delta_rad)));
  }
  check_region_in_travel(config.region, config.stage, config.calibration);
}

}  // namespace

void read_registration(const storage::CalibrationRecord& r, CalibrationConfig& calibration) {
  try {
    const json v = json::parse(r.values_json);
    const json m = json::parse(r.measurements_json);
    core::SampleRegistration frame;
    frame.p_origin_S_m = core::mm_to_m(read_pair(v, "origin_mm"));
    frame.theta_rad = core::deg_to_rad(v.at("rotation_deg").get<double>());
    if (!std::isfinite(frame.theta_rad)) throw std::invalid_argument("rotation_deg is not finite");
    core::Configuration psi;
    psi.theta_L_rad = core::deg_to_rad(m.at("theta_deg").get<double>());
    psi.delta_rad = core::deg_to_rad(m.at("delta_deg").get<double>());
    calibration.sample_frame = frame;
    calibration.registration_psi = psi;
    calibration.registration_id = r.id;
  } catch (const std::exception& e) {
    throw core::ConfigError("calibration.registration",
                            fmt::format("calibration {} has unusable values: {}", r.id, e.what()));
  }
}

void apply_calibrations(ScanConfig& config, storage::CalibrationRepository* repository,
                        const std::string& database) {
  const CalibrationConfig& c = config.calibration;
  if (c.kinematics.selected()) {
    apply_kinematics(config, find(repository, c.kinematics, CalibrationKind::kKinematics, c.rig,
                                  "calibration.kinematics", database));
  }
  if (c.loadcells.selected()) {
    apply_load_cells(config, find(repository, c.loadcells, CalibrationKind::kLoadCells, c.rig,
                                  "calibration.loadcells", database));
  }
  // Last: it checks the probing configuration, which the kinematics can change ("auto").
  if (c.registration.selected()) {
    apply_registration(config, find(repository, c.registration, CalibrationKind::kRegistration, c.rig,
                                    "calibration.registration", database));
  }
}

void apply_stored_calibrations(ScanConfig& config, storage::CalibrationRepository& repository,
                               std::optional<std::int64_t> kinematics_id,
                               std::optional<std::int64_t> loadcells_id,
                               std::optional<std::int64_t> registration_id, const std::string& database) {
  const std::string& rig = config.calibration.rig;
  if (kinematics_id) {
    apply_kinematics(config, find(&repository, {CalibrationChoice::Mode::kId, *kinematics_id},
                                  CalibrationKind::kKinematics, rig, "calibration.kinematics", database));
  }
  if (loadcells_id) {
    apply_load_cells(config, find(&repository, {CalibrationChoice::Mode::kId, *loadcells_id},
                                  CalibrationKind::kLoadCells, rig, "calibration.loadcells", database));
  }
  if (registration_id) {
    apply_registration(config,
                       find(&repository, {CalibrationChoice::Mode::kId, *registration_id},
                            CalibrationKind::kRegistration, rig, "calibration.registration", database));
  }
}

void apply_calibrations_from_file(ScanConfig& config, const std::string& database) {
  if (!config.calibration.kinematics.selected() && !config.calibration.loadcells.selected() &&
      !config.calibration.registration.selected())
    return;
  std::error_code ec;
  if (!std::filesystem::exists(database, ec)) {
    apply_calibrations(config, nullptr, database);
    return;
  }
  storage::Database reader = storage::Database::open(database, {storage::OpenOptions::Mode::kRead});
  storage::CalibrationRepository calibrations(reader);
  apply_calibrations(config, &calibrations, database);
}

}  // namespace palp::scan
