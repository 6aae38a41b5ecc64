#include "palp/mapping/procedures/calibration_records.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/scan/plan/calibration_choice.hpp"

namespace palp::procedures {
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

json pair(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }

}  // namespace

storage::NewCalibration registration_record(const RegistrationResult& result, const RecordOrigin& origin) {
  storage::NewCalibration c = base(CalibrationKind::kRegistration, origin);
  const core::SampleRegistration& f = result.fit.registration;
  c.values_json = json{{"origin_mm", pair(core::m_to_mm(f.p_origin_S_m))},
                       {"rotation_deg", core::rad_to_deg(f.theta_rad)}}
                      .dump();
  json residuals = json::array();
  for (double r : result.fit.residuals_m) residuals.push_back(core::m_to_mm(r));
  c.quality_json = json{{"rms_mm", core::m_to_mm(result.fit.rms_m)},
                        {"residuals_mm", residuals},
                        {"marks", result.fit.marks}}
                       .dump();
  json marks = json::array();
  for (const auto& m : result.marks)
    marks.push_back({{"sample_mm", pair(m.sample_mm)}, {"stage_mm", pair(m.stage_mm)}});
  c.measurements_json = json{
      {"source", origin.source},
      {"theta_deg", core::rad_to_deg(result.psi.theta_L_rad)},
      {"delta_deg", core::rad_to_deg(result.psi.delta_rad)},
      {"marks", marks}}.dump();
  return c;
}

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

}  // namespace palp::procedures
