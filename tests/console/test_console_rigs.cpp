// The console over a database that several rigs share: GET /api/scans lists every rig's scans,
// names the rigs and filters by one; and a scan that another process writes into the database
// shows as running elsewhere with the progress its stored rows tell, growing as they come in,
// and as interrupted once that process is killed and its run lock gone. On both backends: a
// SQLite file that two processes of one computer share, and a schema of the test's PostgreSQL
// cluster.

#include <chrono>
#include <csignal>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "fixtures.hpp"
#include "http_client.hpp"
#include "palp/console/server.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"
#include "scoped_lock_dir.hpp"
#include "sliding_reading.hpp"
#include "storage_backends.hpp"
#include "wait_until.hpp"

namespace palp::console {
namespace {

using namespace palp::console::testing;
using nlohmann::json;
using palp::testing::ChildProcess;
using palp::testing::OnBothBackends;
using palp::testing::ScopedLockDir;

class ConsoleRigs : public OnBothBackends {
 protected:
  // A console on the test's database, on a port the OS picks.
  std::unique_ptr<Server> serve() {
    ServerOptions o;
    o.db_path = target();
    o.listen = {"127.0.0.1", 0};
    o.software_version = "test";
    return std::make_unique<Server>(o);
  }
  std::int64_t stored_scan(const std::string& rig, storage::ScanStatus status) {
    storage::Database db = storage::Database::open(target());
    storage::Repository repo(db);
    storage::NewScan scan;
    scan.rig = rig;
    scan.sample_name = "sample of " + rig;
    scan.planned_points = 4;
    const std::int64_t id = repo.create_scan(scan);
    repo.set_status(id, status);
    return id;
  }
};

json scans_of(std::uint16_t port, const std::string& target) {
  const Reply r = get(port, target);
  EXPECT_EQ(r.status, 200) << r.body;
  return r.status == 200 ? json::parse(r.body) : json::object();
}

TEST_P(ConsoleRigs, ListsEveryRigsScansAndFiltersByRig) {
  const std::int64_t a = stored_scan("rig-a", storage::ScanStatus::kComplete);
  const std::int64_t b1 = stored_scan("rig-b", storage::ScanStatus::kComplete);
  const std::int64_t b2 = stored_scan("rig-b", storage::ScanStatus::kInterrupted);
  const auto server = serve();

  const json all = scans_of(server->port(), "/api/scans");
  EXPECT_EQ(all["rigs"], json({"rig-a", "rig-b"}));
  EXPECT_TRUE(all["rig"].is_null());
  ASSERT_EQ(all["scans"].size(), 3u);
  EXPECT_EQ(all["scans"][0]["id"], b2);  // newest first
  EXPECT_EQ(all["scans"][2]["id"], a);
  for (const auto& s : all["scans"]) {
    EXPECT_FALSE(s["running_elsewhere"].get<bool>()) << s.dump();
    EXPECT_TRUE(s["progress"].is_null()) << s.dump();
  }

  const json only_b = scans_of(server->port(), "/api/scans?rig=rig-b");
  EXPECT_EQ(only_b["rig"], "rig-b");
  EXPECT_EQ(only_b["rigs"], json({"rig-a", "rig-b"})) << "the rigs whatever the filter";
  ASSERT_EQ(only_b["scans"].size(), 2u);
  EXPECT_EQ(only_b["scans"][0]["id"], b2);
  EXPECT_EQ(only_b["scans"][1]["id"], b1);
  for (const auto& s : only_b["scans"]) EXPECT_EQ(s["rig"], "rig-b");

  const json only_a = scans_of(server->port(), "/api/scans?rig=rig-a");
  ASSERT_EQ(only_a["scans"].size(), 1u);
  EXPECT_EQ(only_a["scans"][0]["id"], a);

  EXPECT_TRUE(scans_of(server->port(), "/api/scans?rig=rig%20c")["scans"].empty());
}

// The fixture's scan run by rig `rig`, its grid 30 rows high: many seconds of scanning, so that
// it is still running while the test watches its rows grow.
std::string long_scan_config(const palp::testing::ScratchDir& dir, const std::string& rig) {
  std::string text = palp::testing::read_fixture("test_kill_resume.toml");
  const auto put = [&text](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  put("[scan]\n", "[scan]\nrig = \"" + rig + "\"\n");
  put("size_mm = [9, 5]", "size_mm = [9, 29]");
  const std::string path = dir.file(rig + ".toml");
  palp::testing::write_file(path, text);
  return path;
}

constexpr std::int64_t kLongPoints = 300;  // 10 x 30

TEST_P(ConsoleRigs, AScanAnotherProcessWritesShowsItsGrowingProgressThenInterruptedOnceKilled) {
  const ScopedLockDir locks(dir().file("locks"));  // the child inherits it: one run lock for both
  stored_scan("rig-a", storage::ScanStatus::kComplete);
  const auto server = serve();
  ChildProcess scan(palp::testing::palpate_args({"scan", "--db", target(), "--config",
                                                 long_scan_config(dir(), "rig-b"), "--no-map", "--quiet"}),
                    dir().file("scan.out"), dir().file("scan.err"));

  // The other rig's scan, as the listing shows it while it runs.
  const auto running = [&](std::int64_t more_than) {
    json shown;
    const bool seen = palp::testing::wait_until([&] {
      const json list = scans_of(server->port(), "/api/scans?rig=rig-b");
      if (list["scans"].size() != 1) return scan.wait_for(std::chrono::milliseconds(0)) != -1;
      shown = list["scans"][0];
      return (shown["status"] == "running" && shown["progress"].is_object() &&
              shown["progress"]["done"].get<std::int64_t>() > more_than) ||
             scan.wait_for(std::chrono::milliseconds(0)) != -1;
    });
    EXPECT_TRUE(seen) << shown.dump();
    EXPECT_EQ(scan.wait_for(std::chrono::milliseconds(0)), -1)
        << "the scan ended: " << palp::testing::read_file(dir().file("scan.err"));
    return shown;
  };
  const json first = running(0);
  ASSERT_EQ(first["status"], "running") << first.dump();
  EXPECT_TRUE(first["running_elsewhere"].get<bool>());
  EXPECT_EQ(first["rig"], "rig-b");
  EXPECT_EQ(first["progress"]["unit"], "points");
  EXPECT_EQ(first["progress"]["planned"], kLongPoints);
  const std::int64_t done = first["progress"]["done"];
  EXPECT_LT(done, kLongPoints);
  const json later = running(done);
  ASSERT_EQ(later["status"], "running") << later.dump();
  EXPECT_GT(later["progress"]["done"].get<std::int64_t>(), done);

  // The scan's own page says so too.
  const std::int64_t id = later["id"];
  const Reply details = get(server->port(), "/api/scans/" + std::to_string(id));
  ASSERT_EQ(details.status, 200) << details.body;
  const json d = json::parse(details.body);
  EXPECT_EQ(d["scan"]["status"], "running");
  EXPECT_GE(d["progress"]["done"].get<std::int64_t>(), later["progress"]["done"].get<std::int64_t>());

  EXPECT_EQ(scan.kill9(), 128 + SIGKILL);
  json ended;
  EXPECT_TRUE(palp::testing::wait_until([&] {
    const json list = scans_of(server->port(), "/api/scans?rig=rig-b");
    if (list["scans"].size() != 1) return false;
    ended = list["scans"][0];
    return ended["status"] != "running";
  })) << ended.dump();
  EXPECT_EQ(ended["status"], "interrupted");
  EXPECT_FALSE(ended["running_elsewhere"].get<bool>());
  EXPECT_TRUE(ended["progress"].is_null());
  EXPECT_GE(ended["samples"].get<std::int64_t>(), later["progress"]["done"].get<std::int64_t>());
}

// A continuous scan counts its lines: of the lines along the axis of its first line (one per
// grid column along y), none planned while no line is stored (the axis is chosen then).
TEST_P(ConsoleRigs, AContinuousScanRunningElsewhereCountsItsStoredLines) {
  const ScopedLockDir locks(dir().file("locks"));
  std::string config = palp::testing::read_fixture("test_kill_resume.toml");  // a 10 x 6 grid
  const std::string raster = "strategy = \"raster\"";
  ASSERT_NE(config.find(raster), std::string::npos);
  config.replace(config.find(raster), raster.size(), "strategy = \"continuous\"");
  storage::Database db = storage::Database::open(target());
  storage::Repository repo(db);
  storage::NewScan scan;
  scan.rig = "rig-c";
  scan.strategy = "continuous";
  scan.config_text = config;
  scan.planned_points = 60;
  const std::int64_t id = repo.create_scan(scan);
  // This process runs it, as far as the console can tell: it holds the scan's run lock.
  std::optional<storage::ScanRunLock> lock = storage::ScanRunLock::try_acquire(target(), id, nullptr);
  ASSERT_TRUE(lock.has_value());
  const auto server = serve();
  const auto shown = [&] { return scans_of(server->port(), "/api/scans?rig=rig-c")["scans"].at(0); };

  const json registering = shown();
  EXPECT_EQ(registering["status"], "running");
  EXPECT_TRUE(registering["running_elsewhere"].get<bool>());
  EXPECT_EQ(registering["progress"],
            json({{"done", 0}, {"planned", nullptr}, {"unit", "lines"}, {"readings", 0}}));

  for (int index = 0; index < 2; ++index) {
    storage::LineRecord line;
    line.scan_id = id;
    line.line_index = index;
    line.axis = "y";
    line.segments = 1;
    line.started_s = index;
    line.finished_s = index + 0.5;
    std::vector<storage::ReadingRecord> readings;
    readings.reserve(5);
    for (int k = 0; k < 5; ++k)
      readings.push_back(palp::testing::sliding_reading(index + 0.1 * k, 45.0 + index, 19.0 + k));
    repo.insert_line(line, readings);
  }
  EXPECT_EQ(shown()["progress"], json({{"done", 2}, {"planned", 10}, {"unit", "lines"}, {"readings", 10}}));
  const Reply details = get(server->port(), "/api/scans/" + std::to_string(id));
  ASSERT_EQ(details.status, 200) << details.body;
  EXPECT_EQ(json::parse(details.body)["progress"]["done"], 2);

  lock.reset();  // the process that ran it is gone, its scan still `running` in the table
  const json left = shown();
  EXPECT_EQ(left["status"], "interrupted");
  EXPECT_TRUE(left["progress"].is_null());
}

PALP_ON_BOTH_BACKENDS(ConsoleRigs);

}  // namespace
}  // namespace palp::console
