// The console's API against a real server on a loopback port the OS picks: the token, unknown
// ids, path traversal, body limits, bad JSON and TOML, clients that leave mid-stream, a second
// controller, and scans started, paused, resumed and stopped through it on the simulator.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "console_scans.hpp"
#include "fixtures.hpp"
#include "http_client.hpp"
#include "palp/console/config_folder.hpp"
#include "palp/console/server.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "scratch_dir.hpp"
#include "wait_until.hpp"

namespace palp::console {
namespace {

using nlohmann::json;
using namespace palp::console::testing;
using palp::testing::ScratchDir;
using palp::testing::wait_until;

using ::palp::testing::read_fixture;
using ::testing::HasSubstr;

std::vector<std::string> event_kinds(const json& scan) {
  std::vector<std::string> kinds;
  for (const auto& e : scan["events"]) kinds.push_back(e["kind"]);
  return kinds;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(ConsoleServer, PicksAFreePortAndServesThePage) {
  ScratchDir dir;
  Server server(options_for(dir));
  ASSERT_NE(server.port(), 0);
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  const Reply page = get(server.port(), "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_THAT(page.body, HasSubstr("palpate console"));
  EXPECT_EQ(get(server.port(), "/console.js").header("Content-Type"), "text/javascript; charset=utf-8");
  const Reply scans = get(server.port(), "/api/scans");
  EXPECT_EQ(scans.status, 200);
  EXPECT_EQ(json::parse(scans.body)["scans"].size(), 0u);     // no database yet: no scans
  EXPECT_FALSE(std::filesystem::exists(dir / "console.db"));  // reading created nothing
}

TEST(ConsoleServer, RefusesAnAddressBeyondLoopbackWithoutAToken) {
  ScratchDir dir;
  ServerOptions o = options_for(dir);
  o.listen.host = "0.0.0.0";
  EXPECT_THROW(Server{o}, std::invalid_argument);
  EXPECT_TRUE(is_loopback_host("127.0.0.1"));
  EXPECT_TRUE(is_loopback_host("::1"));
  EXPECT_FALSE(is_loopback_host("0.0.0.0"));
  EXPECT_FALSE(is_loopback_host("192.168.1.20"));
  EXPECT_EQ(parse_listen_address("127.0.0.1:0").port, 0);
  EXPECT_THROW(parse_listen_address("localhost"), std::invalid_argument);
  EXPECT_THROW(parse_listen_address("127.0.0.1:99999"), std::invalid_argument);
}

TEST(ConsoleServer, WithATokenEveryRequestNeedsIt) {
  ScratchDir dir;
  Server server(options_for(dir, "s3cret-s3cret-s3cret"));
  const auto port = server.port();
  EXPECT_EQ(get(port, "/").status, 401);
  EXPECT_EQ(get(port, "/api/scans").status, 401);
  EXPECT_EQ(get(port, "/api/rig").status, 401);
  EXPECT_EQ(post(port, "/api/scans", read_fixture("test_one_ball.toml")).status, 401);
  EXPECT_EQ(post(port, "/api/rig/estop", "").status, 401);
  EXPECT_EQ(get(port, "/api/scans", with_authorization("Bearer wrong")).status, 401);
  EXPECT_EQ(get(port, "/api/scans", with_authorization("Bearer s3cret-s3cret-s3cret")).status, 200);
  EXPECT_EQ(get(port, "/login?token=wrong").status, 401);
  const Reply login = get(port, "/login?token=s3cret-s3cret-s3cret");
  EXPECT_EQ(login.status, 303);
  const std::string cookie = login.header("Set-Cookie");
  ASSERT_THAT(cookie, HasSubstr("palpate_token=s3cret-s3cret-s3cret"));
  EXPECT_THAT(cookie, HasSubstr("HttpOnly"));
  EXPECT_EQ(get(port, "/", with_cookie("palpate_token=s3cret-s3cret-s3cret")).status, 200);
  EXPECT_EQ(get(port, "/", with_cookie("other=1; palpate_token=nope")).status, 401);
  EXPECT_THROW(LiveSocket{port}, beast::system_error);  // the WebSocket too
  LiveSocket allowed(port, "Bearer s3cret-s3cret-s3cret");
}

TEST(ConsoleServer, TheHistoryListSaysWhichRigRanEachScan) {
  ScratchDir dir;
  {
    storage::Database db = storage::Database::open(dir.file("console.db"));
    storage::Repository repo(db);
    storage::NewScan scan;
    scan.config_text = "x = 1";
    scan.rig = "bench-7";
    repo.create_scan(scan);
    scan.rig = "bench-8";
    repo.create_scan(scan);
  }
  Server server(options_for(dir));
  const Reply r = get(server.port(), "/api/scans");
  ASSERT_EQ(r.status, 200);
  const json scans = json::parse(r.body)["scans"];
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_EQ(scans[0]["rig"], "bench-8");
  EXPECT_EQ(scans[1]["rig"], "bench-7");
  EXPECT_THAT(get(server.port(), "/console.js").body, HasSubstr("s.rig"));
}

TEST(ConsoleServer, UnknownIdsAndPathsAre404AndNoPathReachesAFile) {
  ScratchDir dir;
  {
    storage::Database db = storage::Database::open(dir.file("console.db"));  // an empty database
  }
  Server server(options_for(dir));
  const auto port = server.port();
  for (const std::string target :
       {"/api/scans/999", "/api/scans/abc", "/api/scans/1/map.png", "/api/scans/1/samples?format=csv",
        "/api/scans/-1", "/api/scans/99999999999999999999", "/api/nothing", "/nothing.html"}) {
    EXPECT_EQ(get(port, target).status, 404) << target;
  }
  for (const std::string target :
       {"/../../../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/api/scans/../../../etc/passwd",
        "/console.js/../../../../etc/passwd", "/..%2f..%2f..%2fetc%2fpasswd", "//etc/passwd",
        "/api/scans/1/../../../../etc/passwd"}) {
    const Reply r = get(port, target);
    EXPECT_EQ(r.status, 404) << target;
    EXPECT_THAT(r.body, ::testing::Not(HasSubstr("root:"))) << target;
  }
  EXPECT_EQ(get(port, "/api/scans").status, 200);
}

// The configuration folder (--configs): the page lists its *.toml files and loads one by
// name; nothing else in or beyond the folder is reachable, and the text is the file's.
TEST(ConsoleServer, ConfigFolderListsItsTomlFilesAndServesOnlyThose) {
  ScratchDir dir;
  const std::string folder = dir.file("configs");
  std::filesystem::create_directories(folder + "/nested");
  const std::string text = read_fixture("test_kill_resume.toml");
  for (const std::string name :
       {"b_scan.toml", "a-rig_2.toml", ".hidden.toml", "notes.txt", "nested/c.toml"}) {
    std::ofstream(std::filesystem::path(folder) / name) << text;
  }
  std::filesystem::create_directories(folder + "/dir.toml");
  std::ofstream(dir.file("outside.toml")) << "secret = 1\n";
  ServerOptions o = options_for(dir);
  o.configs_dir = folder;
  Server server(o);
  const auto port = server.port();
  const Reply list = get(port, "/api/configs");
  ASSERT_EQ(list.status, 200) << list.body;
  const json l = json::parse(list.body);
  EXPECT_EQ(l["configs"], (json{"a-rig_2.toml", "b_scan.toml"}));
  EXPECT_EQ(l["folder"], folder);
  const Reply one = get(port, "/api/configs/b_scan.toml");
  ASSERT_EQ(one.status, 200) << one.body;
  EXPECT_EQ(json::parse(one.body)["text"], text);
  EXPECT_EQ(json::parse(get(port, "/api/configs/a-rig_2.toml").body)["name"], "a-rig_2.toml");
  for (const std::string target :
       {"/api/configs/.hidden.toml", "/api/configs/notes.txt", "/api/configs/dir.toml", "/api/configs/nested",
        "/api/configs/nested%2Fc.toml", "/api/configs/..%2Foutside.toml", "/api/configs/../outside.toml",
        "/api/configs/%2E%2E%2Foutside.toml", "/api/configs/missing.toml", "/api/configs/b_scan.toml/x"}) {
    const Reply r = get(port, target);
    EXPECT_EQ(r.status, 404) << target << " " << r.body;
    EXPECT_THAT(r.body, ::testing::Not(HasSubstr("secret"))) << target;
  }
  // A file grown past the limit after listing is refused with its name, and the server goes on.
  std::ofstream(folder + "/b_scan.toml") << std::string(console::kMaxConfigFileBytes + 1, '#');
  const Reply big = get(port, "/api/configs/b_scan.toml");
  EXPECT_EQ(big.status, 500);
  EXPECT_THAT(big.body, HasSubstr("b_scan.toml"));
  EXPECT_EQ(get(port, "/api/configs").status, 200);
}

TEST(ConsoleServer, WithoutAConfigFolderNothingIsListed) {
  ScratchDir dir;
  Server server(options_for(dir));
  const Reply list = get(server.port(), "/api/configs");
  ASSERT_EQ(list.status, 200);
  const json l = json::parse(list.body);
  EXPECT_TRUE(l["folder"].is_null());
  EXPECT_TRUE(l["configs"].empty());
  EXPECT_EQ(get(server.port(), "/api/configs/test_kill_resume.toml").status, 404);
}

TEST(ConsoleServer, OversizedBodiesAre413AndBadInputIs400WithTheKey) {
  ScratchDir dir;
  ServerOptions o = options_for(dir);
  o.body_limit_bytes = 4096;
  Server server(o);
  const auto port = server.port();
  EXPECT_EQ(post(port, "/api/scans", std::string(100000, '#')).status, 413);
  EXPECT_EQ(get(port, "/api/scans").status, 200);  // still serving

  const Reply bad_toml = post(port, "/api/scans", "[region\norigin_mm = ");
  EXPECT_EQ(bad_toml.status, 400);
  std::string config = read_fixture("test_one_ball.toml");
  config.replace(config.find("depth_mm = 0.5"), 14, "depht_mm = 0.5");
  const Reply unknown_key = post(port, "/api/scans", config);
  EXPECT_EQ(unknown_key.status, 400);
  EXPECT_EQ(json::parse(unknown_key.body)["key"], "probe.depht_mm") << unknown_key.body;
  const Reply plan_bad = post(port, "/api/plan", config);
  EXPECT_EQ(plan_bad.status, 400);
  EXPECT_EQ(post(port, "/api/rig/jog", "{not json").status, 400);
  EXPECT_EQ(post(port, "/api/rig/jog", R"({"x_mm": "far"})").status, 400);
  EXPECT_FALSE(std::filesystem::exists(dir / "console.db"));  // nothing written for bad input

  const Reply plan = post(port, "/api/plan", read_fixture("test_one_ball.toml"));
  ASSERT_EQ(plan.status, 200) << plan.body;
  EXPECT_EQ(json::parse(plan.body)["points"], 24);
}

TEST(ConsoleServer, RunsAScanAsTheCliDoesAndClientsLeavingMidStreamLoseNothing) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  LiveSocket live(port);
  const Reply started = post(port, "/api/scans", read_fixture("test_one_ball.toml"));
  ASSERT_EQ(started.status, 201) << started.body;
  const std::int64_t id = json::parse(started.body)["id"];
  const json scan = wait_for_status(port, id, "complete");
  EXPECT_EQ(scan["samples"], 24);
  const auto kinds = event_kinds(scan);
  EXPECT_TRUE(contains(kinds, "start"));
  EXPECT_TRUE(contains(kinds, "configuration"));
  EXPECT_TRUE(contains(kinds, "complete"));
  ASSERT_FALSE(scan["maps"].empty());  // the map made at the end, as `palpate scan` makes it
  EXPECT_EQ(scan["maps"][0]["kind"], "stiffness");
  EXPECT_TRUE(std::filesystem::exists(dir / ("scan_" + std::to_string(id) + ".png")));

  // The live socket saw the samples and the end.
  bool saw_sample = false, saw_complete = false;
  for (int i = 0; i < 200 && !saw_complete; ++i) {
    const auto m = live.read(std::chrono::seconds(5));
    if (!m) break;
    const json j = json::parse(*m);
    if (j["type"] == "sample") saw_sample = true;
    if (j["type"] == "state" && j["state"] == "complete") saw_complete = true;
  }
  EXPECT_TRUE(saw_sample);
  EXPECT_TRUE(saw_complete);

  const Reply csv = get(port, "/api/scans/" + std::to_string(id) + "/samples?format=csv");
  ASSERT_EQ(csv.status, 200);
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 25);
  EXPECT_EQ(csv.body.rfind("probe_order,ix,iy,x_mm", 0), 0u);
  const Reply samples = get(port, "/api/scans/" + std::to_string(id) + "/samples?format=json");
  EXPECT_EQ(json::parse(samples.body)["samples"].size(), 24u);
  EXPECT_EQ(get(port, "/api/scans/" + std::to_string(id) + "/samples?format=xml").status, 400);
  const Reply png = get(port, "/api/scans/" + std::to_string(id) + "/map.png");
  ASSERT_EQ(png.status, 200);
  EXPECT_EQ(png.body.substr(1, 3), "PNG");

  // Clients that go away: one mid-request, one after reading a few bytes of a reply.
  for (int i = 0; i < 5; ++i) {
    net::io_context io;
    tcp::socket half(io);
    half.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    net::write(
        half, net::buffer(std::string("POST /api/scans HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Palpate-Client: t\r\n"
                                      "Content-Type: application/toml\r\nContent-Length: 5000\r\n\r\nabc")));
    half.close();
    tcp::socket reader(io);
    reader.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    net::write(reader, net::buffer("GET /api/scans/" + std::to_string(id) +
                                   "/samples?format=json HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
    char few[16];
    net::read(reader, net::buffer(few));
    reader.close();
  }
  EXPECT_EQ(get(port, "/api/scans/" + std::to_string(id) + "/samples?format=csv").body, csv.body);
  storage::Database db = storage::Database::open(dir.file("console.db"), {storage::OpenOptions::Mode::kRead});
  EXPECT_EQ(storage::Repository(db).count_samples(id), 24);  // nothing lost
}

TEST(ConsoleServer, PausesResumesStopsAndResumesAnInterruptedScanWithOneController) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  const Reply started = post(port, "/api/scans", read_fixture("test_kill_resume.toml"), as_client("A"));
  ASSERT_EQ(started.status, 201) << started.body;
  const std::int64_t id = json::parse(started.body)["id"];
  const std::string base = "/api/scans/" + std::to_string(id);

  EXPECT_EQ(post(port, "/api/scans", read_fixture("test_one_ball.toml"), as_client("A")).status, 409);
  // Another client watches, and may not control.
  EXPECT_EQ(post(port, base + "/pause", "", as_client("B")).status, 409);
  EXPECT_EQ(post(port, base + "/stop", "", as_client("B")).status, 409);
  EXPECT_EQ(get(port, "/api/rig", as_client("B")).status, 200);

  ASSERT_EQ(post(port, base + "/pause", "", as_client("A")).status, 200);
  // The session holds once the probe in progress is stored, and says so (its "pause" event).
  json held;
  ASSERT_TRUE(wait_until([&] {
    held = json::parse(get(port, base).body);
    return contains(event_kinds(held), "pause");
  })) << "the scan never paused: "
      << held["events"].dump();
  const auto paused_at = held["samples"].get<int>();
  // Held: however often it is looked at, the rig says paused and no sample is added.
  for (int look = 0; look < 20; ++look) {
    EXPECT_EQ(json::parse(get(port, "/api/rig").body)["state"], "paused") << "look " << look;
    EXPECT_EQ(json::parse(get(port, base).body)["samples"].get<int>(), paused_at) << "look " << look;
  }
  EXPECT_EQ(post(port, "/api/rig/jog", R"({"x_mm": 1})", as_client("A")).status,
            409);                                                                 // not while a scan runs
  EXPECT_EQ(json::parse(get(port, base).body)["samples"].get<int>(), paused_at);  // still held
  ASSERT_EQ(post(port, base + "/resume", "", as_client("A")).status, 200);
  // It probes again (one more sample), then is stopped.
  ASSERT_TRUE(wait_until([&] { return json::parse(get(port, base).body)["samples"].get<int>() > paused_at; }))
      << "no sample after the resume";
  ASSERT_EQ(post(port, base + "/stop", "", as_client("A")).status, 200);
  json scan = wait_for_status(port, id, "interrupted");
  const int stopped_at = scan["samples"];
  EXPECT_LT(stopped_at, 60);
  auto kinds = event_kinds(scan);
  EXPECT_TRUE(contains(kinds, "pause"));
  EXPECT_TRUE(contains(kinds, "resume"));
  EXPECT_TRUE(contains(kinds, "stop"));

  // The interrupted scan resumes (as palpate scan --resume) and completes, every point once.
  const Reply resumed = post(port, base + "/resume", "", as_client("A"));
  ASSERT_EQ(resumed.status, 200) << resumed.body;
  scan = wait_for_status(port, id, "complete");
  EXPECT_EQ(scan["samples"], 60);
  EXPECT_EQ(post(port, base + "/resume", "", as_client("A")).status, 409);  // complete
  EXPECT_EQ(post(port, "/api/scans/77/resume", "", as_client("A")).status, 404);
  // Idle now: the rig answers jogs from the controller.
  const Reply jog = post(port, "/api/rig/jog", R"({"x_mm": 1, "feed_mm_per_min": 600})", as_client("A"));
  EXPECT_EQ(jog.status, 200) << jog.body;
}

// The emergency stop reaches the stage from inside the scan's current call: the scan ends
// interrupted at once (no further probe), the stage has lost its position, and the rig says so
// until it is homed.
TEST(ConsoleServer, EmergencyStopDuringAScanStopsTheStageAndInterruptsTheScan) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  const Reply started = post(port, "/api/scans", read_fixture("test_kill_resume.toml"), as_client("A"));
  ASSERT_EQ(started.status, 201) << started.body;
  const std::int64_t id = json::parse(started.body)["id"];
  const std::string base = "/api/scans/" + std::to_string(id);
  ASSERT_TRUE(wait_until([&] { return json::parse(get(port, base).body)["samples"].get<int>() >= 3; }))
      << "the scan stored no 3 samples";
  // Anyone may press it, the watching client too.
  const Reply pressed = post(port, "/api/rig/estop", "", as_client("B"));
  ASSERT_EQ(pressed.status, 200) << pressed.body;
  const int samples_at_press = json::parse(get(port, base).body)["samples"];
  const json scan = wait_for_status(port, id, "interrupted");
  EXPECT_LE(scan["samples"].get<int>(), samples_at_press + 1) << "it went on probing";
  // The events record the emergency stop (and, when it came during a stage move, the move
  // that ended with the position lost).
  EXPECT_TRUE(contains(event_kinds(scan), "estop")) << scan["events"].dump();
  json rig;
  wait_until([&] {
    rig = json::parse(get(port, "/api/rig").body);
    return rig["scan_id"].is_null() && rig["state"] == "position lost";
  });
  EXPECT_EQ(rig["state"], "position lost") << rig.dump();
  EXPECT_TRUE(rig["scan_id"].is_null());
  // Nothing moves until homed: a jog is refused by the stage.
  EXPECT_EQ(post(port, "/api/rig/jog", R"({"x_mm": 1})", as_client("A")).status, 502);
  // Unlocking leaves the alarm, not the lost position (this simulated stage has no homing).
  const Reply unlocked = post(port, "/api/rig/unlock", "", as_client("A"));
  EXPECT_EQ(unlocked.status, 200) << unlocked.body;
  EXPECT_EQ(json::parse(unlocked.body)["state"], "position lost") << unlocked.body;
  EXPECT_EQ(post(port, "/api/rig/jog", R"({"x_mm": 1})", as_client("A")).status, 502);
}

std::string exact(double v) {
  std::ostringstream out;
  out << std::setprecision(17) << v;
  return out.str();
}

// "min max" as the map's X-Palpate-Value-Range header states it.
std::pair<double, double> range_header(const Reply& r) {
  std::istringstream in(r.header("X-Palpate-Value-Range"));
  std::pair<double, double> range{0.0, 0.0};
  in >> range.first >> range.second;
  return range;
}

// Two scans side by side: GET /api/compare gives each map's value range and the range covering
// both, and map.png draws each at that range (?min=&max=, checked, part of the image cache's key).
TEST(ConsoleServer, ComparesTwoScansMapsAtOneColourScale) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  std::string stiffer = read_fixture("test_one_ball.toml");
  stiffer.replace(stiffer.find("youngs_modulus_kpa = 90"), 23, "youngs_modulus_kpa = 180");
  const std::int64_t a = run_to_completion(port, read_fixture("test_one_ball.toml"));
  const std::int64_t b = run_to_completion(port, stiffer);
  const std::string as = std::to_string(a), bs = std::to_string(b);

