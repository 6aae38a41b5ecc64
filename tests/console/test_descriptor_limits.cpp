// `palpate serve` in a child process with a small descriptor limit, flooded with connections:
// over its connection cap it turns connections away at once and the running scan keeps the
// descriptors it needs; with the cap above the limit, the listener backs off instead of
// spinning while descriptors are out; and either way it answers again once they are free.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "fixtures.hpp"
#include "http_client.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "scratch_dir.hpp"
#include "serve_child.hpp"
#include "wait_until.hpp"

namespace palp::console {
namespace {

using nlohmann::json;
using palp::testing::ScratchDir;
using ::testing::HasSubstr;
using testing::ServeChild;

// A connected loopback socket that has sent nothing (closed when the vector goes).
class RawConnections {
 public:
  ~RawConnections() { close_all(); }
  int open(std::uint16_t port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return -1;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd);
      return -1;
    }
    fds_.push_back(fd);
    return fd;
  }
  void close_all() {
    for (const int fd : fds_) ::close(fd);
    fds_.clear();
  }
  std::size_t size() const { return fds_.size(); }

 private:
  std::vector<int> fds_;
};

// What the server sent on `fd` within `timeout` (empty: it closed at once), or nullopt when it
// sent nothing in that time (a deadline for what is awaited; 0: whether it has sent anything).
std::optional<std::string> read_within(int fd, std::chrono::milliseconds timeout) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
  char chunk[512];
  const ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
  return n <= 0 ? std::string() : std::string(chunk, static_cast<std::size_t>(n));
}

// The status of GET /api/scans on a fresh connection, or 0 when none came (within a deadline).
int scans_status(std::uint16_t port) {
  RawConnections c;
  const int fd = c.open(port);
  if (fd < 0) return 0;
  const std::string request = "GET /api/scans HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(request.size()))
    return 0;
  const auto reply = read_within(fd, std::chrono::seconds(60));
  if (!reply || reply->size() < 12 || reply->rfind("HTTP/1.1 ", 0) != 0) return 0;
  return std::stoi(reply->substr(9, 3));
}

// Asks until the console answers 200 (it may turn the first askers away while it catches up).
bool answers_again(std::uint16_t port) {
  return ::palp::testing::wait_until([&] { return scans_status(port) == 200; });
}

using ::palp::testing::read_fixture;

TEST(SecDescriptors, ConnectionsOverTheCapAreTurnedAwayAndTheScanKeepsItsDescriptors) {
  ScratchDir dir;
  const std::string db_path = dir.file("console.db");
  // 128 descriptors: the default cap is 64 connections, the rest kept for the scan.
  ServeChild serve(db_path, {}, 128);
  ASSERT_NE(serve.port(), 0) << "palpate serve printed no URL";
  const auto port = serve.port();
  const auto started = testing::post(port, "/api/scans", read_fixture("test_one_ball.toml"));
  ASSERT_EQ(started.status, 201) << started.body;
  const std::int64_t id = json::parse(started.body)["id"];

  RawConnections flood;
  for (int i = 0; i < 300; ++i) ASSERT_GE(flood.open(port), 0) << "connection " << i;
  // The last is over the cap: told so and closed at once, not left waiting.
  RawConnections one_more;
  const int late = one_more.open(port);
  ASSERT_GE(late, 0);
  const auto turned_away = read_within(late, std::chrono::seconds(60));
  ASSERT_TRUE(turned_away.has_value()) << "an over-cap connection was left waiting";
  EXPECT_THAT(*turned_away, HasSubstr("503"));

  // The scan completes with its map while the connections are held (watched in the database,
  // since the console has no connection to spare).
  std::optional<storage::ScanRecord> scan;
  std::size_t maps = 0;
  ::palp::testing::wait_until(
      [&] {
        storage::Database db = storage::Database::open(db_path, {storage::OpenOptions::Mode::kRead});
        storage::Repository repo(db);
        scan = repo.get_scan(id);
        maps = repo.list_maps(id).size();
        // Its stiffness map and its curves' modulus map, stored one after the other.
        return scan && scan->status != storage::ScanStatus::kRunning && maps >= 2;
      },
      std::chrono::seconds(120), std::chrono::milliseconds(100));
  ASSERT_TRUE(scan.has_value());
  EXPECT_EQ(scan->status, storage::ScanStatus::kComplete);
  EXPECT_EQ(maps, 2u);
  {
    storage::Database db = storage::Database::open(db_path, {storage::OpenOptions::Mode::kRead});
    for (const auto& e : storage::Repository(db).list_events(id))
      EXPECT_THAT(e.message, ::testing::Not(HasSubstr("Too many open files"))) << e.kind;
  }

  flood.close_all();
  EXPECT_TRUE(answers_again(port));
}

TEST(SecDescriptors, OutOfDescriptorsTheListenerBacksOffAndAnswersAgainOnceTheyAreFree) {
  ScratchDir dir;
  // A cap above the limit, so that accepting runs the process out of descriptors.
  ServeChild serve(dir.file("console.db"), {"--max-connections", "1000"}, 64);
  ASSERT_NE(serve.port(), 0) << "palpate serve printed no URL";
  const auto port = serve.port();
  ASSERT_EQ(scans_status(port), 200);

  RawConnections flood;
  for (int i = 0; i < 150; ++i) ASSERT_GE(flood.open(port), 0) << "connection " << i;
  RawConnections waiting;
  const int last = waiting.open(port);
  ASSERT_GE(last, 0);
  // The last connection asks now, while the descriptors are out: it waits in the backlog, not
  // served and not turned away (nothing on it yet).
  const std::string request = "GET /api/scans HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  ASSERT_EQ(::send(last, request.data(), request.size(), MSG_NOSIGNAL), static_cast<ssize_t>(request.size()));
  EXPECT_FALSE(read_within(last, std::chrono::milliseconds(0)).has_value()) << "served without a descriptor";

  // Once the descriptors are free the listener, backing off on a timer, tries again by itself
  // (no new connection arrives to wake it) and serves the waiting one. (That it waits without
  // spinning a core is a figure, not a test: BM_ConsoleOutOfDescriptorsCpu.)
  flood.close_all();
  const auto answer = read_within(last, std::chrono::seconds(60));
  ASSERT_TRUE(answer.has_value()) << "the waiting connection was never served";
  EXPECT_THAT(*answer, ::testing::StartsWith("HTTP/1.1 200")) << *answer;
  waiting.close_all();
  EXPECT_TRUE(answers_again(port));
}

}  // namespace
}  // namespace palp::console
