// Continuous scans: the surface registration's lattice contacts (each committed on its own as
// it is found, or a whole lattice at once as version 6 stored it), and the slid lines, each
// committed with all its readings in one transaction.

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/storage_error.hpp"
#include "scratch_dir.hpp"
#include "sql_query.hpp"
#include "storage_backends.hpp"
#include "wait_until.hpp"

namespace palp::storage {
namespace {

using ::testing::HasSubstr;

NewScan continuous_scan() {
  NewScan s;
  s.strategy = "continuous";
  s.config_text = "[continuous]\nspeed_mm_per_s = 15\n";
  s.software_version = "0.1.0";
  s.planned_points = 40;
  return s;
}

SurfaceContactRecord example_contact(int order, int ix, int iy) {
  SurfaceContactRecord c;
  c.point_order = order;
  c.ix = ix;
  c.iy = iy;
  c.x_mm = 10.0 * ix + 0.25;
  c.y_mm = 10.0 * iy - 0.5;
  c.stage_x_mm = 60.0 + 10.0 * ix;
  c.stage_y_mm = 40.0 + 10.0 * iy;
  c.contact_z_mm = -12.0 - 0.125 * order;
  return c;
}

LineRecord example_line(std::int64_t scan_id, int index) {
  LineRecord l;
  l.scan_id = scan_id;
  l.line_index = index;
  l.axis = "y";
  l.segments = 3;
  l.started_s = 10.0 * index;
  l.finished_s = 10.0 * index + 7.5;
  return l;
}

// Every value distinct, so that a column swapped on the way in or out shows.
ReadingRecord example_reading(int line, int k) {
  const double base = 1000.0 * line + 10.0 * k;
  ReadingRecord r;
  r.time_s = base + 0.1;
  r.x_mm = base + 0.2;
  r.y_mm = base + 0.3;
  r.stage_x_mm = base + 0.4;
  r.stage_y_mm = base + 0.5;
  r.stage_z_mm = -(base + 0.6);
  r.tau_g = {base + 1.1, base + 1.2, -(base + 1.3)};
  r.force_n = {base + 2.1, -(base + 2.2), base + 2.3};
  r.normal_force_n = base + 3.1;
  r.friction_force_n = base + 3.2;
  r.residual = base + 3.3;
  r.flags = static_cast<std::uint32_t>(k % 2 == 0 ? 0 : sample_flags::kFeedHold);
  return r;
}

std::vector<ReadingRecord> example_readings(int line, int n) {
  std::vector<ReadingRecord> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) out.push_back(example_reading(line, k));
  return out;
}

int count_rows(Database& db, const std::string& table) {
  return ::palp::testing::query_int(db, "SELECT count(*) FROM " + table);
}

void expect_same_reading(const ReadingRecord& out, const ReadingRecord& in) {
  EXPECT_DOUBLE_EQ(out.time_s, in.time_s);
  EXPECT_DOUBLE_EQ(out.x_mm, in.x_mm);
  EXPECT_DOUBLE_EQ(out.y_mm, in.y_mm);
  EXPECT_DOUBLE_EQ(out.stage_x_mm, in.stage_x_mm);
  EXPECT_DOUBLE_EQ(out.stage_y_mm, in.stage_y_mm);
  EXPECT_DOUBLE_EQ(out.stage_z_mm, in.stage_z_mm);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(out.tau_g[i], in.tau_g[i]) << i;
    EXPECT_DOUBLE_EQ(out.force_n[i], in.force_n[i]) << i;
  }
  EXPECT_DOUBLE_EQ(out.normal_force_n, in.normal_force_n);
  EXPECT_DOUBLE_EQ(out.friction_force_n, in.friction_force_n);
  EXPECT_DOUBLE_EQ(out.residual, in.residual);
  EXPECT_EQ(out.flags, in.flags);
}

class LinesTest : public ::palp::testing::OnBothBackends {};
class SurfaceContactsTest : public ::palp::testing::OnBothBackends {};

TEST(SampleFlags, NamesCoverEveryBitWithFeedHoldLast) {
  EXPECT_EQ(sample_flags::kAll, (1u << sample_flags::kNames.size()) - 1);
  EXPECT_EQ(sample_flags::kFeedHold, 1u << 5);
  EXPECT_STREQ(sample_flags::kNames[5], "feed_hold");
  EXPECT_EQ(sample_flags::kAll & sample_flags::kFeedHold, sample_flags::kFeedHold);
}