  const Reply compared = get(port, "/api/compare?a=" + as + "&b=" + bs);
  ASSERT_EQ(compared.status, 200) << compared.body;
  const json c = json::parse(compared.body);
  const double a_min = c["a"]["value_min_n_per_mm"], a_max = c["a"]["value_max_n_per_mm"];
  const double b_min = c["b"]["value_min_n_per_mm"], b_max = c["b"]["value_max_n_per_mm"];
  EXPECT_LT(a_max, b_max) << "the stiffer phantom maps higher";
  const double lo = c["common"]["value_min_n_per_mm"], hi = c["common"]["value_max_n_per_mm"];
  EXPECT_EQ(lo, std::min(a_min, b_min));
  EXPECT_EQ(hi, std::max(a_max, b_max));
  EXPECT_EQ(c["a"]["id"], a);
  EXPECT_EQ(c["b"]["samples"], 24);

  // Each map's own range is what its image reports; drawn at the common range it differs from
  // its own-range image, and asking for its own range gives that image byte for byte.
  const Reply own_a = get(port, "/api/scans/" + as + "/map.png");
  ASSERT_EQ(own_a.status, 200);
  EXPECT_EQ(range_header(own_a), std::pair(a_min, a_max));
  const Reply common_a = get(port, c["a"]["map"].get<std::string>());
  const Reply common_b = get(port, c["b"]["map"].get<std::string>());
  ASSERT_EQ(common_a.status, 200) << common_a.body;
  ASSERT_EQ(common_b.status, 200) << common_b.body;
  EXPECT_EQ(common_a.body.substr(1, 3), "PNG");
  EXPECT_EQ(common_b.body.substr(1, 3), "PNG");
  EXPECT_NE(common_a.body, own_a.body) << "the common range was not applied";
  EXPECT_NE(common_a.body, common_b.body);
  const Reply own_range =
      get(port, "/api/scans/" + as + "/map.png?min=" + exact(a_min) + "&max=" + exact(a_max));
  ASSERT_EQ(own_range.status, 200) << own_range.body;
  EXPECT_EQ(own_range.body, own_a.body);
  EXPECT_EQ(get(port, "/api/scans/" + as + "/map.png?min=" + exact(lo) + "&max=" + exact(hi)).body,
            common_a.body);

