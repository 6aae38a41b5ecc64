// A resumed scan measures as its stored samples did: a scan begun before the curve method was
// the default (its stored file names no probe.method) goes on at the threshold crossing rather
// than mixing two definitions of contact and stiffness in one map.

#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "palp/mapping/scan/session/scan_lifecycle.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "scratch_dir.hpp"

namespace palp::scan {
namespace {

using ::palp::testing::ScratchDir;

struct StoredScan {
  ScratchDir dir;
  std::string path = (dir / "scans.db").string();
  std::int64_t id = 0;
  // The one-ball fixture names no probe.method.
  explicit StoredScan(const char* stored_contact_method) {
    storage::Database db = storage::Database::open(path);
    storage::Repository repo(db);
    storage::NewScan scan;
    scan.config_text = ::palp::testing::read_fixture("test_one_ball.toml");
    scan.planned_points = 24;
    id = repo.create_scan(scan);
    if (!stored_contact_method) return;
    storage::SampleRecord s;
    s.scan_id = id;
    s.contact_method = stored_contact_method;
    repo.insert_sample(s);
    repo.set_status(id, storage::ScanStatus::kInterrupted);
  }
};

TEST(ScanResumeMethod, AScanWhoseSamplesWereTakenAtTheThresholdGoesOnAtTheThreshold) {
  const StoredScan stored("threshold");
  EXPECT_EQ(find_scan_to_resume(stored.path, stored.id).config.probe.method, ProbeMethod::kThreshold);
}

TEST(ScanResumeMethod, AScanWithFittedSamplesGoesOnFittingCurves) {
  const StoredScan stored("fit");
  EXPECT_EQ(find_scan_to_resume(stored.path, stored.id).config.probe.method, ProbeMethod::kCurve);
}

TEST(ScanResumeMethod, AScanWithoutSamplesTakesItsFilesMethodTheDefaultCurve) {
  const StoredScan stored(nullptr);
  EXPECT_EQ(find_scan_to_resume(stored.path, stored.id).config.probe.method, ProbeMethod::kCurve);
}

}  // namespace
}  // namespace palp::scan