TEST_P(SurfaceContactsTest, RoundTripByPointOrderWithAMissingContactAsNull) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  std::vector<SurfaceContactRecord> in = {example_contact(2, 1, 1), example_contact(0, 0, 0),
                                          example_contact(1, 1, 0)};
  in[0].contact_z_mm = kMissing;           // no contact at (1, 1)
  in[1].contact_sigma_mm = 0.0125;         // a contact fitted to its curve; (1, 0) a crossing
  for (auto& c : in) c.scan_id = id + 99;  // ignored: the argument names the scan
  repo.store_surface_contacts(id, in);
  EXPECT_EQ(
      ::palp::testing::query_int(db, "SELECT count(*) FROM surface_contacts WHERE contact_z_mm IS NULL"), 1);
  const auto out = repo.list_surface_contacts(id);
  ASSERT_EQ(out.size(), 3u);
  for (int order = 0; order < 3; ++order) {
    const SurfaceContactRecord& c = out[static_cast<std::size_t>(order)];
    const SurfaceContactRecord& expected = *std::find_if(
        in.begin(), in.end(), [&](const SurfaceContactRecord& r) { return r.point_order == order; });
    SCOPED_TRACE(order);
    EXPECT_GT(c.id, 0);
    EXPECT_EQ(c.scan_id, id);
    EXPECT_EQ(c.point_order, order);
    EXPECT_EQ(c.ix, expected.ix);
    EXPECT_EQ(c.iy, expected.iy);
    EXPECT_DOUBLE_EQ(c.x_mm, expected.x_mm);
    EXPECT_DOUBLE_EQ(c.y_mm, expected.y_mm);
    EXPECT_DOUBLE_EQ(c.stage_x_mm, expected.stage_x_mm);
    EXPECT_DOUBLE_EQ(c.stage_y_mm, expected.stage_y_mm);
    if (order == 2) {
      EXPECT_TRUE(std::isnan(c.contact_z_mm));
    } else {
      EXPECT_DOUBLE_EQ(c.contact_z_mm, expected.contact_z_mm);
    }
    if (order == 0) {
      EXPECT_DOUBLE_EQ(c.contact_sigma_mm, 0.0125);
    } else {
      EXPECT_TRUE(std::isnan(c.contact_sigma_mm)) << "no sigma stored as NULL";
    }
  }
  EXPECT_TRUE(repo.list_surface_contacts(id + 1).empty());
}

TEST_P(SurfaceContactsTest, EachContactIsCommittedOnItsOwnAsItIsInserted) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  // Another connection sees only what is committed.
  Database other = Database::open(target("a.db"), {.mode = OpenOptions::Mode::kRead});
  const auto committed = [&] { return count_rows(other, "surface_contacts"); };
  for (int i = 0; i < 4; ++i) {
    SurfaceContactRecord c = example_contact(i, i, 0);
    if (i == 2) c.contact_z_mm = kMissing;  // no contact there: stored as such
    const std::int64_t row = repo.insert_surface_contact(id, c);
    EXPECT_GT(row, 0);
    EXPECT_EQ(committed(), i + 1) << "contact " << i << " is committed when insert_surface_contact returns";
  }
  const auto out = repo.list_surface_contacts(id);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_TRUE(std::isnan(out[2].contact_z_mm));
  EXPECT_DOUBLE_EQ(out[3].contact_z_mm, example_contact(3, 3, 0).contact_z_mm);
  for (const auto& c : out) EXPECT_FALSE(c.recorded_at.empty()) << "contact " << c.point_order;
  // A point searched twice is refused and changes nothing.
  try {
    repo.insert_surface_contact(id, example_contact(1, 1, 0));
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kDuplicate);
    EXPECT_THAT(std::string(e.what()), HasSubstr("surface contact 1")) << e.what();
  }
  EXPECT_EQ(committed(), 4);
  SurfaceContactRecord bad = example_contact(4, 4, 0);
  bad.stage_y_mm = std::numeric_limits<double>::infinity();
  EXPECT_THROW(repo.insert_surface_contact(id, bad), std::invalid_argument);
  EXPECT_EQ(committed(), 4);
}