  // Bad ranges and comparisons: 400 naming the parameter, 404 for an unknown scan.
  const std::string map = "/api/scans/" + as + "/map.png";
  for (const auto& [query, key] :
       std::vector<std::pair<std::string, std::string>>{{"?min=abc&max=1", "min"},
                                                        {"?min=0&max=", "max"},
                                                        {"?min=nan&max=1", "min"},
                                                        {"?min=0&max=inf", "max"},
                                                        {"?min=1e999&max=2", "min"},
                                                        {"?min=0.5", "max"},
                                                        {"?max=0.5", "min"},
                                                        {"?min=2&max=1", "max"},
                                                        {"?min=1&max=1", "max"}}) {
    const Reply r = get(port, map + query);
    EXPECT_EQ(r.status, 400) << query << " " << r.body;
    if (r.status == 400) {
      EXPECT_EQ(json::parse(r.body)["key"], key) << query;
    }
  }
  for (const auto& [query, key] : std::vector<std::pair<std::string, std::string>>{
           {"?a=" + as, "b"}, {"?b=" + bs, "a"}, {"?a=x&b=" + bs, "a"}, {"?a=" + as + "&b=-2", "b"}}) {
    const Reply r = get(port, "/api/compare" + query);
    EXPECT_EQ(r.status, 400) << query << " " << r.body;
    if (r.status == 400) {
      EXPECT_EQ(json::parse(r.body)["key"], key) << query;
    }
  }
  EXPECT_EQ(get(port, "/api/compare?a=" + as + "&b=999").status, 404);
  EXPECT_EQ(get(port, "/api/compare?a=" + as + "&b=" + bs).body, compared.body);  // still serving
}

// The live view of an adaptive scan: its posterior std (an image, and the values on the grid)
// from the samples stored so far; the std is small where the strategy probed. A raster scan
// has none.
TEST(ConsoleServer, AnAdaptiveScansPosteriorStdIsServedAndSmallWhereItProbed) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  // The threshold method's stiffness, whose scatter the std's contrast below was set for.
  const Reply started = post(
      port, "/api/scans", palp::testing::with_threshold_method(read_fixture("adaptive_small_phantom.toml")));
  ASSERT_EQ(started.status, 201) << started.body;
  const std::string base = "/api/scans/" + json::parse(started.body)["id"].dump();
  // While it runs (or once it is done), as soon as samples are in.
  Reply live_std;
  wait_until([&] {
    live_std = get(port, base + "/std.png");
    return live_std.status == 200;
  });
  ASSERT_EQ(live_std.status, 200) << live_std.body;
  EXPECT_EQ(live_std.body.substr(1, 3), "PNG");
  const json scan = wait_for_status(port, json::parse(started.body)["id"], "complete");

