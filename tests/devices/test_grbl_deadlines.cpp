// Timeouts of the GRBL driver over real sockets on 127.0.0.1 are deadlines: a peer that
// floods lines cannot stretch the banner wait, and a TCP connect that never completes
// is a connect timeout rather than a missing banner.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include <boost/asio.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "palp/devices/grbl/grbl_stage.hpp"
#include "palp/devices/tcp_transport.hpp"

namespace palp::devices::grbl {
namespace {

using namespace std::chrono_literals;
namespace asio = boost::asio;
using asio::ip::tcp;
using Wall = std::chrono::steady_clock;

// Accepts one client and writes noise lines at it until it goes (at most 10 s).
class FloodServer {
 public:
  FloodServer() : acceptor_(io_, tcp::endpoint(asio::ip::address_v4::loopback(), 0)) {
    thread_ = std::thread([this] {
      boost::system::error_code ec;
      tcp::socket s(io_);
      acceptor_.accept(s, ec);
      if (ec) return;
      const auto end = Wall::now() + 10s;
      const std::string lines = "noise noise noise noise\r\nmore noise\r\n";
      while (!stop_ && Wall::now() < end) {
        asio::write(s, asio::buffer(lines), ec);
        if (ec) return;
        std::this_thread::sleep_for(1ms);
      }
    });
  }
  ~FloodServer() {
    stop_ = true;
    boost::system::error_code ec;
    acceptor_.close(ec);
    thread_.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

 private:
  asio::io_context io_;
  tcp::acceptor acceptor_;
  std::atomic<bool> stop_{false};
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
    const auto t0 = Wall::now();
    auto s = grbl.connect();
    const auto took = Wall::now() - t0;
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, DeviceErrorKind::kTimeout);
    EXPECT_NE(s.error().message.find("banner"), std::string::npos) << s.error().message;
    // Without a reset: the '?' wait (twice at most) and then the banner wait.
    const auto bound = reset ? o.reset_timeout : 2 * o.status_timeout + o.reset_timeout;
    EXPECT_LT(took, bound + 400ms) << std::chrono::duration<double>(took).count() << " s";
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
  std::this_thread::sleep_for(50ms);
  const std::string uri = "tcp://127.0.0.1:" + std::to_string(ep.port());
  const auto t0 = Wall::now();
  auto stage = open_grbl_stage(uri);
  const auto took = Wall::now() - t0;
  ASSERT_FALSE(stage);
  const auto& e = stage.error();
  if (e.kind != DeviceErrorKind::kTimeout)
    GTEST_SKIP() << "this kernel completed the connect: " << e.describe();
  EXPECT_NE(e.message.find("connect timed out"), std::string::npos) << e.describe();
  EXPECT_EQ(e.message.find("banner"), std::string::npos) << e.describe();
  EXPECT_LT(took, TransportOptions{}.connect_timeout + 1s);
}

}  // namespace
}  // namespace palp::devices::grbl