TEST_P(SurfaceContactsTest, KillNineDuringTheRegistrationKeepsEveryContactInsertedBefore) {
  const std::string path = target("a.db");
  std::int64_t id = 0;
  {
    Database db = Database::open(path);
    Repository repo(db);
    id = repo.create_scan(continuous_scan());
  }
  int told[2];
  ASSERT_EQ(::pipe(told), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child stores contacts one by one, telling the parent after each, until it is killed.
    ::close(told[0]);
    Database db = Database::open(path);
    Repository repo(db);
    for (int i = 0; i < 100000; ++i) {
      repo.insert_surface_contact(id, example_contact(i, i % 100, i / 100));
      const char one = 1;
      if (::write(told[1], &one, 1) != 1) ::_exit(2);
    }
    ::_exit(0);
  }
  ::close(told[1]);
  // Killed once it has reported 5 contacts stored (it may have stored more since).
  int reported = 0;
  char byte = 0;
  while (reported < 5 && ::read(told[0], &byte, 1) == 1) ++reported;
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ::close(told[0]);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child stopped by itself";
  ASSERT_EQ(reported, 5);
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  Repository repo(db);
  const auto contacts = repo.list_surface_contacts(id);
  ASSERT_GE(contacts.size(), 5u) << "every contact reported stored survives the kill";
  for (std::size_t i = 0; i < contacts.size(); ++i) EXPECT_EQ(contacts[i].point_order, static_cast<int>(i));
  // The resumed registration stores the point that was in progress.
  const int next = static_cast<int>(contacts.size());
  EXPECT_NO_THROW(repo.insert_surface_contact(id, example_contact(next, next % 100, next / 100)));
}

TEST_P(SurfaceContactsTest, StoredTwiceIsDuplicateAndStoresNothing) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  repo.store_surface_contacts(id, {example_contact(0, 0, 0), example_contact(1, 1, 0)});
  // Other point orders: no unique key is hit, yet a second registration must not mix in.
  try {
    repo.store_surface_contacts(id, {example_contact(5, 0, 1), example_contact(6, 1, 1)});
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kDuplicate);
    EXPECT_EQ(e.path(), target("a.db"));
    EXPECT_THAT(std::string(e.what()), HasSubstr("scan " + std::to_string(id))) << e.what();
  }
  EXPECT_EQ(repo.list_surface_contacts(id).size(), 2u);
  EXPECT_EQ(count_rows(db, "surface_contacts"), 2);
}

TEST_P(SurfaceContactsTest, RepeatedPointOrderRollsBackTheContactsBeforeIt) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  try {
    repo.store_surface_contacts(
        id, {example_contact(0, 0, 0), example_contact(1, 1, 0), example_contact(1, 2, 0)});
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kDuplicate);
    if (on_sqlite()) {
      EXPECT_EQ(e.sqlite_extended_code(), SQLITE_CONSTRAINT_UNIQUE);
    } else {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("SQLSTATE 23505"));
    }
  }
  EXPECT_EQ(count_rows(db, "surface_contacts"), 0);
  // Nothing stored, so the registration can still be stored.
  repo.store_surface_contacts(id, {example_contact(0, 0, 0)});
  EXPECT_EQ(repo.list_surface_contacts(id).size(), 1u);
}

TEST_P(SurfaceContactsTest, UnknownScanViolatesForeignKey) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  try {
    repo.store_surface_contacts(42, {example_contact(0, 0, 0)});
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kConstraint);
    if (on_sqlite()) {
      EXPECT_EQ(e.sqlite_extended_code(), SQLITE_CONSTRAINT_FOREIGNKEY);
    } else {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("SQLSTATE 23503"));
    }
  }
  EXPECT_EQ(count_rows(db, "surface_contacts"), 0);
}

TEST_P(SurfaceContactsTest, NonFinitePositionIsRefusedNamingTheFieldAndStoresNothing) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  SurfaceContactRecord bad = example_contact(1, 1, 0);
  bad.stage_y_mm = std::numeric_limits<double>::infinity();
  try {
    repo.store_surface_contacts(id, {example_contact(0, 0, 0), bad});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("stage_y_mm")) << e.what();
    EXPECT_THAT(std::string(e.what()), HasSubstr("inf")) << e.what();
  }
  SurfaceContactRecord missing_x = example_contact(1, 1, 0);
  missing_x.x_mm = kMissing;
  EXPECT_THROW(repo.store_surface_contacts(id, {missing_x}), std::invalid_argument);
  SurfaceContactRecord infinite_z = example_contact(1, 1, 0);
  infinite_z.contact_z_mm = -std::numeric_limits<double>::infinity();
  EXPECT_THROW(repo.store_surface_contacts(id, {infinite_z}), std::invalid_argument);
  EXPECT_EQ(count_rows(db, "surface_contacts"), 0);
}