  const Reply posterior = get(port, base + "/posterior");
  ASSERT_EQ(posterior.status, 200) << posterior.body;
  const json p = json::parse(posterior.body);
  const int nx = p["nx"], ny = p["ny"];
  EXPECT_EQ(nx, 31);
  EXPECT_EQ(ny, 13);
  ASSERT_EQ(p["std_n_per_mm"].size(), static_cast<std::size_t>(nx * ny));
  ASSERT_EQ(p["probes"].size(), scan["samples"].get<std::size_t>());
  std::vector<bool> probed(static_cast<std::size_t>(nx * ny), false);
  for (std::size_t i = 0; i < p["probes"].size(); ++i) {
    const json& probe = p["probes"][i];
    EXPECT_EQ(probe["order"], i);
    const auto ix = probe["ix"].get<std::size_t>(), iy = probe["iy"].get<std::size_t>();
    probed[iy * static_cast<std::size_t>(nx) + ix] = true;
  }
  double at_probes = 0.0, elsewhere = 0.0;
  int n_probes = 0, n_elsewhere = 0;
  for (std::size_t k = 0; k < probed.size(); ++k) {
    const double s = p["std_n_per_mm"][k];
    EXPECT_GE(s, 0.0);
    (probed[k] ? at_probes : elsewhere) += s;
    ++(probed[k] ? n_probes : n_elsewhere);
  }
  ASSERT_GT(n_probes, 0);
  ASSERT_GT(n_elsewhere, 0);
  EXPECT_LT(at_probes / n_probes, 0.5 * (elsewhere / n_elsewhere))
      << "std at the probes " << at_probes / n_probes << ", elsewhere " << elsewhere / n_elsewhere;
  EXPECT_EQ(get(port, base + "/std.png").status, 200);

