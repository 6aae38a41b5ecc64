#include "palp/mapping/scan/calibration_records.hpp"

#include <cmath>
#include <filesystem>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"

namespace palp::mapping {
namespace {

using nlohmann::json;
using storage::CalibrationKind;

storage::NewCalibration base(CalibrationKind kind, const RecordOrigin& origin) {
  storage::NewCalibration c;
  c.kind = kind;
  c.rig = origin.rig;
  c.operator_name = origin.operator_name;
  c.software_version = origin.software_version;
  return c;
}

json triple(const std::array<double, 3>& v) { return json::array({v[0], v[1], v[2]}); }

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

}  // namespace

storage::NewCalibration kinematics_record(const KinematicCalibrationResult& result,
                                          const RecordOrigin& origin) {
  storage::NewCalibration c = base(CalibrationKind::kKinematics, origin);
  c.values_json =
      json{{"kappa", result.fit.kappa}, {"theta_c_deg", core::rad_to_deg(result.fit.theta_c_rad)}}.dump();
  c.quality_json = json{{"rms_deg", core::rad_to_deg(result.fit.rms_rad)},
                        {"r_squared", result.fit.r_squared},
                        {"points", result.fit.points},
                        {"warnings", result.warnings}}
                       .dump();
  json poses = json::array();
  for (const auto& p : result.points) {
    poses.push_back({{"desired_deg", core::rad_to_deg(p.desired_rad)},
                     {"delta_deg", core::rad_to_deg(p.delta_rad)},
                     {"measured_deg", core::rad_to_deg(p.actual_rad)}});
  }
  c.measurements_json = json{{"source", origin.source}, {"poses", poses}}.dump();
  return c;
}

storage::NewCalibration load_cells_record(const LoadCellCalibrationResult& result,
                                          const RecordOrigin& origin) {
  storage::NewCalibration c = base(CalibrationKind::kLoadCells, origin);
  std::array<double, 3> offsets{}, gains{}, noise{}, loaded{};
  for (std::size_t i = 0; i < 3; ++i) {
    offsets[i] = result.channels[i].offset_counts;
    gains[i] = result.channels[i].gain_g_per_count;
    noise[i] = result.channels[i].noise_g;
    loaded[i] = result.channels[i].loaded_counts;
  }
  c.values_json = json{{"offset_counts", triple(offsets)}, {"gain_g_per_count", triple(gains)}}.dump();
  c.quality_json = json{{"noise_g", triple(noise)}}.dump();
  c.measurements_json = json{
      {"source", origin.source},
      {"mass_g", result.mass_g},
      {"readings", result.readings},
      {"loaded_counts",
       triple(loaded)}}.dump();
  return c;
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
}

void apply_stored_calibrations(ScanConfig& config, storage::CalibrationRepository& repository,
                               std::optional<std::int64_t> kinematics_id,
                               std::optional<std::int64_t> loadcells_id, const std::string& database) {
  const std::string& rig = config.calibration.rig;
  if (kinematics_id) {
    apply_kinematics(config, find(&repository, {CalibrationChoice::Mode::kId, *kinematics_id},
                                  CalibrationKind::kKinematics, rig, "calibration.kinematics", database));
  }
  if (loadcells_id) {
    apply_load_cells(config, find(&repository, {CalibrationChoice::Mode::kId, *loadcells_id},
                                  CalibrationKind::kLoadCells, rig, "calibration.loadcells", database));
  }
}

void apply_calibrations_from_file(ScanConfig& config, const std::string& database) {
  if (!config.calibration.kinematics.selected() && !config.calibration.loadcells.selected()) return;
  std::error_code ec;
  if (!std::filesystem::exists(database, ec)) {
    apply_calibrations(config, nullptr, database);
    return;
  }
  storage::Database reader = storage::Database::open(database, {storage::OpenOptions::Mode::kRead});
  storage::CalibrationRepository calibrations(reader);
  apply_calibrations(config, &calibrations, database);
}

}  // namespace palp::mapping
