// The console against the attacks a local web server meets, on a real server on a loopback
// port the OS picks: a rebinding page's foreign Host, a page of another origin, a form's or a
// no-cors fetch's request (no X-Palpate-Client, a text/plain body), oversized headers, token
// guessing (on a clock the test steps), weak tokens, and symlinks in the configuration folder.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "expect_throws_message.hpp"
#include "fixtures.hpp"
#include "http_client.hpp"
#include "palp/console/config_folder.hpp"
#include "palp/console/server.hpp"
#include "scratch_dir.hpp"
#include "wait_until.hpp"

namespace palp::console {
namespace {

using nlohmann::json;
using namespace palp::console::testing;
using palp::testing::ScratchDir;
using ::testing::HasSubstr;

const std::string kToken = "correct-horse-battery-staple";

using ::palp::testing::read_fixture;

ServerOptions options_for(const ScratchDir& dir, const std::string& token = {}) {
  ServerOptions o;
  o.db_path = dir.file("console.db");
  o.listen = {"127.0.0.1", 0};
  o.token = token;
  o.software_version = "test";
  return o;
}

RequestOptions with_host(std::string host) {
  RequestOptions o;
  o.host = std::move(host);
  return o;
}

RequestOptions with_origin(std::string origin) {
  RequestOptions o;
  o.origin = std::move(origin);
  return o;
}

// The rig panel's stage position once the rig is open and idle.
json idle_position_mm(std::uint16_t port) {
  json rig;
  if (::palp::testing::wait_until([&] {
        rig = json::parse(get(port, "/api/rig").body);
        return rig.value("state", "") == "idle" && rig.contains("position_mm");
      }))
    return rig["position_mm"];
  ADD_FAILURE() << "the rig never became idle: " << rig.dump();
  return rig;
}

// No scan in the database and none running here.
void expect_no_scan(std::uint16_t port) {
  const json scans = json::parse(get(port, "/api/scans").body);
  EXPECT_TRUE(scans["scans"].empty()) << scans.dump();
  EXPECT_TRUE(scans["running_here"].is_null()) << scans.dump();
}

TEST(SecHost, AForeignHostIsRefusedOnReadsAndControlAndTheStageDoesNotMove) {
  ScratchDir dir;
  ServerOptions o = options_for(dir);
  o.rig_config_path = ::palp::testing::fixture_path("test_one_ball.toml");
  Server server(o);
  const auto port = server.port();
  const json before = idle_position_mm(port);
  ASSERT_TRUE(before.is_array()) << before.dump();

  const Reply read = get(port, "/api/scans", with_host("evil.example"));
  EXPECT_EQ(read.status, 403);
  EXPECT_THAT(read.body, HasSubstr("evil.example"));
  EXPECT_THAT(read.body, HasSubstr("--allow-host"));
  EXPECT_THAT(read.body, ::testing::Not(HasSubstr("scans\"")));
  EXPECT_EQ(get(port, "/", with_host("evil.example:" + std::to_string(port))).status, 403);
  RequestOptions jog = with_host("evil.example");
  jog.content_type = "application/json";
  const Reply moved = post(port, "/api/rig/jog", R"({"x_mm": 5})", jog);
  EXPECT_EQ(moved.status, 403);
  EXPECT_THAT(moved.body, HasSubstr("evil.example"));
  EXPECT_EQ(live_upgrade_status(port, "evil.example", ""), 403);

  // The stage is where it was: a jog the console takes moves y only.
  RequestOptions ours;
  ours.content_type = "application/json";
  const Reply step = post(port, "/api/rig/jog", R"({"y_mm": 1})", ours);
  ASSERT_EQ(step.status, 200) << step.body;
  const json after = json::parse(step.body)["position_mm"];
  EXPECT_NEAR(after[0].get<double>(), before[0].get<double>(), 1e-3) << "the refused jog moved x";
  EXPECT_NEAR(after[1].get<double>(), before[1].get<double>() + 1.0, 1e-3);

  for (const std::string& host :
       std::vector<std::string>{"127.0.0.1", "127.0.0.1:" + std::to_string(port), "localhost",
                                "localhost:" + std::to_string(port), "[::1]:" + std::to_string(port)}) {
    EXPECT_EQ(get(port, "/api/scans", with_host(host)).status, 200) << host;
  }
  EXPECT_EQ(live_upgrade_status(port, "localhost:" + std::to_string(port), ""), 101);
}

TEST(SecHost, AnAllowedHostNameIsServed) {
  ScratchDir dir;
  ServerOptions o = options_for(dir);
  o.allowed_hosts = {"labpc.example"};
  Server server(o);
  EXPECT_EQ(get(server.port(), "/api/scans", with_host("labpc.example:8080")).status, 200);
  EXPECT_EQ(get(server.port(), "/api/scans", with_host("other.example")).status, 403);
  o.allowed_hosts = {"not a name"};
  o.listen.port = 0;
  PALP_EXPECT_THROWS_MESSAGE(Server refused(o), std::invalid_argument, "--allow-host");
}

TEST(SecOrigin, AnotherOriginMayNotControlNorListenButMayLinkToThePage) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  const std::string own = "http://127.0.0.1:" + std::to_string(port);
  const std::string other_port = "http://127.0.0.1:" + std::to_string(port == 65535 ? 1 : port + 1);
  for (const std::string& origin : {other_port, std::string("http://evil.example"), std::string("null")}) {
    const Reply r = post(port, "/api/scans", read_fixture("test_one_ball.toml"), with_origin(origin));
    EXPECT_EQ(r.status, 403) << origin;
    EXPECT_THAT(r.body, HasSubstr("Origin")) << origin;
    EXPECT_EQ(post(port, "/api/rig/estop", "", with_origin(origin)).status, 403) << origin;
    EXPECT_EQ(live_upgrade_status(port, "127.0.0.1", origin), 403) << origin;
    EXPECT_EQ(get(port, "/api/scans", with_origin(origin)).status, 200) << origin;  // no CORS: unreadable
  }
  expect_no_scan(port);
  EXPECT_EQ(live_upgrade_status(port, "127.0.0.1", own), 101);
  EXPECT_EQ(live_upgrade_status(port, "127.0.0.1", "http://localhost:" + std::to_string(port)), 101);
  const Reply started = post(port, "/api/plan", read_fixture("test_one_ball.toml"), with_origin(own));
  EXPECT_EQ(started.status, 200) << started.body;
}

TEST(SecHeader, AControlRequestWithoutTheClientHeaderIsRefused) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  for (const std::string path : {"/api/scans", "/api/plan", "/api/rig/estop", "/api/rig/home"}) {
    const Reply r = post(port, path, read_fixture("test_one_ball.toml"), as_client(""));
    EXPECT_EQ(r.status, 403) << path;
    EXPECT_THAT(r.body, HasSubstr("X-Palpate-Client")) << path;
  }
  // A preflight is never granted (no Access-Control-Allow-* header).
  RequestOptions preflight;
  preflight.client = "";
  preflight.origin = "http://evil.example";
  preflight.headers = {{"Access-Control-Request-Method", "POST"}};
  const Reply options = request(port, http::verb::options, "/api/scans", preflight);
  EXPECT_EQ(options.status, 403);
  EXPECT_EQ(options.header("Access-Control-Allow-Origin"), "");
  expect_no_scan(port);
}