  // A raster scan has no posterior; an unknown scan none either.
  const Reply raster = post(port, "/api/scans", read_fixture("test_one_ball.toml"));
  ASSERT_EQ(raster.status, 201) << raster.body;
  const std::int64_t raster_id = json::parse(raster.body)["id"];
  wait_for_status(port, raster_id, "complete");
  EXPECT_EQ(get(port, "/api/scans/" + std::to_string(raster_id) + "/std.png").status, 404);
  EXPECT_EQ(get(port, "/api/scans/" + std::to_string(raster_id) + "/posterior").status, 404);
  EXPECT_EQ(get(port, "/api/scans/999/std.png").status, 404);
}

std::string replaced_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "'" << from << "' is not in the fixture";
    return text;
  }
  return text.replace(at, from.size(), to);
}

// The one-ball strip widened to 11 x 7 points at 2 mm, as a continuous scan: 11 lines along y.
std::string continuous_one_ball() {
  std::string text =
      replaced_once(read_fixture("test_one_ball.toml"), "strategy = \"raster\"", "strategy = \"continuous\"");
  text = replaced_once(text, "origin_mm = [71, 18.5]", "origin_mm = [65, 16.5]");
  return replaced_once(text, "size_mm = [10, 6]", "size_mm = [20, 12]");
}

