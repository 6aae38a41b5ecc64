// Timeouts of the GRBL driver over real sockets on 127.0.0.1 are deadlines: a peer that
// floods lines cannot stretch the banner wait, and a TCP connect that never completes
// is a connect timeout rather than a missing banner.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include <boost/asio.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/tcp_transport.hpp"
#include "wait_until.hpp"

namespace palp::devices::grbl {
namespace {

using namespace std::chrono_literals;
namespace asio = boost::asio;
using asio::ip::tcp;
using Wall = std::chrono::steady_clock;
using ::testing::HasSubstr;

// Accepts one client and writes noise lines at it, a burst every millisecond (the peer's
// pace), until it goes or for at most a minute; then says the flood is over.
class FloodServer {
 public:
  FloodServer() : acceptor_(io_, tcp::endpoint(asio::ip::address_v4::loopback(), 0)) {
    thread_ = std::thread([this] {
      boost::system::error_code ec;
      tcp::socket s(io_);
      acceptor_.accept(s, ec);
      if (!ec) {
        const auto end = Wall::now() + 60s;
        const std::string lines = "noise noise noise noise\r\nmore noise\r\n";
        while (!stop_ && Wall::now() < end) {
          asio::write(s, asio::buffer(lines), ec);
          if (ec) break;
          std::this_thread::sleep_for(1ms);
        }
      }
      over_ = true;
    });
  }
  ~FloodServer() {
    stop_ = true;
    boost::system::error_code ec;
    acceptor_.close(ec);
    thread_.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  // The flood has ended (the minute is up, or the client went).
  bool over() const { return over_; }

 private:
  asio::io_context io_;
  tcp::acceptor acceptor_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> over_{false};
  std::thread thread_;
};

TEST(GrblDeadlines, FloodingPeerCannotStretchTheConnectWaits) {
  for (const bool reset : {true, false}) {
    FloodServer server;
    TransportOptions t;
    t.device = "stage";
    auto transport = TcpTransport::connect("127.0.0.1", server.port(), t);
    ASSERT_TRUE(transport) << transport.error().describe();
    GrblControllerOptions o;
    o.reset_on_connect = reset;
    o.status_timeout = 400ms;
    o.reset_timeout = 800ms;
    GrblController grbl(std::move(*transport), nullptr, o);
    auto s = grbl.connect();
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, DeviceErrorKind::kTimeout);
    EXPECT_THAT(s.error().message, HasSubstr("banner"));
    // It gave up at its deadline (with a reset the banner wait; without, the '?' wait twice at
    // most and then the banner wait) while the flood went on: the lines did not stretch it,
    // or it would have waited out the flood's minute.
    EXPECT_FALSE(server.over()) << "the connect waited out the whole flood (reset " << reset << ")";
  }
}

// A listener whose accept queue is full drops further SYNs: the connect stays pending.
TEST(GrblDeadlines, ConnectThatNeverCompletesIsAConnectTimeout) {
  asio::io_context io;
  tcp::acceptor acceptor(io);
  acceptor.open(tcp::v4());
  acceptor.bind(tcp::endpoint(asio::ip::address_v4::loopback(), 0));
  acceptor.listen(0);
  const auto ep = acceptor.local_endpoint();
  // Fill the queue with connects that are never accepted.
  std::vector<int> fillers;
  for (int i = 0; i < 8; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(ep.port());
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    (void)::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a);  // EINPROGRESS or done
    fillers.push_back(fd);
  }
  struct Closer {
    std::vector<int>& fds;
    ~Closer() {
      for (int fd : fds) ::close(fd);
    }
  } closer{fillers};
  // The queue is full once the kernel has completed a filler's handshake into it (a kernel that
  // completes none leaves the connect below to show what it does: it is then skipped or fails
  // on its message).
  const auto one_connected = [&] {
    for (const int fd : fillers) {
      pollfd p{fd, POLLOUT, 0};
      int error = 0;
      socklen_t len = sizeof error;
      if (::poll(&p, 1, 0) == 1 && (p.revents & POLLOUT) != 0 &&
          ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &len) == 0 && error == 0)
        return true;
    }
    return false;
  };
  ::palp::testing::wait_until(one_connected);
  const std::string uri = "tcp://127.0.0.1:" + std::to_string(ep.port());
  auto stage = open_grbl_stage(uri);
  ASSERT_FALSE(stage);
  const auto& e = stage.error();
  if (e.kind != DeviceErrorKind::kTimeout)
    GTEST_SKIP() << "this kernel completed the connect: " << e.describe();
  EXPECT_THAT(e.message, HasSubstr("connect timed out")) << e.describe();
  EXPECT_THAT(e.message, ::testing::Not(HasSubstr("banner"))) << e.describe();
}

}  // namespace
}  // namespace palp::devices::grbl
