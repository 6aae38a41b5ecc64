// The console API's route table (route_table.hpp): patterns with {id} and {rest...}, routes
// tried in order, 405 only for a method no route has and 404 for a path no route of the method
// matches; and, on a real server, the API answering as it always has.

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "http_client.hpp"
#include "palp/console/route_table.hpp"
#include "palp/console/server.hpp"
#include "scratch_dir.hpp"

namespace palp::console {
namespace {

using nlohmann::json;

TEST(SplitPath, DropsEmptySegments) {
  EXPECT_EQ(split_path("/api//rig/"), (std::vector<std::string>{"api", "rig"}));
  EXPECT_EQ(split_path("/"), std::vector<std::string>{});
  EXPECT_EQ(split_path(""), std::vector<std::string>{});
  EXPECT_EQ(split_path("/api/scans/../x"), (std::vector<std::string>{"api", "scans", "..", "x"}));
}

TEST(PathPattern, LiteralsMatchThemselvesAndParametersOneSegment) {
  const PathPattern p("/api/scans/{id}/map.png");
  const auto m = p.match(split_path("/api/scans/12/map.png"));
  ASSERT_TRUE(m);
  EXPECT_EQ((*m)["id"], "12");
  EXPECT_TRUE(m->rest.empty());
  EXPECT_THROW((void)(*m)["name"], std::out_of_range);
  EXPECT_FALSE(p.match(split_path("/api/scans/12/std.png")));
  EXPECT_FALSE(p.match(split_path("/api/scans/12")));
  EXPECT_FALSE(p.match(split_path("/api/scans/12/map.png/x")));
  EXPECT_FALSE(p.match(split_path("/API/scans/12/map.png")));  // case matters
  // The segment as sent, not decoded: the handler decides.
  EXPECT_EQ((*PathPattern("/api/configs/{name}").match(split_path("/api/configs/a%2Fb")))["name"], "a%2Fb");
}

TEST(PathPattern, ARestParameterTakesNoneOrMoreSegments) {
  const PathPattern p("/api/{rest...}");
  EXPECT_TRUE(p.match(split_path("/api")));
  EXPECT_TRUE(p.match(split_path("/api/")));
  const auto m = p.match(split_path("/api/a/b"));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->rest, (std::vector<std::string>{"a", "b"}));
  EXPECT_FALSE(p.match(split_path("/apix")));
  EXPECT_FALSE(p.match(split_path("/")));
  EXPECT_TRUE(PathPattern("/{path...}").match(split_path("/")));
  // A named segment before the rest still needs its segment.
  EXPECT_FALSE(PathPattern("/api/{section}/{rest...}").match(split_path("/api")));
  EXPECT_TRUE(PathPattern("/api/{section}/{rest...}").match(split_path("/api/rig")));
}

TEST(PathPattern, MalformedPatternsAreRefused) {
  for (const char* bad :
       {"/api/{}", "/api/{id", "/api/x{id}", "/api/{rest...}/x", "/api/{...}", "/api/{a/b}"}) {
    EXPECT_THROW(PathPattern{bad}, std::invalid_argument) << bad;
  }
}

RouteTable<std::string> console_like_table() {
  RouteTable<std::string> t;
  t.add("GET", "/api/rig", "rig")
      .add("GET", "/api/scans/{id}", "scan")
      .add("GET", "/api/scans/{id}/map.png", "map")
      .add("GET", "/api/scans/{id}/{rest...}", "scan-other")
      .add("GET", "/api/{rest...}", "api-other")
      .add("GET", "/{path...}", "page")
      .add("POST", "/api/plan", "plan")
      .add("POST", "/api/scans/{id}/pause", "pause")
      .add("POST", "/api/{section}/{rest...}", "post-other");
  return t;
}

std::string served(const RouteTable<std::string>& t, const char* method, const char* path) {
  const auto m = t.match(method, path);
  switch (m.outcome) {
    case RouteOutcome::kMatched: return *m.handler;
    case RouteOutcome::kNoPath: return "404";
    case RouteOutcome::kNoMethod: return "405";
  }
  return "?";
}

TEST(RouteTable, TheFirstMatchingRouteServes) {
  const auto t = console_like_table();
  EXPECT_EQ(t.size(), 9u);
  EXPECT_EQ(served(t, "GET", "/api/rig"), "rig");
  EXPECT_EQ(served(t, "GET", "/api//rig/"), "rig");
  EXPECT_EQ(served(t, "GET", "/api/rig/x"), "api-other");
  EXPECT_EQ(served(t, "GET", "/api/scans/7"), "scan");
  EXPECT_EQ(served(t, "GET", "/api/scans/7/map.png"), "map");
  EXPECT_EQ(served(t, "GET", "/api/scans/7/a/b"), "scan-other");
  EXPECT_EQ(served(t, "GET", "/api"), "api-other");
  EXPECT_EQ(served(t, "GET", "/"), "page");
  EXPECT_EQ(served(t, "GET", "/console.js"), "page");
  EXPECT_EQ(served(t, "POST", "/api/scans/7/pause"), "pause");
  EXPECT_EQ(served(t, "POST", "/api/rig"), "post-other");
  const auto m = t.match("GET", "/api/scans/7/map.png");
  EXPECT_EQ(m.params["id"], "7");
}

// As the console has always answered: 405 only for a method it has no route for at all; a GET
// on a POST-only path, or a POST no route takes, is 404.
TEST(RouteTable, AMethodWithNoRouteIs405AndAnUnmatchedPathOfAKnownMethod404) {
  const auto t = console_like_table();
  EXPECT_EQ(served(t, "DELETE", "/api/scans/7"), "405");
  EXPECT_EQ(served(t, "PUT", "/api/plan"), "405");
  EXPECT_EQ(served(t, "HEAD", "/"), "405");
  EXPECT_EQ(served(t, "get", "/api/rig"), "405");  // methods are case-sensitive
  EXPECT_EQ(served(t, "POST", "/api"), "404");
  EXPECT_EQ(served(t, "POST", "/nothing/x"), "404");
  EXPECT_EQ(served(t, "GET", "/api/plan"), "api-other");  // the console's table answers it 404
  EXPECT_EQ(served(RouteTable<std::string>{}, "GET", "/"), "405");
}

// On a real server: the statuses and answers the routes give, from 404 to 405 to 409.
TEST(ConsoleRoutes, TheApiAnswersUnknownPathsAndMethodsAsBefore) {
  using namespace palp::console::testing;
  palp::testing::ScratchDir dir;
  ServerOptions o;
  o.db_path = dir.file("console.db");
  o.listen = {"127.0.0.1", 0};
  o.software_version = "test";
  Server server(o);
  const auto port = server.port();
  const auto error_of = [](const Reply& r) { return json::parse(r.body).value("error", std::string()); };

  for (const auto verb : {http::verb::delete_, http::verb::put, http::verb::patch}) {
    const Reply r = request(port, verb, "/api/scans");
    EXPECT_EQ(r.status, 405) << r.body;
    EXPECT_EQ(error_of(r), "method " + std::string(http::to_string(verb)) + " is not allowed");
  }
  EXPECT_EQ(error_of(get(port, "/api/plan")), "no such API path");
  EXPECT_EQ(get(port, "/api/plan").status, 404);
  EXPECT_EQ(error_of(get(port, "/api/scans/abc/x")), "no scan 'abc'");
  EXPECT_EQ(error_of(get(port, "/api/scans/5/x")), "no scan '5'");  // the database has no file yet
  EXPECT_EQ(error_of(get(port, "/nothing.html")), "no such page");
  EXPECT_EQ(get(port, "/api//rig/").status, 200);

  // A POST under /api/SECTION claims the control first, whatever its path.
  EXPECT_EQ(post(port, "/api/control", "", as_client("A")).status, 200);
  EXPECT_EQ(post(port, "/api/nothing", "", as_client("B")).status, 409);
  const Reply unknown = post(port, "/api/nothing", "", as_client("A"));
  EXPECT_EQ(unknown.status, 404);
  EXPECT_EQ(error_of(unknown), "no such API path");
  EXPECT_EQ(error_of(post(port, "/api/scans/abc/pause", "", as_client("A"))), "no scan 'abc'");
  EXPECT_EQ(error_of(post(port, "/api/scans/1/bogus", "", as_client("A"))), "no such API path");
  // Outside /api/SECTION nothing is claimed: 404 even for another client.
  EXPECT_EQ(post(port, "/nothing", "", as_client("B")).status, 404);
  EXPECT_EQ(post(port, "/api", "", as_client("B")).status, 404);
  EXPECT_EQ(post(port, "/api/rig/estop", "", as_client("B")).status, 200);  // anyone's
}

}  // namespace
}  // namespace palp::console