TEST(SecContentType, OnlyTomlAndJsonBodiesAreTaken) {
  ScratchDir dir;
  Server server(options_for(dir));
  const auto port = server.port();
  for (const std::string type :
       {"text/plain", "text/plain;charset=UTF-8", "application/x-www-form-urlencoded",
        "multipart/form-data; boundary=b", ""}) {
    RequestOptions o;
    o.content_type = type;
    const Reply r = post(port, "/api/scans", read_fixture("test_one_ball.toml"), o);
    EXPECT_EQ(r.status, 415) << type;
    EXPECT_THAT(r.body, HasSubstr(type.empty() ? "got none" : type)) << type;
  }
  expect_no_scan(port);
  RequestOptions json_type;
  json_type.content_type = "application/json; charset=utf-8";
  EXPECT_EQ(post(port, "/api/rig/home", "{}", json_type).status, 409);                // taken (and no rig)
  const Reply started = post(port, "/api/plan", read_fixture("test_one_ball.toml"));  // application/toml
  EXPECT_EQ(started.status, 200) << started.body;
}

TEST(SecHeaders, HeadersOverTheLimitGet431) {
  ScratchDir dir;
  Server server(options_for(dir));
  RequestOptions big;
  big.headers = {{"X-Padding", std::string(20000, 'a')}};
  const Reply r = get(server.port(), "/api/scans", big);
  EXPECT_EQ(r.status, 431);
  EXPECT_THAT(r.body, HasSubstr("headers larger than"));
  EXPECT_EQ(get(server.port(), "/api/scans").status, 200);
}

// The back-off's clock, stepped by the test.
struct SteppedClock {
  std::atomic<std::int64_t> offset_ms{0};
  std::function<std::chrono::steady_clock::time_point()> reader() {
    return [this] {
      return std::chrono::steady_clock::time_point(std::chrono::hours(1000) +
                                                   std::chrono::milliseconds(offset_ms.load()));
    };
  }
};