TEST_P(LinesTest, LineAndReadingsRoundTripEveryField) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  LineRecord line = example_line(id, 4);
  line.flags = sample_flags::kSafetyLimit;
  const auto readings = example_readings(4, 3);
  const auto line_id = repo.insert_line(line, readings);
  EXPECT_GT(line_id, 0);

  const auto lines = repo.list_lines(id);
  ASSERT_EQ(lines.size(), 1u);
  const LineRecord& l = lines[0];
  EXPECT_EQ(l.id, line_id);
  EXPECT_EQ(l.scan_id, id);
  EXPECT_EQ(l.line_index, 4);
  EXPECT_EQ(l.axis, "y");
  EXPECT_EQ(l.segments, 3);
  EXPECT_EQ(l.flags, sample_flags::kSafetyLimit);
  EXPECT_DOUBLE_EQ(l.started_s, line.started_s);
  EXPECT_DOUBLE_EQ(l.finished_s, line.finished_s);
  EXPECT_FALSE(l.recorded_at.empty());
  EXPECT_EQ(l.reading_count, 3);

  const auto out = repo.list_readings(id);
  ASSERT_EQ(out.size(), 3u);
  for (std::size_t k = 0; k < out.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_GT(out[k].id, 0);
    EXPECT_EQ(out[k].line_id, line_id);
    EXPECT_EQ(out[k].line_index, 4);
    expect_same_reading(out[k], readings[k]);
  }
  EXPECT_EQ(repo.count_readings(id), 3);
}

TEST_P(LinesTest, MissingLineTimesAreNullAndAnEmptyLineIsStored) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  LineRecord line = example_line(id, 0);
  line.axis = "x";
  line.segments = 0;
  line.started_s = kMissing;
  line.finished_s = kMissing;
  line.recorded_at = "2026-12-01T00:00:00.000Z";
  repo.insert_line(line, {});
  EXPECT_EQ(::palp::testing::query_int(db, "SELECT count(*) FROM scan_lines WHERE started_s IS NULL"), 1);
  const auto lines = repo.list_lines(id);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].axis, "x");
  EXPECT_TRUE(std::isnan(lines[0].started_s));
  EXPECT_TRUE(std::isnan(lines[0].finished_s));
  EXPECT_EQ(lines[0].recorded_at, "2026-12-01T00:00:00.000Z");
  EXPECT_EQ(lines[0].reading_count, 0);
  EXPECT_EQ(repo.count_readings(id), 0);
}

TEST_P(LinesTest, DuplicateLineIsDuplicateAndStoresNothing) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  repo.insert_line(example_line(id, 2), example_readings(2, 3));
  try {
    repo.insert_line(example_line(id, 2), example_readings(2, 5));
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kDuplicate);
    if (on_sqlite()) {
      EXPECT_EQ(e.sqlite_code(), SQLITE_CONSTRAINT);
      EXPECT_EQ(e.sqlite_extended_code(), SQLITE_CONSTRAINT_UNIQUE);
    } else {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("SQLSTATE 23505"));
    }
    EXPECT_THAT(std::string(e.what()), HasSubstr("line 2")) << e.what();
  }
  EXPECT_EQ(repo.count_readings(id), 3);
  EXPECT_EQ(repo.list_lines(id).size(), 1u);
  // The same line index in another scan is fine.
  const auto other = repo.create_scan(continuous_scan());
  EXPECT_NO_THROW(repo.insert_line(example_line(other, 2), example_readings(2, 1)));
}

TEST_P(LinesTest, ALineWhoseReadingFailsLeavesNeitherLineNorReadings) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  // Fails the third reading of a line, after the line row and two readings went in.
  if (on_sqlite()) {
    db.connection().exec(
        "CREATE TEMP TRIGGER third_reading_fails BEFORE INSERT ON readings "
        "WHEN (SELECT count(*) FROM readings WHERE line_id = NEW.line_id) >= 2 "
        "BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  } else {
    db.connection().exec(
        "CREATE FUNCTION third_reading_fails() RETURNS trigger LANGUAGE plpgsql AS $$ BEGIN "
        "IF (SELECT count(*) FROM readings WHERE line_id = NEW.line_id) >= 2 THEN "
        "RAISE EXCEPTION 'injected failure' USING ERRCODE = 'check_violation'; END IF; RETURN NEW; END $$; "
        "CREATE TRIGGER third_reading_fails BEFORE INSERT ON readings FOR EACH ROW "
        "EXECUTE FUNCTION third_reading_fails()");
  }
  try {
    repo.insert_line(example_line(id, 0), example_readings(0, 4));
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kConstraint) << e.what();
    EXPECT_THAT(std::string(e.what()), HasSubstr("injected failure")) << e.what();
  }
  EXPECT_EQ(count_rows(db, "scan_lines"), 0);
  EXPECT_EQ(count_rows(db, "readings"), 0);
  // A line that fits under the failure is stored whole: the failure was the trigger's.
  repo.insert_line(example_line(id, 0), example_readings(0, 2));
  EXPECT_EQ(repo.count_readings(id), 2);
}

