// Flags and resumes refused before anything is stored or written, through the real palpate
// program: calibration and registration flags that are not finite, not decimal or not plain
// text, a registration fit that is not usable, a resume with a malformed device URI, a served
// simulator asked for an instant clock; and the exit of a scan that found no contact anywhere
// when it makes no map.

#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "test_cli_scan_support.hpp"
#include "test_scan_e2e_support.hpp"

namespace palp::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::read_fixture;
using testing::replace_once;
using testing::run_cli;
using testing::run_exe;
using testing::scan_status;
using testing::ScratchDir;
using testing::write_file;

const std::string kRig = std::string(PALP_FIXTURES_DIR) + "/paper_rig.toml";
const std::string kRegistered = std::string(PALP_FIXTURES_DIR) + "/paper_phantom_registered.toml";

// Runs the real program; the flag must be refused with exit 2, named, and nothing stored.
void expect_refused(const std::vector<std::string>& args, const std::string& flag, const ScratchDir& dir,
                    const std::string& db) {
  SCOPED_TRACE(flag);
  const auto r = run_exe(args, dir.file("run"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr(flag));
  EXPECT_FALSE(std::filesystem::exists(db)) << "nothing may be stored";
}

TEST(CliBounds, SettleTimesThatAreNotFiniteAreRefusedByEveryCommand) {
  ScratchDir dir;
  const std::string db = dir.file("c.db");
  for (const char* value : {"nan", "inf", "-1", "1e300"}) {
    SCOPED_TRACE(value);
    expect_refused(
        {"calibrate", "loadcells", "--config", kRig, "--db", db, "--mass-g", "100", "--settle-s", value},
        "--settle-s", dir, db);
    expect_refused({"calibrate", "kinematics", "--config", kRig, "--db", db, "--settle-s", value},
                   "--settle-s", dir, db);
    expect_refused({"register", "--config", kRegistered, "--db", db, "--settle-s", value}, "--settle-s", dir,
                   db);
  }
}

TEST(CliBounds, NumbersMustBeWrittenInDecimal) {
  ScratchDir dir;
  const std::string db = dir.file("c.db");
  const auto r =
      run_exe({"calibrate", "loadcells", "--config", kRig, "--db", db, "--mass-g", "0x10"}, dir.file("hex"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--mass-g"));
  EXPECT_THAT(r.err, HasSubstr("decimal"));
  EXPECT_FALSE(std::filesystem::exists(db));
  expect_refused(
      {"calibrate", "loadcells", "--config", kRig, "--db", db, "--mass-g", "100", "--readings", "0x10"},
      "--readings", dir, db);
  expect_refused({"calibrate", "kinematics", "--config", kRig, "--db", db, "--steps", "1e1"}, "--steps", dir,
                 db);
  expect_refused({"register", "--config", kRegistered, "--db", db, "--mark", "0x10,0", "--mark", "20,0"},
                 "--mark", dir, db);
  // Decimal numbers as people write them are taken.
  const auto ok = run_exe({"calibrate", "loadcells", "--config", kRig, "--db", db, "--mass-g", "1e2",
                           "--settle-s", ".5", "--json"},
                          dir.file("ok"));
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_THAT(ok.out, HasSubstr("\"mass_g\":100.0"));
}

TEST(CliBounds, ControlCharactersInNamesAreRefusedAndNeverPrintedRaw) {
  ScratchDir dir;
  const std::string db = dir.file("c.db");
  const std::string escape = "ada\x1b[2Jlovelace";
  for (const std::string flag : {"--operator", "--rig"}) {
    SCOPED_TRACE(flag);
    const auto r =
        run_exe({"calibrate", "loadcells", "--config", kRig, "--db", db, "--mass-g", "100", flag, escape},
                dir.file("cal"));
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr(flag));
    EXPECT_THAT(r.err, HasSubstr("control character"));
    EXPECT_THAT(r.err, Not(HasSubstr("\x1b"))) << "printed raw";
    const auto reg =
        run_exe({"register", "--config", kRegistered, "--db", db, flag, "bell\a"}, dir.file("reg"));
    EXPECT_EQ(reg.code, 2) << reg.err;
    EXPECT_THAT(reg.err, HasSubstr(flag));
    EXPECT_THAT(reg.err, Not(HasSubstr("\a")));
  }
  EXPECT_FALSE(std::filesystem::exists(db));
}

// The rig of the registered phantom with devices nothing answers: --stage-mm needs none.
std::string offline_registered_rig(ScratchDir& dir) {
  const std::string text = replace_once(
      read_fixture("paper_phantom_registered.toml"),
      "stage = \"sim\"\nactuators = \"sim\"\nloadcells = \"sim\"",
      "stage = \"tcp://127.0.0.1:1\"\nactuators = \"tcp://127.0.0.1:1\"\nloadcells = \"tcp://127.0.0.1:1\"");
  const std::string path = dir.file("rig.toml");
  write_file(path, text);
  return path;
}

TEST(CliBounds, ARegistrationIsStoredOnlyIfItsFitIsFiniteAndInsideTheTravel) {
  ScratchDir dir;
  const std::string config = offline_registered_rig(dir);
  const std::string db = dir.file("r.db");
  // Positions no stage has: the fit would overflow (an origin of 5e307, an rms of NaN).
  const auto huge = run_exe({"register", "--config", config, "--db", db, "--mark", "0,0", "--mark", "10,0",
                             "--stage-mm", "1e308,0", "--stage-mm", "-1e308,0"},
                            dir.file("huge"));
  EXPECT_EQ(huge.code, 2) << huge.err;
  EXPECT_THAT(huge.err, HasSubstr("--stage-mm"));
  EXPECT_THAT(huge.err, HasSubstr("outside the stage's travel"));
  EXPECT_FALSE(std::filesystem::exists(db));
  // Positions inside the travel that do not fit the marks: 200 mm apart on the sample, 1 mm on
  // the stage. The fit puts the marks 100 mm either side of the stage positions' middle.
  const auto inconsistent = run_exe({"register", "--config", config, "--db", db, "--mark", "0,0", "--mark",
                                     "200,0", "--stage-mm", "50,30", "--stage-mm", "51,30"},
                                    dir.file("inconsistent"));
  EXPECT_EQ(inconsistent.code, 2) << inconsistent.err;
  EXPECT_THAT(inconsistent.err, HasSubstr("--stage-mm"));
  EXPECT_THAT(inconsistent.err, HasSubstr("do not match the marks' layout"));
  EXPECT_THAT(inconsistent.err, HasSubstr("nothing stored"));
  EXPECT_FALSE(std::filesystem::exists(db));
  // A consistent set is stored.
  const auto good = run_exe({"register", "--config", config, "--db", db, "--mark", "0,0", "--mark", "10,0",
                             "--stage-mm", "40,20", "--stage-mm", "50,20", "--json"},
                            dir.file("good"));
  EXPECT_EQ(good.code, 0) << good.err;
  EXPECT_THAT(good.out, HasSubstr("\"rms_mm\":0.0"));
}

// A config whose every point finds no contact (the search ends 12 mm above the surface).
std::string no_contact_config(ScratchDir& dir) {
  std::string text = read_fixture("test_one_ball.toml");
  text = replace_once(text, "safe_z_mm = 22", "safe_z_mm = 10");
  text = replace_once(text, "search_range_mm = 15", "search_range_mm = 2");
  const std::string path = dir.file("far.toml");
  write_file(path, text);
  return path;
}

TEST(CliBounds, AScanWithoutAMapThatFoundNoContactAnywhereExitsOne) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  const auto r = run_exe({"scan", "--config", no_contact_config(dir), "--db", db, "--no-map", "--quiet"},
                         dir.file("scan"));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.out, HasSubstr("scan 1 complete"));
  EXPECT_THAT(r.err, HasSubstr("no contact found at any"));
  EXPECT_EQ(scan_status(db, 1), "complete");
}

