// [calibration] registration in a scan config: the choice read and refused, the record applied
// (the region in sample coordinates, checked against the stage's travel through it, and the
// probing configuration checked against the registration's), and the grid probed through it.

#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "expect_throws_message.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/notation.hpp"
#include "palp/mapping/procedures/calibration_records.hpp"
#include "palp/mapping/procedures/sample_registration.hpp"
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

std::string registered_text() { return read_fixture("paper_phantom_registered.toml"); }

std::string error_of(const std::string& text) {
  try {
    parse_scan_config(text, "t");
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

// A record as `palpate register` stores it: the simulator's half turn about (95, 40) mm.
procedures::RegistrationResult half_turn(double theta_deg = 60.0) {
  core::Configuration psi;
  psi.theta_L_rad = core::deg_to_rad(theta_deg);
  psi.delta_rad = 0.0;
  return procedures::fit_registration_marks({{{0, 0}, {95, 40}}, {{90, 0}, {5, 40}}, {{0, 35}, {95, 5}}},
                                            psi);
}

procedures::RecordOrigin test_origin() {
  procedures::RecordOrigin o;
  o.software_version = "t";
  return o;
}

struct Records {
  TempFolder folder;
  storage::Database db = storage::Database::open(folder / "r.db");
  storage::CalibrationRepository repo{db};
  std::int64_t add(const procedures::RegistrationResult& r) {
    return repo.insert(procedures::registration_record(r, test_origin()));
  }
};

TEST(RegistrationConfig, ChoiceIsReadAndBadOnesNameTheKey) {
  const ScanConfig c = parse_scan_config(registered_text(), "t");
  EXPECT_EQ(c.calibration.registration.mode, CalibrationChoice::Mode::kLatest);
  EXPECT_FALSE(c.calibration.sample_frame.has_value());  // until the record is applied
  EXPECT_NE(error_of(edit(registered_text(), "registration = \"latest\"", "registration = \"newest\""))
                .find("calibration.registration: must be \"latest\" or a calibration id"),
            std::string::npos);
  EXPECT_NE(error_of(edit(registered_text(), "registration = \"latest\"", "registration = 0"))
                .find("calibration.registration: must be a calibration id of at least 1, got 0"),
            std::string::npos);
  EXPECT_NE(error_of(edit(registered_text(), "registration = \"latest\"", "registration = [1]"))
                .find("calibration.registration"),
            std::string::npos);
  // Without a registration the same region is the stage's, checked at once.
  const ScanConfig plain = parse_scan_config(read_fixture("paper_phantom.toml"), "t");
  EXPECT_FALSE(plain.calibration.registration.selected());
  EXPECT_THAT(
      error_of(edit(read_fixture("paper_phantom.toml"), "origin_mm = [10, 10]", "origin_mm = [30, 10]")),
      HasSubstr("region.size_mm[0]: the region reaches x = 110 mm"));
}

TEST(RegistrationConfig, AppliedRecordMapsTheSampleRegionOntoTheStage) {
  Records r;
  const auto id = r.add(half_turn());
  ScanConfig config = parse_scan_config(registered_text(), "t");
  apply_calibrations(config, &r.repo, "r.db");
  ASSERT_TRUE(config.calibration.sample_frame.has_value());
  EXPECT_EQ(config.calibration.registration_id, id);
  // The grid's first point (5, 5) on the sample is at stage (90, 35), its last (85, 30) at (10, 10).
  const rig::Array2 first = stage_xy_mm(config.calibration, 5.0, 5.0);
  EXPECT_NEAR(first[0], 90.0, 1e-9);
  EXPECT_NEAR(first[1], 35.0, 1e-9);
  const rig::Array2 last = stage_xy_mm(config.calibration, 85.0, 30.0);
  EXPECT_NEAR(last[0], 10.0, 1e-9);
  EXPECT_NEAR(last[1], 10.0, 1e-9);
  // Without a registration the point is the stage's.
  const rig::Array2 same = stage_xy_mm(CalibrationConfig{}, 5.0, 5.0);
  EXPECT_EQ(same[0], 5.0);
  EXPECT_EQ(same[1], 5.0);
}

TEST(RegistrationConfig, SampleRegionBeyondTheTravelOrAnotherConfigurationIsRefused) {
  Records r;
  r.add(half_turn());
  const auto error = [&](const std::string& text) {
    ScanConfig config = parse_scan_config(text, "t");
    try {
      apply_calibrations(config, &r.repo, "r.db");
    } catch (const core::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // Sample x = -10 is at stage x = 105 mm, past the travel's 100 mm.
  const std::string beyond = error(edit(registered_text(), "origin_mm = [5, 5]", "origin_mm = [-10, 5]"));
  EXPECT_THAT(beyond,
              HasSubstr("region.size_mm: the region's corner at sample (-10, 5) mm is at stage x = 105 mm"))
      << beyond;
  const std::string other = error(edit(registered_text(), "theta_deg = 60", "theta_deg = 50"));
  EXPECT_THAT(
      other,
      HasSubstr("calibration.registration: registration 1 was made with the robot at theta_L = 60.00 deg"))
      << other;
  EXPECT_THAT(error(edit(registered_text(), "registration = \"latest\"", "registration = 9")),
              HasSubstr("calibration.registration: no calibration 9"));
  EXPECT_THAT(error(registered_text()), HasSubstr("no error"));
}

TEST(RegistrationConfig, RecordOfAnotherKindOrWithBadValuesIsRefused) {
  Records r;
  procedures::KinematicCalibrationResult k;
  k.fit.points = 3;
  const auto kin = r.repo.insert(procedures::kinematics_record(k, test_origin()));
  ScanConfig config = parse_scan_config(
      edit(registered_text(), "registration = \"latest\"", "registration = " + std::to_string(kin)), "t");
  PALP_EXPECT_THROWS_MESSAGE(apply_calibrations(config, &r.repo, "r.db"), core::ConfigError,
                             "is a kinematics calibration, not registration");
  storage::CalibrationRecord broken;
  broken.id = 3;
  broken.values_json = R"({"origin_mm":[1],"rotation_deg":0})";
  broken.measurements_json = R"({"theta_deg":60,"delta_deg":0})";
  CalibrationConfig c;
  EXPECT_THROW(read_registration(broken, c), core::ConfigError);
  EXPECT_FALSE(c.sample_frame.has_value());
}

TEST(RegistrationConfig, RecordRoundTripsItsValues) {
  const procedures::RegistrationResult fit = half_turn();
  const storage::NewCalibration rec = procedures::registration_record(fit, test_origin());
  EXPECT_EQ(rec.kind, storage::CalibrationKind::kRegistration);
  storage::CalibrationRecord stored;
  stored.id = 7;
  stored.values_json = rec.values_json;
  stored.quality_json = rec.quality_json;
  stored.measurements_json = rec.measurements_json;
  CalibrationConfig c;
  read_registration(stored, c);
  ASSERT_TRUE(c.sample_frame.has_value());
  EXPECT_EQ(c.registration_id, 7);
  EXPECT_NEAR(std::abs(core::rad_to_deg(c.sample_frame->theta_rad)), 180.0, 1e-9);
  EXPECT_NEAR(core::m_to_mm(c.sample_frame->p_origin_S_m.x()), 95.0, 1e-9);
  EXPECT_NEAR(core::rad_to_deg(c.registration_psi->theta_L_rad), 60.0, 1e-9);
  EXPECT_THAT(rec.measurements_json, HasSubstr("\"stage_mm\":[5.0,40.0]")) << rec.measurements_json;
}

}  // namespace
}  // namespace palp::scan