std::vector<std::string> map_kinds(const json& scan) {
  std::vector<std::string> kinds;
  for (const auto& m : scan["maps"]) kinds.push_back(m["kind"]);
  return kinds;
}

// A complete continuous scan once its friction-ratio map, made after the stiffness map, is in.
// A continuous scan's run ends with its maps: stiffness, friction ratio, then Young's modulus
// (from each bin's force at the known depth), the last thing the run does.
json wait_for_both_maps(std::uint16_t port, std::int64_t id) {
  json scan = wait_for_status(port, id, "complete");
  wait_until([&] {
    if (contains(map_kinds(scan), "friction_ratio") && contains(map_kinds(scan), "modulus")) return true;
    scan = json::parse(get(port, "/api/scans/" + std::to_string(id)).body);
    return false;
  });
  return scan;
}

struct StoredLine {
  std::int64_t id = 0;
  int index = 0;
  std::int64_t readings = 0;
};

std::vector<StoredLine> stored_lines(const std::string& db_path, std::int64_t scan_id) {
  storage::Database db = storage::Database::open(db_path, {storage::OpenOptions::Mode::kRead});
  std::vector<StoredLine> out;
  for (const auto& l : storage::Repository(db).list_lines(scan_id))
    out.push_back({l.id, l.line_index, l.reading_count});
  return out;
}