TEST(SecThrottle, WrongTokensAreRateLimitedPerAddressAndTheRightOneWorksAfterTheWait) {
  ScratchDir dir;
  SteppedClock clock;
  ServerOptions o = options_for(dir, kToken);
  o.auth_clock = clock.reader();
  Server server(o);
  const auto port = server.port();
  const auto bearer = [](const std::string& t) { return with_authorization("Bearer " + t); };
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(get(port, "/api/scans", bearer("guess-" + std::to_string(i))).status, 401);
  EXPECT_EQ(get(port, "/login?token=guess-3").status, 401);
  EXPECT_EQ(get(port, "/api/scans", with_cookie("palpate_token=guess-4")).status, 401);
  // Five wrong: even the right token waits now, on the API, the login and the live socket.
  const Reply held = get(port, "/api/scans", bearer(kToken));
  EXPECT_EQ(held.status, 429) << held.body;
  EXPECT_EQ(held.header("Retry-After"), "1");
  EXPECT_EQ(get(port, "/login?token=" + kToken).status, 429);
  EXPECT_EQ(live_upgrade_status(port, "127.0.0.1", "", "Bearer " + kToken), 429);
  clock.offset_ms += 1000;
  EXPECT_EQ(get(port, "/api/scans", bearer("guess-5")).status, 401);
  const Reply longer = get(port, "/api/scans", bearer(kToken));
  EXPECT_EQ(longer.status, 429);
  EXPECT_EQ(longer.header("Retry-After"), "2") << "the wait doubles";
  clock.offset_ms += 2000;
  EXPECT_EQ(get(port, "/api/scans", bearer(kToken)).status, 200);
  // The right token cleared the count: one wrong one is no wait.
  EXPECT_EQ(get(port, "/api/scans", bearer("guess-6")).status, 401);
  EXPECT_EQ(get(port, "/api/scans", bearer(kToken)).status, 200);
  // A page opened before logging in (no token at all) is no guess.
  for (int i = 0; i < 10; ++i) EXPECT_EQ(get(port, "/").status, 401);
  EXPECT_EQ(get(port, "/login?token=" + kToken).status, 303);
}

TEST(SecToken, AWeakTokenIsRefused) {
  ScratchDir dir;
  for (const std::string weak : {" ", "a", "fifteen-chars-x", "sixteen chars-xx"}) {
    PALP_EXPECT_THROWS_MESSAGE(Server server(options_for(dir, weak)), std::invalid_argument, "--token")
        << weak;
  }
  Server strong(options_for(dir, "sixteen-chars-xx"));
  EXPECT_EQ(get(strong.port(), "/api/scans", with_authorization("Bearer sixteen-chars-xx")).status, 200);
}

// A symlink in the folder (to a file outside standing in for /etc/shadow, or to one inside),
// and a second name of an outside file, are neither listed nor served.
TEST(SecConfigFolder, ServesOnlyRegularFilesThatLieInTheFolder) {
  ScratchDir dir;
  const std::filesystem::path folder = dir.file("configs");
  std::filesystem::create_directories(folder);
  const std::string text = read_fixture("test_one_ball.toml");
  std::ofstream(folder / "real.toml") << text;
  const std::filesystem::path shadow = dir.file("shadow");
  std::ofstream(shadow) << "root:$6$secret-hash:19000:0:99999:7:::\n";
  std::filesystem::create_symlink(shadow, folder / "shadow.toml");
  std::filesystem::create_symlink(folder / "real.toml", folder / "alias.toml");
  std::filesystem::create_directory_symlink(dir.path(), folder / "up.toml");
  std::filesystem::create_hard_link(shadow, folder / "hard.toml");

  ConfigFolder configs(folder);
  EXPECT_EQ(configs.list(), (std::vector<std::string>{"real.toml"}));
  for (const std::string name : {"shadow.toml", "alias.toml", "up.toml", "hard.toml"})
    EXPECT_EQ(configs.read(name), std::nullopt) << name;

  ServerOptions o = options_for(dir);
  o.configs_dir = folder.string();
  Server server(o);
  const auto port = server.port();
  EXPECT_EQ(json::parse(get(port, "/api/configs").body)["configs"], (json{"real.toml"}));
  for (const std::string name : {"shadow.toml", "alias.toml", "up.toml", "hard.toml"}) {
    const Reply r = get(port, "/api/configs/" + name);
    EXPECT_EQ(r.status, 404) << name;
    EXPECT_THAT(r.body, ::testing::Not(HasSubstr("secret-hash"))) << name;
  }
  EXPECT_EQ(json::parse(get(port, "/api/configs/real.toml").body)["text"], text);
}

}  // namespace
}  // namespace palp::console
