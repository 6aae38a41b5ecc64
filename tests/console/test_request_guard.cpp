// The checks on a request's head (request_guard.hpp): Host, Origin, the X-Palpate-Client header
// and the body's content type, apart from the network.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "expect_throws_message.hpp"
#include "palp/console/request_guard.hpp"

namespace palp::console {
namespace {

using ::testing::HasSubstr;

RequestGuard loopback_guard(const std::vector<std::string>& allowed = {}) {
  return RequestGuard(served_host_names("127.0.0.1", allowed), 8080);
}

RequestHead get_with_host(std::string_view host) {
  RequestHead h;
  h.method = "GET";
  h.host = host;
  return h;
}

RequestHead control_request() {
  RequestHead h;
  h.method = "POST";
  h.host = "127.0.0.1:8080";
  h.client = "page-1";
  return h;
}

TEST(RequestGuard, ALoopbackConsoleAnswersItsLoopbackNamesWithOrWithoutThePort) {
  const RequestGuard guard = loopback_guard();
  for (const std::string_view host : {"127.0.0.1", "127.0.0.1:8080", "localhost", "LocalHost:8080", "[::1]",
                                      "[::1]:8080", "[0:0:0:0:0:0:0:1]:8080"}) {
    EXPECT_EQ(guard.check(get_with_host(host)), std::nullopt) << host;
  }
}

TEST(RequestGuard, AForeignHostIsRefusedWithItsName) {
  const RequestGuard guard = loopback_guard();
  for (const std::string_view host :
       {"evil.example", "evil.example:8080", "127.0.0.2", "localhost.", "localhost.evil.example", "::1",
        "127.0.0.1:99999", "127.0.0.1:x", "[::1", "", "a b"}) {
    const auto refused = guard.check(get_with_host(host));
    ASSERT_TRUE(refused.has_value()) << host;
    EXPECT_EQ(refused->status, 403);
    EXPECT_THAT(refused->message, HasSubstr(std::string(host)));
  }
  RequestHead no_host;
  no_host.method = "GET";
  const auto refused = guard.check(no_host);
  ASSERT_TRUE(refused.has_value());
  EXPECT_THAT(refused->message, HasSubstr("no Host"));
}

TEST(RequestGuard, AllowedHostsAreAddedAndCheckedAsNames) {
  const RequestGuard guard = loopback_guard({"LabPC", "scope.lab.example"});
  EXPECT_EQ(guard.check(get_with_host("labpc:8080")), std::nullopt);
  EXPECT_EQ(guard.check(get_with_host("scope.lab.example")), std::nullopt);
  EXPECT_TRUE(guard.check(get_with_host("other.lab.example")).has_value());
  for (const std::string bad : {"", "a b", "host:8080", "http://host", "-host", "ho/st"}) {
    PALP_EXPECT_THROWS_MESSAGE(served_host_names("127.0.0.1", {bad}), std::invalid_argument, "--allow-host");
  }
}

TEST(RequestGuard, AConsoleOnAnotherAddressAnswersThatAddressOnly) {
  const RequestGuard guard(served_host_names("192.168.7.20", {}), 8080);
  EXPECT_EQ(guard.check(get_with_host("192.168.7.20:8080")), std::nullopt);
  EXPECT_TRUE(guard.check(get_with_host("localhost:8080")).has_value());
  EXPECT_TRUE(guard.check(get_with_host("127.0.0.1:8080")).has_value());
  // A wildcard bind answers the loopback names and the interfaces' addresses.
  const auto wildcard = served_host_names("0.0.0.0", {});
  EXPECT_THAT(wildcard, ::testing::IsSupersetOf({"127.0.0.1", "localhost", "::1"}));
}

TEST(RequestGuard, AForeignOriginMayNotControlNorOpenTheLiveSocket) {
  const RequestGuard guard = loopback_guard();
  for (const std::string_view origin :
       {"http://127.0.0.1:8080", "http://localhost:8080", "http://[::1]:8080"}) {
    RequestHead h = control_request();
    h.origin = origin;
    EXPECT_EQ(guard.check(h), std::nullopt) << origin;
  }
  for (const std::string_view origin :
       {"http://127.0.0.1:9090", "http://127.0.0.1", "http://evil.example:8080", "https://127.0.0.1:8080",
        "null", "http://127.0.0.1:8080/path", "file://", ""}) {
    RequestHead h = control_request();
    h.origin = origin;
    const auto refused = guard.check(h);
    ASSERT_TRUE(refused.has_value()) << origin;
    EXPECT_EQ(refused->status, 403);
    EXPECT_THAT(refused->message, HasSubstr("Origin"));
    RequestHead upgrade = get_with_host("127.0.0.1:8080");
    upgrade.websocket_upgrade = true;
    upgrade.origin = origin;
    EXPECT_TRUE(guard.check(upgrade).has_value()) << origin;
  }
  // A page of another site may link to the console, and read nothing (no CORS): a GET passes.
  RequestHead read = get_with_host("127.0.0.1:8080");
  read.origin = "http://evil.example";
  EXPECT_EQ(guard.check(read), std::nullopt);
  // Without an Origin (curl, a script) the other checks decide.
  EXPECT_EQ(guard.check(control_request()), std::nullopt);
}

TEST(RequestGuard, AControlRequestNeedsTheClientHeader) {
  const RequestGuard guard = loopback_guard();
  for (const std::string_view method : {"POST", "PUT", "DELETE", "PATCH", "OPTIONS"}) {
    RequestHead h = control_request();
    h.method = method;
    h.client.reset();
    const auto refused = guard.check(h);
    ASSERT_TRUE(refused.has_value()) << method;
    EXPECT_EQ(refused->status, 403);
    EXPECT_THAT(refused->message, HasSubstr("X-Palpate-Client"));
    h.client = "";
    EXPECT_TRUE(guard.check(h).has_value()) << method;
  }
  EXPECT_EQ(guard.check(get_with_host("127.0.0.1")), std::nullopt);  // reading needs none
}

TEST(RequestGuard, ABodyIsTomlOrJson) {
  const RequestGuard guard = loopback_guard();
  for (const std::string_view type :
       {"application/toml", "application/json", "application/json; charset=utf-8", "Application/TOML"}) {
    RequestHead h = control_request();
    h.has_body = true;
    h.content_type = type;
    EXPECT_EQ(guard.check(h), std::nullopt) << type;
  }
  for (const std::string_view type :
       {"text/plain", "text/plain;charset=UTF-8", "application/x-www-form-urlencoded",
        "multipart/form-data; boundary=x", "application/jsonx", ""}) {
    RequestHead h = control_request();
    h.has_body = true;
    h.content_type = type;
    const auto refused = guard.check(h);
    ASSERT_TRUE(refused.has_value()) << type;
    EXPECT_EQ(refused->status, 415);
    EXPECT_THAT(refused->message, HasSubstr(std::string(type)));
  }
  RequestHead untyped = control_request();
  untyped.has_body = true;
  const auto refused = guard.check(untyped);
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->status, 415);
  EXPECT_THAT(refused->message, HasSubstr("got none"));
  // No body, no type needed (the page's pause, stop, home).
  EXPECT_EQ(guard.check(control_request()), std::nullopt);
}

}  // namespace
}  // namespace palp::console