TEST_P(LinesTest, NonFiniteReadingIsRefusedNamingTheFieldBeforeAnythingIsWritten) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  struct Case {
    const char* field;
    void (*spoil)(ReadingRecord&);
  };
  const Case cases[] = {
      {"time_s", [](ReadingRecord& r) { r.time_s = kMissing; }},
      {"stage_z_mm", [](ReadingRecord& r) { r.stage_z_mm = std::numeric_limits<double>::infinity(); }},
      {"tau_g[2]", [](ReadingRecord& r) { r.tau_g[2] = kMissing; }},
      {"force_n[1]", [](ReadingRecord& r) { r.force_n[1] = -std::numeric_limits<double>::infinity(); }},
      {"friction_force_n", [](ReadingRecord& r) { r.friction_force_n = kMissing; }},
      {"residual", [](ReadingRecord& r) { r.residual = kMissing; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.field);
    auto readings = example_readings(7, 3);
    c.spoil(readings[1]);
    try {
      repo.insert_line(example_line(id, 7), readings);
      FAIL() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_THAT(what, HasSubstr(std::string(c.field) + " must be finite"));
      EXPECT_THAT(what, HasSubstr("reading 1 of line 7"));
    }
  }
  EXPECT_EQ(count_rows(db, "scan_lines"), 0);
  EXPECT_EQ(count_rows(db, "readings"), 0);
}

TEST_P(LinesTest, UnknownScanViolatesForeignKeyAndBadAxisTheCheck) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  try {
    repo.insert_line(example_line(42, 0), example_readings(0, 2));
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kConstraint);
    if (on_sqlite()) {
      EXPECT_EQ(e.sqlite_extended_code(), SQLITE_CONSTRAINT_FOREIGNKEY);
    } else {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("SQLSTATE 23503"));
    }
  }
  const auto id = repo.create_scan(continuous_scan());
  LineRecord diagonal = example_line(id, 0);
  diagonal.axis = "z";
  try {
    repo.insert_line(diagonal, example_readings(0, 2));
    FAIL() << "expected StorageError";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), StorageError::Kind::kConstraint);
    if (on_sqlite()) {
      EXPECT_EQ(e.sqlite_extended_code(), SQLITE_CONSTRAINT_CHECK);
    } else {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("SQLSTATE 23514"));
    }
  }
  EXPECT_EQ(count_rows(db, "scan_lines"), 0);
  EXPECT_EQ(count_rows(db, "readings"), 0);
}

TEST_P(LinesTest, ListedInTheOrderStoredWithTheirReadingsInLineOrder) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  const auto other = repo.create_scan(continuous_scan());
  // A resumed scan stores the lines it redoes after those it kept: storage order, not index.
  const std::vector<std::pair<int, int>> stored = {{2, 3}, {0, 1}, {1, 4}};  // (line, readings)
  for (const auto& [line, n] : stored) {
    repo.insert_line(example_line(id, line), example_readings(line, n));
    repo.insert_line(example_line(other, line), example_readings(line + 10, 2));  // interleaved
  }
  const auto lines = repo.list_lines(id);
  ASSERT_EQ(lines.size(), 3u);
  for (std::size_t i = 0; i < stored.size(); ++i) {
    EXPECT_EQ(lines[i].line_index, stored[i].first) << i;
    EXPECT_EQ(lines[i].reading_count, stored[i].second) << i;
  }
  const auto readings = repo.list_readings(id);
  ASSERT_EQ(readings.size(), 8u);
  std::size_t at = 0;
  for (std::size_t i = 0; i < stored.size(); ++i) {
    for (int k = 0; k < stored[i].second; ++k, ++at) {
      SCOPED_TRACE(at);
      EXPECT_EQ(readings[at].line_index, stored[i].first);
      EXPECT_EQ(readings[at].line_id, lines[i].id);
      expect_same_reading(readings[at], example_reading(stored[i].first, k));
      if (k > 0) {
        EXPECT_GT(readings[at].id, readings[at - 1].id);
      }
    }
  }
  EXPECT_EQ(repo.count_readings(id), 8);
  EXPECT_EQ(repo.count_readings(other), 6);
  EXPECT_EQ(repo.count_readings(other + 1), 0);
}

