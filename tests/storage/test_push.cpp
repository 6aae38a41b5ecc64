// Pushing a rig's scan database into another (storage/push.hpp): from an SQLite file, opened
// read-only, into a database of each backend. Every scan arrives row for row, a second pass adds
// nothing, a scan still running arrives as it grows, a pass cut between two commits leaves the
// target's scan `interrupted` with whole groups only and the next pass completes it, and the
// source file is never written.

#include <atomic>
#include <cmath>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/storage/calibration_repository.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/push.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"
#include "palp/storage/storage_error.hpp"
#include "pushed_scans.hpp"
#include "storage_backends.hpp"

namespace palp::storage {
namespace {

using ::palp::testing::expect_all_scans_copied;
using ::palp::testing::expect_same_scan;
using ::testing::HasSubstr;

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Database open_source(const std::string& path) {
  return Database::open(path, {.mode = OpenOptions::Mode::kReadOnly});
}

class Push : public ::palp::testing::OnBothBackends {
 protected:
  std::string rig_file() { return dir().file("rig.db"); }
};

TEST_P(Push, RasterAndContinuousScansArriveRowForRow) {
  {
    Database rig = Database::open(rig_file());
    ::palp::testing::store_raster_scan(rig, "rig-a", 6, 30, 12, ScanStatus::kComplete);
    ::palp::testing::store_continuous_scan(rig, "rig-a", 5, 40, ScanStatus::kInterrupted);
    ::palp::testing::store_raster_scan(rig, "rig-a", 4, 7, 0, ScanStatus::kRunning);
  }
  Database source = open_source(rig_file());
  Database lab = Database::open(target("lab.db"));
  Pusher pusher(source, lab);
  const PushPass pass = pusher.push();
  ASSERT_EQ(pass.scans.size(), 3u);
  EXPECT_FALSE(pass.stopped);
  EXPECT_EQ(pass.scans[0].added.samples, 30);
  EXPECT_EQ(pass.scans[0].added.curve_readings, 30 * 12);
  EXPECT_EQ(pass.scans[0].added.events, 4);
  EXPECT_EQ(pass.scans[0].added.maps, 1);
  EXPECT_EQ(pass.scans[0].added.peaks, 3);
  EXPECT_EQ(pass.scans[1].added.lines, 5);
  EXPECT_EQ(pass.scans[1].added.readings, 5 * 40);
  EXPECT_EQ(pass.scans[1].added.surface_contacts, 9);
  EXPECT_EQ(pass.scans[2].status, ScanStatus::kRunning);
  for (const auto& s : pass.scans) {
    EXPECT_TRUE(s.created);
    EXPECT_EQ(s.rig, "rig-a");
  }
  EXPECT_EQ(pass.calibrations_added, 5);
  expect_all_scans_copied(source, lab);
  Repository repo(lab);
  EXPECT_EQ(repo.find_scan_by_uuid(pass.scans[0].uuid)->status, ScanStatus::kComplete);
  EXPECT_EQ(repo.find_scan_by_uuid(pass.scans[1].uuid)->status, ScanStatus::kInterrupted);
}

TEST_P(Push, ASecondPushAddsNothing) {
  {
    Database rig = Database::open(rig_file());
    ::palp::testing::store_raster_scan(rig, "rig-a", 5, 10, 4, ScanStatus::kComplete);
    ::palp::testing::store_continuous_scan(rig, "rig-a", 3, 20, ScanStatus::kComplete);
  }
  Database source = open_source(rig_file());
  Database lab = Database::open(target("lab.db"));
  Pusher(source, lab).push();
  // A new pusher, as a rerun of the command is: it knows nothing of the first.
  const PushPass again = Pusher(source, lab).push();
  ASSERT_EQ(again.scans.size(), 2u);
  for (const auto& s : again.scans) {
    EXPECT_FALSE(s.created);
    EXPECT_FALSE(s.scan_row_updated);
    EXPECT_EQ(s.added.total(), 0) << s.uuid;
  }
  EXPECT_EQ(again.calibrations_added, 0);
  EXPECT_EQ(CalibrationRepository(lab).list().size(), 3u);
  expect_all_scans_copied(source, lab);
}

TEST_P(Push, ARunningScanArrivesAsItGrowsAndCompletesLast) {
  std::int64_t raster = 0;
  std::int64_t continuous = 0;
  {
    Database rig = Database::open(rig_file());
    raster = ::palp::testing::store_raster_scan(rig, "rig-b", 5, 8, 6, ScanStatus::kRunning);
    continuous = ::palp::testing::store_continuous_scan(rig, "rig-b", 2, 30, ScanStatus::kRunning);
  }
  Database lab = Database::open(target("lab.db"));
  Database source = open_source(rig_file());
  Pusher pusher(source, lab);
  pusher.push();
  Repository labs(lab);
  const auto uuid = Repository(source).get_scan(raster)->uuid;
  EXPECT_EQ(labs.find_scan_by_uuid(uuid)->status, ScanStatus::kRunning);
  EXPECT_EQ(labs.count_samples(labs.find_scan_by_uuid(uuid)->id), 8);
  {
    // The scan goes on in its own connection while the pusher's source stays open.
    Database rig = Database::open(rig_file());
    Repository repo(rig);
    ::palp::testing::store_raster_samples(repo, raster, 5, 8, 20, 6);
    ::palp::testing::store_lines(repo, continuous, 2, 6, 30);
    repo.log_event(raster, EventLevel::kInfo, "end", "done");
    repo.set_status(raster, ScanStatus::kComplete);
  }
  const PushPass pass = pusher.push();
  ASSERT_EQ(pass.scans.size(), 2u);
  EXPECT_EQ(pass.scans[0].added.samples, 12);
  EXPECT_EQ(pass.scans[0].added.curve_readings, 12 * 6);
  EXPECT_EQ(pass.scans[0].added.events, 1);
  EXPECT_TRUE(pass.scans[0].scan_row_updated);
  EXPECT_EQ(pass.scans[1].added.lines, 4);
  EXPECT_EQ(pass.scans[1].added.readings, 4 * 30);
  EXPECT_EQ(labs.find_scan_by_uuid(uuid)->status, ScanStatus::kComplete);
  expect_all_scans_copied(source, lab);
}

// A raster scan reads its samples again at the surface through its contacts as it completes
// (mapping/scan/maps/stiffness_surface.hpp): a pass that copied them while it ran updates
// them, curves untouched, and says how many.
TEST_P(Push, SamplesReadAgainAtTheSurfaceAreUpdatedInTheTarget) {
  std::int64_t raster = 0;
  {
    Database rig = Database::open(rig_file());
    raster = ::palp::testing::store_raster_scan(rig, "rig-s", 5, 10, 4, ScanStatus::kRunning);
  }
  Database lab = Database::open(target("lab.db"));
  Database source = open_source(rig_file());
  Pusher pusher(source, lab);
  pusher.push();
  {
    Database rig = Database::open(rig_file());
    Repository repo(rig);
    std::vector<SampleRecord> read = repo.list_samples(raster);
    read.resize(7);
    for (SampleRecord& s : read) {
      s.surface_z_mm = 12.345;
      s.surface_sigma_mm = 0.004;
      s.stiffness_n_per_mm = 0.25;
      s.modulus_kpa = 88.5;
    }
    repo.update_sample_readings(raster, read);
    repo.set_status(raster, ScanStatus::kComplete);
  }
  const PushPass pass = pusher.push();
  ASSERT_EQ(pass.scans.size(), 1u);
  EXPECT_EQ(pass.scans[0].samples_updated, 7);
  EXPECT_EQ(pass.scans[0].added.samples, 0);
  EXPECT_EQ(pass.scans[0].added.curve_readings, 0);
  EXPECT_TRUE(pass.scans[0].changed());
  Repository labs(lab);
  const auto copied =
      labs.list_samples(labs.find_scan_by_uuid(Repository(source).get_scan(raster)->uuid)->id);
  ASSERT_EQ(copied.size(), 10u);
  EXPECT_DOUBLE_EQ(copied[3].surface_z_mm, 12.345);
  EXPECT_DOUBLE_EQ(copied[3].modulus_kpa, 88.5);
  EXPECT_TRUE(std::isnan(copied[8].surface_z_mm));
  expect_all_scans_copied(source, lab);
  EXPECT_EQ(pusher.push().scans.at(0).samples_updated, 0) << "a second pass finds nothing new";
}

// Updating a sample the scan does not have stores nothing.
TEST_P(Push, UpdatingAnotherScansSampleIsRefused) {
  Database rig = Database::open(rig_file());
  const std::int64_t a = ::palp::testing::store_raster_scan(rig, "rig-s", 3, 3, 2, ScanStatus::kComplete);
  const std::int64_t b = ::palp::testing::store_raster_scan(rig, "rig-s", 3, 3, 2, ScanStatus::kComplete);
  Repository repo(rig);
  std::vector<SampleRecord> of_b = repo.list_samples(b);
  std::vector<SampleRecord> mixed = repo.list_samples(a);
  for (SampleRecord& s : mixed) s.modulus_kpa = 1.0;
  mixed.push_back(of_b.front());
  try {
    repo.update_sample_readings(a, mixed);
    FAIL() << "another scan's sample was updated";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kNoSuchRecord);
  }
  for (const SampleRecord& s : repo.list_samples(a)) EXPECT_NE(s.modulus_kpa, 1.0) << "nothing stored";
}

TEST_P(Push, APassCutBetweenCommitsLeavesWholeGroupsAndNeverComplete) {
  {
    Database rig = Database::open(rig_file());
    ::palp::testing::store_raster_scan(rig, "rig-c", 10, 60, 10, ScanStatus::kComplete);
  }
  Database source = open_source(rig_file());
  Database lab = Database::open(target("lab.db"));
  const std::atomic<bool> stop{true};  // asked to stop already: the pass ends at its first commit
  Pusher::Options options;
  options.rows_per_transaction = 50;
  options.stop = &stop;
  const PushPass cut = Pusher(source, lab, options).push();
  EXPECT_TRUE(cut.stopped);
  Repository labs(lab);
  const auto scans = labs.list_scans();
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(scans[0].scan.status, ScanStatus::kInterrupted) << "complete before its rows were in";
  const std::int64_t samples = labs.count_samples(scans[0].scan.id);
  EXPECT_GT(samples, 0);
  EXPECT_LT(samples, 60);
  for (const auto& s : labs.list_samples(scans[0].scan.id))
    EXPECT_EQ(labs.list_curve(s.id).size(), 10u) << "a sample without its whole curve";

  const PushPass rest = Pusher(source, lab).push();
  ASSERT_EQ(rest.scans.size(), 1u);
  EXPECT_EQ(rest.scans[0].added.samples, 60 - samples);
  EXPECT_TRUE(rest.scans[0].scan_row_updated);
  expect_all_scans_copied(source, lab);
}

TEST_P(Push, OnlyTheRowsTheTargetLacksAreAdded) {
  std::int64_t id = 0;
  {
    Database rig = Database::open(rig_file());
    id = ::palp::testing::store_raster_scan(rig, "rig-d", 4, 12, 3, ScanStatus::kComplete);
  }
  Database source = open_source(rig_file());
  Database lab = Database::open(target("lab.db"));
  Pusher(source, lab).push();
  Repository labs(lab);
  const auto there = labs.find_scan_by_uuid(Repository(source).get_scan(id)->uuid);
  ASSERT_TRUE(there);
  // Rows lost from the target (as if never pushed): one sample with its curve, one of the two
  // equal events, the map with its peaks.
  lab.connection().exec("DELETE FROM samples WHERE id = (SELECT max(id) FROM samples)");
  lab.connection().exec("DELETE FROM events WHERE id = (SELECT max(id) FROM events WHERE kind = 'tare')");
  lab.connection().exec("DELETE FROM maps");
  const PushPass pass = Pusher(source, lab).push();
  ASSERT_EQ(pass.scans.size(), 1u);
  EXPECT_EQ(pass.scans[0].added.samples, 1);
  EXPECT_EQ(pass.scans[0].added.curve_readings, 3);
  EXPECT_EQ(pass.scans[0].added.events, 1);
  EXPECT_EQ(pass.scans[0].added.maps, 1);
  EXPECT_EQ(pass.scans[0].added.peaks, 3);
  EXPECT_EQ(labs.list_samples(there->id).size(), 12u);
}

TEST_P(Push, OnlyTheScanAskedForAndItsCalibrations) {
  std::int64_t second = 0;
  {
    Database rig = Database::open(rig_file());
    ::palp::testing::store_raster_scan(rig, "rig-e", 3, 3, 2, ScanStatus::kComplete);
    second = ::palp::testing::store_continuous_scan(rig, "rig-e", 2, 5, ScanStatus::kComplete);
  }
  Database source = open_source(rig_file());
  Database lab = Database::open(target("lab.db"));
  Pusher::Options options;
  options.scan_id = second;
  const PushPass pass = Pusher(source, lab, options).push();
  ASSERT_EQ(pass.scans.size(), 1u);
  EXPECT_EQ(pass.calibrations_added, 1);
  EXPECT_EQ(Repository(lab).list_scans().size(), 1u);
  expect_same_scan(source, second, lab, Repository(lab).find_scan_by_uuid(pass.scans[0].uuid)->id);
}

TEST_P(Push, AnotherScanUnderTheSameUuidIsRefused) {
  std::string uuid;
  {
    Database rig = Database::open(rig_file());
    const std::int64_t id = ::palp::testing::store_raster_scan(rig, "rig-f", 3, 3, 2, ScanStatus::kComplete);
    uuid = Repository(rig).get_scan(id)->uuid;
  }
  Database lab = Database::open(target("lab.db"));
  Repository labs(lab);
  const std::int64_t other = labs.create_scan(::palp::testing::new_scan("rig-g", "raster", 3));
  lab.connection().exec("UPDATE scans SET uuid = '" + uuid + "' WHERE id = " + std::to_string(other));
  Database source = open_source(rig_file());
  try {
    Pusher(source, lab).push();
    FAIL() << "pushed into another scan";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kConstraint);
    EXPECT_THAT(e.what(), HasSubstr(uuid));
  }
  EXPECT_EQ(labs.count_samples(other), 0);
}