// A continuous scan through the console: lines and readings stored, both maps made, the map
// image drawn from the binned readings, progress told in lines with no per-point samples, and
// the readings downloadable as `palpate export` writes them.
TEST(ConsoleServer, RunsAContinuousScanAndServesItsMapsAndReadings) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  LiveSocket live(port);
  const Reply started = post(port, "/api/scans", continuous_one_ball());
  ASSERT_EQ(started.status, 201) << started.body;
  const std::int64_t id = json::parse(started.body)["id"];
  const std::string base = "/api/scans/" + std::to_string(id);
  const json scan = wait_for_both_maps(port, id);
  EXPECT_EQ(scan["scan"]["strategy"], "continuous");
  const std::int64_t readings = scan["readings"];
  EXPECT_GT(readings, 11 * 40) << "12 mm at 30 mm/s and 80 Hz: about 30 a line, more with the ramps";
  EXPECT_EQ(scan["lines"], 11) << "one line along y per grid column";
  EXPECT_EQ(scan["samples"], 0);
  EXPECT_TRUE(contains(map_kinds(scan), "stiffness")) << scan["maps"].dump();
  EXPECT_TRUE(contains(map_kinds(scan), "friction_ratio")) << scan["maps"].dump();
  EXPECT_TRUE(std::filesystem::exists(dir / ("scan_" + std::to_string(id) + ".png")));
  EXPECT_TRUE(std::filesystem::exists(dir / ("scan_" + std::to_string(id) + "_friction.png")));
  const json list = json::parse(get(port, "/api/scans").body)["scans"];
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0]["readings"], readings);

  const Reply png = get(port, base + "/map.png");
  ASSERT_EQ(png.status, 200) << png.body;
  EXPECT_EQ(png.header("Content-Type"), "image/png");
  EXPECT_EQ(png.body.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const auto [lo, hi] = range_header(png);
  EXPECT_GT(hi, lo) << png.header("X-Palpate-Value-Range");
  EXPECT_GT(lo, 0.0);
  const Reply compared = get(port, "/api/compare?a=" + std::to_string(id) + "&b=" + std::to_string(id));
  ASSERT_EQ(compared.status, 200) << compared.body;
  EXPECT_EQ(json::parse(compared.body)["a"]["samples"], 77) << "a bin at every grid point";
  EXPECT_EQ(get(port, base + "/std.png").status, 404);  // no posterior: not adaptive

  // The live socket told lines, never a point's sample, and ended with every line and reading.
  bool saw_sample = false, saw_complete = false;
  json last_progress;
  std::int64_t readings_before = 0;
  for (int i = 0; i < 400 && !saw_complete; ++i) {
    const auto m = live.read(std::chrono::seconds(5));
    if (!m) break;
    const json j = json::parse(*m);
    if (j["type"] == "sample") saw_sample = true;
    if (j["type"] == "progress") {
      EXPECT_EQ(j["unit"], "lines") << j.dump();
      EXPECT_EQ(j["planned"], 11) << j.dump();
      EXPECT_GE(j["readings"].get<std::int64_t>(), readings_before) << j.dump();
      readings_before = j["readings"];
      last_progress = j;
    }
    if (j["type"] == "state" && j["state"] == "complete") saw_complete = true;
  }
  EXPECT_FALSE(saw_sample);
  EXPECT_TRUE(saw_complete);
  ASSERT_FALSE(last_progress.is_null()) << "no progress message";
  EXPECT_EQ(last_progress["done"], 11) << last_progress.dump();
  EXPECT_EQ(last_progress["readings"], readings) << last_progress.dump();

  // The samples download of a continuous scan is its readings, a row each.
  const Reply csv = get(port, base + "/samples?format=csv");
  ASSERT_EQ(csv.status, 200) << csv.body;
  EXPECT_EQ(csv.body.rfind("line_index,time_s,x_mm,y_mm,", 0), 0u) << csv.body.substr(0, 200);
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), readings + 1);
  const Reply readings_json = get(port, base + "/samples?format=json");
  ASSERT_EQ(readings_json.status, 200);
  const json r = json::parse(readings_json.body);
  EXPECT_EQ(r["readings"].size(), static_cast<std::size_t>(readings));
  EXPECT_EQ(r["scan"]["id"], id);
  EXPECT_EQ(get(port, base + "/samples?format=xml").status, 400);
}