TEST_P(LinesTest, ListScansCountsReadingsBesideSamples) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  NewScan raster = continuous_scan();
  raster.strategy = "raster";
  const auto discrete = repo.create_scan(raster);
  SampleRecord sample;
  sample.scan_id = discrete;
  repo.insert_sample(sample);
  const auto continuous = repo.create_scan(continuous_scan());
  repo.insert_line(example_line(continuous, 0), example_readings(0, 3));
  repo.insert_line(example_line(continuous, 1), example_readings(1, 2));
  const auto list = repo.list_scans();
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].scan.id, continuous);
  EXPECT_EQ(list[0].scan.strategy, "continuous");
  EXPECT_EQ(list[0].sample_count, 0);
  EXPECT_EQ(list[0].reading_count, 5);
  EXPECT_EQ(list[1].scan.id, discrete);
  EXPECT_EQ(list[1].sample_count, 1);
  EXPECT_EQ(list[1].reading_count, 0);
}

TEST_P(LinesTest, DeletingAScanCascadesToContactsLinesAndReadings) {
  Database db = Database::open(target("a.db"));
  Repository repo(db);
  const auto id = repo.create_scan(continuous_scan());
  const auto kept = repo.create_scan(continuous_scan());
  for (const auto scan : {id, kept}) {
    repo.store_surface_contacts(scan, {example_contact(0, 0, 0), example_contact(1, 1, 0)});
    repo.insert_line(example_line(scan, 0), example_readings(0, 3));
  }
  db.connection().exec("DELETE FROM scans WHERE id = " + std::to_string(id));
  EXPECT_EQ(count_rows(db, "surface_contacts"), 2);
  EXPECT_EQ(count_rows(db, "scan_lines"), 1);
  EXPECT_EQ(count_rows(db, "readings"), 3);
  EXPECT_EQ(repo.count_readings(kept), 3);
}

// A process killed while storing lines loses at most the line in progress: every stored line
// has all its readings.
TEST_P(LinesTest, KillNineLosesAtMostTheLineInProgress) {
  const std::string path = target("a.db");
  std::int64_t id = 0;
  {
    Database db = Database::open(path);
    Repository repo(db);
    id = repo.create_scan(continuous_scan());
  }
  constexpr int kReadingsPerLine = 400;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child stores lines until it is killed, closing nothing.
    Database db = Database::open(path);
    Repository repo(db);
    for (int line = 0; line < 100000; ++line) {
      repo.insert_line(example_line(id, line), example_readings(line, kReadingsPerLine));
    }
    ::_exit(0);
  }
  {
    // Killed once a few lines are in, most likely in the middle of the next one.
    Database watcher = Database::open(path, {.mode = OpenOptions::Mode::kRead});
    ::palp::testing::wait_until([&] { return count_rows(watcher, "scan_lines") >= 3; },
                                ::palp::testing::kObservableDeadline, std::chrono::milliseconds(2));
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child finished every line before it was killed";
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  Database db = Database::open(path, {.mode = OpenOptions::Mode::kExisting});
  Repository repo(db);
  const auto lines = repo.list_lines(id);
  ASSERT_GE(lines.size(), 3u);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i].line_index, static_cast<int>(i));
    EXPECT_EQ(lines[i].reading_count, kReadingsPerLine) << "line " << i;
  }
  EXPECT_EQ(repo.count_readings(id), static_cast<std::int64_t>(lines.size()) * kReadingsPerLine);
  // The resumed scan stores the line that was in progress.
  const int next = static_cast<int>(lines.size());
  EXPECT_NO_THROW(repo.insert_line(example_line(id, next), example_readings(next, kReadingsPerLine)));
}

PALP_ON_BOTH_BACKENDS(LinesTest);
PALP_ON_BOTH_BACKENDS(SurfaceContactsTest);

}  // namespace
}  // namespace palp::storage