TEST_P(Push, AScanAnotherPushHoldsIsSkippedAndTakenUpLater) {
  {
    Database rig = Database::open(rig_file());
    ::palp::testing::store_raster_scan(rig, "rig-i", 3, 6, 2, ScanStatus::kComplete);
  }
  Database source = open_source(rig_file());
  Database lab = Database::open(target("lab.db"));
  Pusher::Options options;
  options.rows_per_transaction = 2;
  const std::atomic<bool> stop{true};
  options.stop = &stop;
  Pusher(source, lab, options).push();  // the scan is in the lab, with its first rows
  Repository labs(lab);
  const std::int64_t id = labs.list_scans().at(0).scan.id;
  const std::int64_t before = labs.count_samples(id);
  {
    RunLockHolder holder;
    const auto other = ScanRunLock::try_acquire(target("lab.db"), id, &holder);  // the other push
    ASSERT_TRUE(other);
    const PushPass skipped = Pusher(source, lab).push();
    ASSERT_EQ(skipped.scans.size(), 1u);
    ASSERT_TRUE(skipped.scans[0].held_by);
    EXPECT_EQ(skipped.scans[0].added.total(), 0);
    EXPECT_EQ(labs.count_samples(id), before);
  }
  const PushPass taken = Pusher(source, lab).push();
  ASSERT_EQ(taken.scans.size(), 1u);
  EXPECT_FALSE(taken.scans[0].held_by);
  EXPECT_EQ(taken.scans[0].added.samples, 6 - before);
  expect_all_scans_copied(source, lab);
}

TEST_P(Push, TheSourceFileIsOnlyRead) {
  {
    Database rig = Database::open(rig_file());
    ::palp::testing::store_raster_scan(rig, "rig-h", 4, 8, 5, ScanStatus::kComplete);
  }
  const std::string before = file_bytes(rig_file());
  {
    Database source = open_source(rig_file());
    EXPECT_TRUE(source.read_only());
    Database lab = Database::open(target("lab.db"));
    Pusher(source, lab).push();
  }
  EXPECT_EQ(file_bytes(rig_file()), before);
}

TEST_P(Push, OneDatabaseIsNotPushedIntoItself) {
  Database a = Database::open(target("same.db"));
  Database b = Database::open(target("same.db"));
  EXPECT_THROW(Pusher(a, b), std::invalid_argument);
}

PALP_ON_BOTH_BACKENDS(Push);

}  // namespace
}  // namespace palp::storage