TEST(CliBounds, AServedSimulatorRefusesAnInstantClock) {
  ScratchDir dir;
  const auto r = run_exe({"sim", "--config", std::string(PALP_FIXTURES_DIR) + "/sim_world.toml", "--clock",
                          "instant", "--max-seconds", "1"},
                         dir.file("sim"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--clock instant"));
  EXPECT_THAT(r.err, HasSubstr("stale"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("stage tcp://"))) << "nothing may be served";
}

TEST(CliBounds, AResumeWithAMalformedDeviceUriWritesNothing) {
  ScratchDir dir;
  const std::string text =
      read_fixture("test_one_ball.toml") + "\n[simulator.faults.stage]\ndrop_after_lines = 150\n";
  const std::string config = dir.file("drop.toml");
  write_file(config, text);
  const std::string db = dir.file("scan.db");
  ASSERT_EQ(run_cli({"scan", "--config", config, "--db", db, "--no-map", "--quiet"}).code, 3);
  const auto events_now = [&] {
    storage::Database d = storage::Database::open(db, {storage::OpenOptions::Mode::kRead});
    return storage::Repository(d).list_events(1).size();
  };
  const std::size_t before = events_now();
  const auto r = run_exe({"scan", "--resume", "1", "--db", db, "--stage", "bogus://a", "--actuators",
                          "bogus://b", "--loadcells", "bogus://c"},
                         dir.file("resume"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--stage bogus://a"));
  EXPECT_EQ(events_now(), before) << "a refused resume writes no event";
  EXPECT_EQ(scan_status(db, 1), "interrupted");
}

// The stage's connection drops during a contact search past contact (142 lines into the
// one-ball scan, after the first point's search in steps of probe.depth_mm and again finely):
// the retract fails too, and the exit message says where the tip may be.
TEST(CliBounds, AFailedRetractSaysTheTipMayStillBeOnTheSample) {
  ScratchDir dir;
  const auto scan_dropping_after = [&](int lines) {
    const std::string config = dir.file("drop" + std::to_string(lines) + ".toml");
    // The threshold method's search: its lines are what 142 and 148 count.
    write_file(config, ::palp::testing::with_threshold_method(read_fixture("test_one_ball.toml")) +
                           "\n[simulator.faults.stage]\ndrop_after_lines = " + std::to_string(lines) + "\n");
    return run_exe(
        {"scan", "--config", config, "--db", dir.file(std::to_string(lines) + ".db"), "--no-map", "--quiet"},
        dir.file("scan" + std::to_string(lines)));
  };
  const auto in_contact = scan_dropping_after(142);
  EXPECT_EQ(in_contact.code, 3) << in_contact.err;
  EXPECT_THAT(in_contact.err, HasSubstr("the retract failed (stage: disconnected"));
  EXPECT_THAT(in_contact.err, HasSubstr("the tip may still be on the sample"));
  // Dropped while travelling above the sample: nothing to say of the tip.
  const auto above = scan_dropping_after(148);
  EXPECT_EQ(above.code, 3) << above.err;
  EXPECT_THAT(above.err, Not(HasSubstr("the tip may still be on the sample")));
}

}  // namespace
}  // namespace palp::cli
