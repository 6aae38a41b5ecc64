// TcpTransport against a tiny scripted Asio server on 127.0.0.1 (OS-chosen port). The
// server runs at most 20 s and stops in its destructor.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <thread>

#include <boost/asio.hpp>

#include "palp/devices/tcp_transport.hpp"
#include "palp/devices/transport_factory.hpp"
#include "wait_until.hpp"

namespace palp::devices {
namespace {

using namespace std::chrono_literals;
namespace asio = boost::asio;
using asio::ip::tcp;
using ::testing::HasSubstr;

struct ServerReply {
  std::vector<std::string> chunks;  // written one by one, with a short pause between
  bool close_after = false;
};

class ScriptedServer {
 public:
  using Handler = std::function<ServerReply(const std::string& line)>;

  ScriptedServer(std::string greeting, Handler handler)
      : greeting_(std::move(greeting)),
        handler_(std::move(handler)),
        acceptor_(io_, tcp::endpoint(asio::ip::address_v4::loopback(), 0)) {
    accept();
    thread_ = std::thread([this] { io_.run_for(300s); });
  }
  ~ScriptedServer() {
    io_.stop();
    thread_.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  int connections() const { return connections_; }
  // Chunks written so far, over every reply.
  int chunks_sent() const { return chunks_sent_; }

 private:
  struct Session : std::enable_shared_from_this<Session> {
    Session(tcp::socket s, ScriptedServer& srv) : socket(std::move(s)), server(srv) {}
    void start() {
      send({{server.greeting_}, false});
      read();
    }
    void read() {
      auto self = shared_from_this();
      asio::async_read_until(socket, buffer, '\n',
                             [self](const boost::system::error_code& ec, std::size_t n) {
                               if (ec) return;
                               std::string line(asio::buffers_begin(self->buffer.data()),
                                                asio::buffers_begin(self->buffer.data()) + n - 1);
                               self->buffer.consume(n);
                               ServerReply reply = self->server.handler_(line);
                               if (!self->send(reply)) return;
                               self->read();
                             });
    }
    bool send(const ServerReply& reply) {
      boost::system::error_code ec;
      for (const auto& c : reply.chunks) {
        if (c.empty()) continue;
        asio::write(socket, asio::buffer(c), ec);
        if (ec) return false;
        ++server.chunks_sent_;
        std::this_thread::sleep_for(2ms);  // the peer's pace: the chunks arrive as separate reads
      }
      if (reply.close_after) {
        socket.shutdown(tcp::socket::shutdown_both, ec);
        socket.close(ec);
        return false;
      }
      return true;
    }
    tcp::socket socket;
    asio::streambuf buffer;
    ScriptedServer& server;
  };

  void accept() {
    acceptor_.async_accept([this](const boost::system::error_code& ec, tcp::socket s) {
      if (ec) return;
      ++connections_;
      std::make_shared<Session>(std::move(s), *this)->start();
      accept();
    });
  }

  std::string greeting_;
  Handler handler_;
  asio::io_context io_;
  tcp::acceptor acceptor_;
  std::thread thread_;
  std::atomic<int> connections_{0};
  std::atomic<int> chunks_sent_{0};
};

constexpr int kTrickleBytes = 30000;
// The deadline of a read that an answer is on its way to (only a lost answer reaches it).
constexpr auto kAnswer = 60s;

ServerReply script(const std::string& line) {
  if (line == "split") return {{"wor", "ld\r", "\nsecond\n"}};
  if (line == "silent") return {};
  if (line == "burst") {
    std::string all;
    for (int i = 0; i < 1000; ++i) all += "line" + std::to_string(i) + "\r\n";
    return {{all}};
  }
  if (line == "garbage")
    return {{std::string("\x00\xff\x7f", 3) + std::string(1000, 'g') + "\r\n", "o\x01k\r\n"}};
  // One byte every 2 ms and no line end, for a minute (until the client goes).
  if (line == "trickle") return {std::vector<std::string>(kTrickleBytes, "x")};
  if (line == "bye") return {{"bye\n"}, true};
  return {{"echo:" + line + "\n"}};
}

std::unique_ptr<TcpTransport> connect_to(const ScriptedServer& s) {
  TransportOptions o;
  o.device = "test";
  auto t = TcpTransport::connect("127.0.0.1", s.port(), o);
  EXPECT_TRUE(t) << (t ? "" : t.error().describe());
  return t ? std::move(*t) : nullptr;
}

TEST(TcpTransport, ReassemblesSplitLinesAndStripsCr) {
  ScriptedServer server("hi\r\n", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  EXPECT_EQ(*t->read_line(kAnswer), "hi");
  ASSERT_TRUE(t->write_line("split"));
  EXPECT_EQ(*t->read_line(kAnswer), "world");
  EXPECT_EQ(*t->read_line(kAnswer), "second");
  EXPECT_EQ(t->address(), "tcp://127.0.0.1:" + std::to_string(server.port()));
}

TEST(TcpTransport, ReadPastDeadlineIsTypedTimeout) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_line("silent"));
  const auto start = std::chrono::steady_clock::now();
  auto r = t->read_line(50ms);
  const auto took = std::chrono::steady_clock::now() - start;
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kTimeout);
  EXPECT_EQ(r.error().device, "test");
  EXPECT_GE(took, 45ms);
  // The link still works after a timeout.
  ASSERT_TRUE(t->write_line("again"));
  EXPECT_EQ(*t->read_line(kAnswer), "echo:again");
}

TEST(TcpTransport, TrickledBytesDoNotExtendTheDeadline) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_line("trickle"));
  // The first byte is in before the read starts, so that the read sees the trickle.
  ASSERT_TRUE(::palp::testing::wait_until([&] { return server.chunks_sent() > 0; })) << "no trickle";
  const auto start = std::chrono::steady_clock::now();
  auto r = t->read_line(50ms);
  const auto took = std::chrono::steady_clock::now() - start;
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kTimeout);
  EXPECT_GE(took, 45ms);
  // It timed out while the bytes were still coming: they did not stretch the deadline.
  EXPECT_LT(server.chunks_sent(), kTrickleBytes) << "the read waited out the whole trickle";
}