// Pause, resume and stop of a continuous scan, then its resume from interrupted: the held scan
// stores no line, the resumed one slides only the lines not stored, none twice.
TEST(ConsoleServer, PausesStopsAndResumesAContinuousScanSlidingNoLineTwice) {
  // fixtures/test_kill_resume.toml (10 x 6 points at 1 mm, 10 lines) sliding at 1 mm/s, with the
  // simulator's clock slowed to take about a second a line.
  std::string config = replaced_once(read_fixture("test_kill_resume.toml"), "strategy = \"raster\"",
                                     "strategy = \"continuous\"");
  config = replaced_once(config, "factor = 35", "factor = 8");
  config += "\n[continuous]\nspeed_mm_per_s = 1\n";
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  const Reply started = post(port, "/api/scans", config, as_client("A"));
  ASSERT_EQ(started.status, 201) << started.body;
  const std::int64_t id = json::parse(started.body)["id"];
  const std::string base = "/api/scans/" + std::to_string(id);
  const auto lines_now = [&] { return json::parse(get(port, base).body)["lines"].get<int>(); };
  const auto wait_for_lines = [&](int n) {
    wait_until([&] { return lines_now() >= n; });
    return lines_now();
  };

  ASSERT_GE(wait_for_lines(1), 1);
  ASSERT_EQ(post(port, base + "/pause", "", as_client("A")).status, 200);
  // The session holds once the line in progress is stored, and says so.
  json scan;
  wait_until([&] {
    scan = json::parse(get(port, base).body);
    return contains(event_kinds(scan), "pause");
  });
  ASSERT_TRUE(contains(event_kinds(scan), "pause")) << "the scan never paused: " << scan["events"].dump();
  EXPECT_EQ(json::parse(get(port, "/api/rig").body)["state"], "paused");
  const int held_lines = lines_now();
  const std::int64_t held_readings = json::parse(get(port, base).body)["readings"];
  ASSERT_LT(held_lines, 9) << "too late to test a pause";
  // Held: however often it is looked at, no line slides and no reading is added.
  for (int look = 0; look < 20; ++look) {
    EXPECT_EQ(json::parse(get(port, "/api/rig").body)["state"], "paused") << "look " << look;
    EXPECT_EQ(lines_now(), held_lines) << "a line slid while paused (look " << look << ")";
    EXPECT_EQ(json::parse(get(port, base).body)["readings"], held_readings) << "look " << look;
  }
  ASSERT_EQ(post(port, base + "/resume", "", as_client("A")).status, 200);
  EXPECT_GT(wait_for_lines(held_lines + 1), held_lines) << "no line after the resume";
  ASSERT_EQ(post(port, base + "/stop", "", as_client("A")).status, 200);
  scan = wait_for_status(port, id, "interrupted");
  const auto kinds = event_kinds(scan);
  EXPECT_TRUE(contains(kinds, "pause"));
  EXPECT_TRUE(contains(kinds, "resume"));
  EXPECT_TRUE(contains(kinds, "stop"));
  const auto before = stored_lines(dir.file("console.db"), id);
  ASSERT_GE(before.size(), static_cast<std::size_t>(held_lines + 1));
  ASSERT_LT(before.size(), 10u) << "it completed before the stop";
  EXPECT_EQ(scan["lines"], before.size());

  // Resumed from interrupted through the API: it completes with every line once, the lines
  // stored before the stop unchanged, and its maps made.
  const Reply resumed = post(port, base + "/resume", "", as_client("A"));
  ASSERT_EQ(resumed.status, 200) << resumed.body;
  scan = wait_for_both_maps(port, id);
  const auto after = stored_lines(dir.file("console.db"), id);
  std::set<int> indices;
  for (const auto& l : after) {
    EXPECT_TRUE(indices.insert(l.index).second) << "line " << l.index << " twice";
    EXPECT_GT(l.readings, 0) << "line " << l.index;
  }
  EXPECT_EQ(indices.size(), 10u) << "one line per grid column";
  ASSERT_GE(after.size(), before.size());
  for (std::size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(after[i].id, before[i].id);
    EXPECT_EQ(after[i].index, before[i].index);
    EXPECT_EQ(after[i].readings, before[i].readings);
  }
  EXPECT_EQ(scan["lines"], 10);
  EXPECT_TRUE(contains(map_kinds(scan), "stiffness")) << scan["maps"].dump();
  EXPECT_TRUE(contains(map_kinds(scan), "friction_ratio")) << scan["maps"].dump();
  EXPECT_EQ(post(port, base + "/resume", "", as_client("A")).status, 409);  // complete
}

TEST(ConsoleServer, ShowsAScanRunByPalpateScanInAnotherProcess) {
  ScratchDir dir;
  Server server(options_for(dir));
  ::palp::testing::ChildProcess scan(
      ::palp::testing::palpate_args({"scan", "--quiet", "--no-map", "--config",
                                     ::palp::testing::fixture_path("test_one_ball.toml"), "--db",
                                     dir.file("console.db")}),
      dir.file("scan.out"), dir.file("scan.err"));
  ASSERT_EQ(scan.wait_for(std::chrono::seconds(300)), 0) << ::palp::testing::read_file(dir.file("scan.err"));
  const json list = json::parse(get(server.port(), "/api/scans").body)["scans"];
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0]["status"], "complete");
  EXPECT_EQ(list[0]["samples"], 24);
}

TEST(ConsoleServer, StopsCleanlyWhileAScanRuns) {
  ScratchDir dir;
  std::int64_t id = 0;
  {
    Server server(options_for(dir));
    const Reply started = post(server.port(), "/api/scans", read_fixture("test_kill_resume.toml"));
    ASSERT_EQ(started.status, 201);
    id = json::parse(started.body)["id"];
    // Destroyed while the scan is under way (a sample in, far from its 60).
    ASSERT_TRUE(wait_until([&] {
      return json::parse(get(server.port(), "/api/scans/" + std::to_string(id)).body)["samples"].get<int>() >=
             1;
    })) << "the scan stored no sample";
  }
  storage::Database db = storage::Database::open(dir.file("console.db"), {storage::OpenOptions::Mode::kRead});
  EXPECT_EQ(storage::Repository(db).get_scan(id)->status, storage::ScanStatus::kInterrupted);
}

}  // namespace
}  // namespace palp::console
