// TcpTransport against a tiny scripted Asio server on 127.0.0.1 (OS-chosen port). The
// server runs at most 20 s and stops in its destructor.

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <thread>

#include <boost/asio.hpp>

#include "palp/devices/tcp_transport.hpp"
#include "palp/devices/transport_factory.hpp"

namespace palp::devices {
namespace {

using namespace std::chrono_literals;
namespace asio = boost::asio;
using asio::ip::tcp;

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
    thread_ = std::thread([this] { io_.run_for(20s); });
  }
  ~ScriptedServer() {
    io_.stop();
    thread_.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  int connections() const { return connections_; }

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
        std::this_thread::sleep_for(2ms);  // make the chunks arrive as separate reads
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
};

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
  if (line == "trickle") return {std::vector<std::string>(150, "x")};  // one byte every 2 ms, no line end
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
  EXPECT_EQ(*t->read_line(2s), "hi");
  ASSERT_TRUE(t->write_line("split"));
  EXPECT_EQ(*t->read_line(2s), "world");
  EXPECT_EQ(*t->read_line(2s), "second");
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
  EXPECT_LT(took, 2s);
  // The link still works after a timeout.
  ASSERT_TRUE(t->write_line("again"));
  EXPECT_EQ(*t->read_line(2s), "echo:again");
}

TEST(TcpTransport, TrickledBytesDoNotExtendTheDeadline) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_line("trickle"));
  const auto start = std::chrono::steady_clock::now();
  auto r = t->read_line(50ms);
  const auto took = std::chrono::steady_clock::now() - start;
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kTimeout);
  EXPECT_GE(took, 45ms);
  EXPECT_LT(took, 250ms);  // the trickle goes on for 300 ms
}

TEST(TcpTransport, RealTimeByteHasNoNewline) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_byte('?'));
  ASSERT_TRUE(t->write_line("x"));
  EXPECT_EQ(*t->read_line(2s), "echo:?x");
}

TEST(TcpTransport, BurstOfLines) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_line("burst"));
  for (int i = 0; i < 1000; ++i) {
    auto r = t->read_line(2s);
    ASSERT_TRUE(r) << i;
    ASSERT_EQ(*r, "line" + std::to_string(i));
  }
}

TEST(TcpTransport, GarbageAndOverlongLinesAreDropped) {
  ScriptedServer server("", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  ASSERT_TRUE(t->write_line("garbage"));
  EXPECT_EQ(*t->read_line(2s), "ok");
}

TEST(TcpTransport, PeerCloseThenReconnect) {
  ScriptedServer server("hello\n", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  EXPECT_EQ(*t->read_line(2s), "hello");
  ASSERT_TRUE(t->write_line("bye"));
  EXPECT_EQ(*t->read_line(2s), "bye");  // delivered before the close is reported
  auto r = t->read_line(2s);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DeviceErrorKind::kDisconnected);
  EXPECT_FALSE(t->is_open());
  EXPECT_FALSE(t->write_line("x"));
  ASSERT_TRUE(t->reconnect());
  EXPECT_EQ(*t->read_line(2s), "hello");
  EXPECT_EQ(server.connections(), 2);
}

TEST(TcpTransport, DrainReturnsBufferedLinesWithoutBlocking) {
  ScriptedServer server("a\nb\nc\n", script);
  auto t = connect_to(server);
  ASSERT_TRUE(t);
  std::vector<std::string> got;
  for (int i = 0; i < 200 && got.size() < 3; ++i) {
    auto more = t->drain();
    got.insert(got.end(), more.begin(), more.end());
    if (got.size() < 3) std::this_thread::sleep_for(5ms);
  }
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
  EXPECT_NE(t.error().describe().find("stage"), std::string::npos);
}

}  // namespace
}  // namespace palp::devices