TEST(TcpTransport, RealTimeByteHasNoNewline) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_byte('?'));
  ASSERT_TRUE(t->write_line("x"));
  EXPECT_EQ(*t->read_line(kAnswer), "echo:?x");
}

TEST(TcpTransport, BurstOfLines) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_line("burst"));
  for (int i = 0; i < 1000; ++i) {
    auto r = t->read_line(kAnswer);
    ASSERT_TRUE(r) << i;
    ASSERT_EQ(*r, "line" + std::to_string(i));
  }
}

TEST(TcpTransport, GarbageAndOverlongLinesAreDropped) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_line("garbage"));
  EXPECT_EQ(*t->read_line(kAnswer), "ok");
}

TEST(TcpTransport, PeerCloseThenReconnect) {
  ScriptedServer server("hello\n", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  EXPECT_EQ(*t->read_line(kAnswer), "hello");
  ASSERT_TRUE(t->write_line("bye"));
  EXPECT_EQ(*t->read_line(kAnswer), "bye");  // delivered before the close is reported
  auto r = t->read_line(kAnswer);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kDisconnected);
  EXPECT_FALSE(t->is_open());
  EXPECT_FALSE(t->write_line("x"));
  ASSERT_TRUE(t->reconnect());
  EXPECT_EQ(*t->read_line(kAnswer), "hello");
  EXPECT_EQ(server.connections(), 2);
}

TEST(TcpTransport, DrainReturnsBufferedLinesWithoutBlocking) {
  ScriptedServer server("a\nb\nc\n", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  std::vector<std::string> got;
  ::palp::testing::wait_until([&] {
    auto more = t->drain();  // what has arrived by now, never waiting
    got.insert(got.end(), more.begin(), more.end());
    return got.size() >= 3;
  });
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[2], "c");
  auto r = t->read_line(0ms);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kTimeout);
}

TEST(TcpTransport, RefusedConnectionIsConnectFailed) {
  std::uint16_t port = 0;
  {
    asio::io_context io;
    tcp::acceptor a(io, tcp::endpoint(asio::ip::address_v4::loopback(), 0));
    port = a.local_endpoint().port();
  }  // closed: nothing listens there now
  TransportOptions o;
  o.device = "stage";
  auto t = open_transport("tcp://127.0.0.1:" + std::to_string(port), o);
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().kind, DeviceErrorKind::kConnectFailed);
  EXPECT_THAT(t.error().describe(), HasSubstr("stage"));
}

}  // namespace
}  // namespace palp::devices
