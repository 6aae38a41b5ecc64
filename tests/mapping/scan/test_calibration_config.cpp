// [calibration] in a scan config: choosing records, conflicts with explicit values, and the
// records' values applied to the robot and the load cells.

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/procedures/calibration_records.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan {
namespace {

using testing::edit;
using ::testing::HasSubstr;
using testing::read_fixture;
using testing::TempFolder;

std::string calibrated_text() { return read_fixture("paper_rig_calibrated.toml"); }

std::string error_of(const std::string& text) {
  try {
    parse_scan_config(text, "t");
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(CalibrationConfig, LatestAndIdsAreRead) {
  const ScanConfig latest = parse_scan_config(calibrated_text(), "t");
  EXPECT_EQ(latest.calibration.rig, "default");
  EXPECT_EQ(latest.calibration.kinematics.mode, CalibrationChoice::Mode::kLatest);
  EXPECT_EQ(latest.calibration.loadcells.mode, CalibrationChoice::Mode::kLatest);
  const ScanConfig ids =
      parse_scan_config(edit(edit(calibrated_text(), "kinematics = \"latest\"", "kinematics = 4"),
                             "rig = \"default\"", "rig = \"bench\""),
                        "t");
  EXPECT_EQ(ids.calibration.kinematics.mode, CalibrationChoice::Mode::kId);
  EXPECT_EQ(ids.calibration.kinematics.id, 4);
  EXPECT_EQ(ids.calibration.rig, "bench");
  const ScanConfig none = parse_scan_config(read_fixture("paper_rig.toml"), "t");
  EXPECT_FALSE(none.calibration.kinematics.selected());
  EXPECT_FALSE(none.calibration.loadcells.selected());
}

TEST(CalibrationConfig, BadChoicesAndConflictsNameTheKey) {
  EXPECT_THAT(error_of(edit(calibrated_text(), "kinematics = \"latest\"", "kinematics = \"newest\"")),
              HasSubstr("calibration.kinematics: must be \"latest\" or a calibration id"));
  EXPECT_THAT(error_of(edit(calibrated_text(), "loadcells = \"latest\"", "loadcells = 0")),
              HasSubstr("calibration.loadcells"));
  EXPECT_THAT(error_of(edit(calibrated_text(), "loadcells = \"latest\"", "loadcells = 1.5")),
              HasSubstr("calibration.loadcells"));
  EXPECT_THAT(error_of(edit(calibrated_text(), "rig = \"default\"", "rig = \"\"")),
              HasSubstr("calibration.rig"));
  EXPECT_THAT(error_of(edit(calibrated_text(), "rig = \"default\"", "rig = \"a\"\ngains = 1")),
              HasSubstr("calibration.gains"));
  const std::string both =
      error_of(edit(calibrated_text(), "pitch_radius_mm = 3\n", "pitch_radius_mm = 3\nkappa = 1.1\n"));
  EXPECT_THAT(both, HasSubstr("calibration.kinematics: conflicts with robot.kappa"));
  const std::string cells = error_of(
      edit(calibrated_text(), "[calibration]", "[loadcells]\ngain_g_per_count = [1, 1, 1]\n\n[calibration]"));
  EXPECT_THAT(cells, HasSubstr("calibration.loadcells: conflicts with loadcells.gain_g_per_count")) << cells;
}

struct Records {
  TempFolder folder;
  storage::Database db = storage::Database::open(folder / "c.db");
  storage::CalibrationRepository repo{db};
  std::int64_t kinematics = 0;
  std::int64_t cells = 0;

  Records() {
    procedures::KinematicCalibrationResult k;
    k.fit.kappa = 1.17;
    k.fit.theta_c_rad = core::deg_to_rad(15.0);
    k.fit.points = 3;
    kinematics = repo.insert(procedures::kinematics_record(
        k, {.rig = "default", .operator_name = "", .software_version = "t", .source = ""}));
    procedures::LoadCellCalibrationResult c;
    c.mass_g = 200;
    c.readings = 10;
    c.channels[0] = {500.0, 900.0, 0.5, 5.7};
    c.channels[1] = {-10.0, 400.0, 0.48, 5.7};
    c.channels[2] = {300.0, 600.0, 0.66, 5.7};
    cells = repo.insert(procedures::load_cells_record(
        c, {.rig = "default", .operator_name = "", .software_version = "t", .source = ""}));
  }
};

TEST(CalibrationConfig, LatestRecordsAreAppliedAndTheirIdsKept) {
  Records r;
  ScanConfig config = parse_scan_config(calibrated_text(), "t");
  scan::apply_calibrations(config, &r.repo, "c.db");
  EXPECT_DOUBLE_EQ(config.robot.parameters.kappa, 1.17);
  EXPECT_NEAR(core::rad_to_deg(config.robot.parameters.theta_c_rad), 15.0, 1e-12);
  EXPECT_DOUBLE_EQ(config.loadcells.gain_g_per_count[2], 0.66);
  EXPECT_DOUBLE_EQ(config.loadcells.offset_counts[1], -10.0);
  EXPECT_EQ(config.calibration.kinematics_id, r.kinematics);
  EXPECT_EQ(config.calibration.loadcells_id, r.cells);
}

TEST(CalibrationConfig, MissingWrongKindOrOtherRigIsAConfigError) {
  Records r;
  const auto error = [&](const std::string& text, storage::CalibrationRepository* repo) {
    ScanConfig config = parse_scan_config(text, "t");
    try {
      scan::apply_calibrations(config, repo, "c.db");
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(config.robot.parameters.kappa, 1.0);  // nothing applied
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error(calibrated_text(), nullptr),
              HasSubstr("calibration.kinematics: no kinematics calibration of rig 'default'"));
  EXPECT_THAT(
      error(edit(calibrated_text(), "kinematics = \"latest\"", "kinematics = " + std::to_string(r.cells)),
            &r.repo),
      HasSubstr("is a loadcells calibration, not kinematics"));
  EXPECT_THAT(error(edit(calibrated_text(), "kinematics = \"latest\"", "kinematics = 99"), &r.repo),
              HasSubstr("no calibration 99"));
  EXPECT_THAT(error(edit(calibrated_text(), "rig = \"default\"", "rig = \"bench\""), &r.repo),
              HasSubstr("rig 'bench'"));
  EXPECT_THAT(error(edit(edit(calibrated_text(), "rig = \"default\"", "rig = \"bench\""),
                         "kinematics = \"latest\"", "kinematics = " + std::to_string(r.kinematics)),
                    &r.repo),
              HasSubstr("belongs to rig 'default'"));
}

}  // namespace
}  // namespace palp::scan
