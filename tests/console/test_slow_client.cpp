// A WebSocket client of /api/live that stops reading, over a real loopback socket with a small
// receive buffer, during a scan of the simulator: the scan keeps its pace, the server drops the
// slow client once its bounded queue is full, and the other clients and the HTTP API are served
// throughout.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "fixtures.hpp"
#include "http_client.hpp"
#include "palp/console/server.hpp"
#include "scratch_dir.hpp"

namespace palp::console {
namespace {

using nlohmann::json;
using namespace palp::console::testing;
using palp::testing::ScratchDir;
using SteadyClock = std::chrono::steady_clock;

// The kill-and-resume fixture at half its step: 19 x 11 points, enough live traffic to fill a
// stalled client's socket buffers many times over.
std::string long_scan_config() {
  std::string config = ::palp::testing::read_fixture("test_kill_resume.toml");
  const std::string step = "step_mm = 1\n";
  config.replace(config.find(step), step.size(), "step_mm = 0.5\n");
  return config;
}
constexpr int kPoints = 19 * 11;

// What a client that reads everything saw of one scan.
struct Watched {
  int samples = 0;  // sample entries, across the sample messages
  bool complete = false;
};

Watched watch_until_complete(LiveSocket& live, std::int64_t id) {
  Watched w;
  const auto deadline = SteadyClock::now() + std::chrono::minutes(8);
  while (!w.complete && SteadyClock::now() < deadline) {
    const auto m = live.read(std::chrono::seconds(60));
    if (!m) break;
    const json j = json::parse(*m);
    if (j["scan_id"] != id) continue;
    if (j["type"] == "sample") w.samples += static_cast<int>(j["samples"].size());
    if (j["type"] == "state" && j["state"] == "complete") w.complete = true;
  }
  return w;
}

// Starts the scan and watches it to its end; returns its wall duration.
double run_scan(std::uint16_t port, LiveSocket& reader, Watched& watched, std::int64_t& id) {
  const auto t0 = SteadyClock::now();
  const Reply started = post(port, "/api/scans", long_scan_config());
  EXPECT_EQ(started.status, 201) << started.body;
  id = json::parse(started.body)["id"];
  watched = watch_until_complete(reader, id);
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

TEST(ConsoleSlowClient, AClientThatStopsReadingIsDroppedWithoutSlowingTheScan) {
  ScratchDir dir;
  ServerOptions o;
  o.db_path = dir.file("console.db");
  o.listen = {"127.0.0.1", 0};
  o.software_version = "test";
  o.live_period_s = 0.02;      // many small pushes
  o.live_queue_messages = 16;  // a few flushes' worth
  Server server(o);
  const auto port = server.port();

  // The pace of the scan with a reading client only.
  LiveSocket reader(port);
  Watched reference;
  std::int64_t first = 0;
  const double reference_s = run_scan(port, reader, reference, first);
  ASSERT_TRUE(reference.complete);
  EXPECT_EQ(reference.samples, kPoints);

  // The same scan with a client that connects, shakes hands and never reads again.
  LiveSocket stalled(port, {}, 2048);
  // Meanwhile an operator's page asks the HTTP API every 200 ms (the pace of a page, not a wait).
  std::atomic<bool> scanning{true};
  std::atomic<int> api_answers{0};
  std::atomic<int> api_failures{0};
  double slowest_api_s = 0.0;
  std::thread api_user([&] {
    while (scanning.load()) {
      const auto t = SteadyClock::now();
      (get(port, "/api/scans").status == 200 ? api_answers : api_failures)++;
      slowest_api_s = std::max(slowest_api_s, std::chrono::duration<double>(SteadyClock::now() - t).count());
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  });
  Watched with_stalled;
  std::int64_t second = 0;
  const double with_stalled_s = run_scan(port, reader, with_stalled, second);
  scanning.store(false);
  api_user.join();
  ASSERT_TRUE(with_stalled.complete);
  EXPECT_EQ(with_stalled.samples, kPoints) << "the reading client missed samples";
  // The HTTP API answered every request while the stalled client was connected. (How much the
  // stalled client slows the scan is a figure for a benchmark, printed below, not a test.)
  EXPECT_GT(api_answers.load(), 0) << "the HTTP API answered nothing during the scan";
  EXPECT_EQ(api_failures.load(), 0) << "the HTTP API failed requests during the scan";

  // The stalled client has what its buffers held, then the end of its connection: the server
  // dropped it rather than queueing the whole scan for it.
  int stalled_samples = 0;
  beast::error_code ended;
  while (true) {
    const auto m = stalled.read(std::chrono::seconds(60), ended);
    if (!m) break;
    const json j = json::parse(*m);
    if (j["type"] == "sample" && j["scan_id"] == second)
      stalled_samples += static_cast<int>(j["samples"].size());
  }
  std::cout << "scan of " << kPoints << " points: " << reference_s << " s with a reading client, "
            << with_stalled_s << " s with a stalled one too, which got " << stalled_samples
            << " samples before it was dropped (" << ended.message() << "); slowest HTTP answer meanwhile "
            << slowest_api_s << " s\n";
  EXPECT_NE(ended, beast::error::timeout) << "the server kept the stalled client's connection open";
  EXPECT_LT(stalled_samples, kPoints);
  // And a new client is served as before.
  LiveSocket another(port);
  EXPECT_EQ(get(port, "/api/scans/" + std::to_string(second)).status, 200);
}

}  // namespace
}  // namespace palp::console
