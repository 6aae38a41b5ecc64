#include "palp/devices/sim/sim_server.hpp"

#include <sys/socket.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <stdexcept>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>

namespace palp::devices::sim {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;

namespace {

struct Server;

// One accepted host connection. Lives on the io thread only.
struct Connection : std::enable_shared_from_this<Connection> {
  Connection(SimTcpServers::Impl& impl, Server& server, tcp::socket socket);
  void start();
  void pump();
  void shutdown();
  // False once the host has closed its end or the connection broke, even before the
  // pending read has reported it.
  bool peer_alive();

 private:
  struct Delayed {
    std::chrono::steady_clock::time_point release;
    std::string bytes;
    bool drop = false;
  };
  void do_read();
  void deliver(DevicePort::Io io);
  void enqueue(std::string bytes, bool drop);
  void flush();
  void arm_delay_timer();

 public:
  SimTcpServers::Impl& impl;
  Server& server;
  tcp::socket socket;
  asio::steady_timer delay_timer;
  DevicePort::Session session = 0;
  std::array<char, 4096> buffer{};
  std::string pending;
  std::string inflight;
  std::deque<Delayed> delayed;
  bool writing = false;
  bool timer_armed = false;
  bool close_after_flush = false;
  bool closed = false;
};

struct Server {
  DevicePort* port = nullptr;
  std::string name;
  tcp::acceptor acceptor;
  std::uint16_t bound_port = 0;
  std::vector<std::shared_ptr<Connection>> connections;
  std::atomic<std::size_t> refused{0};  // newcomers closed while a host held the device

  Server(asio::io_context& io, DevicePort* p) : port(p), name(p->name()), acceptor(io) {}
};

}  // namespace

struct SimTcpServers::Impl {
  Impl(std::shared_ptr<SimClock> c, SimServerOptions o)
      : clock(std::move(c)), options(std::move(o)), work(asio::make_work_guard(io)) {}

  asio::io_context io;
  std::shared_ptr<SimClock> clock;
  SimServerOptions options;
  asio::executor_work_guard<asio::io_context::executor_type> work;
  std::vector<std::unique_ptr<Server>> servers;
  std::thread io_thread;
  std::thread ticker;
  std::atomic<bool> stopping{false};
  std::atomic<Duration::rep> next_event{Duration::max().count()};
  std::atomic<bool> pump_posted{false};
  std::uint64_t advance_listener = 0;
  std::atomic<std::size_t> open_count{0};
  std::mutex stop_mutex;
  std::condition_variable stop_cv;

  void accept(Server& s) {
    s.acceptor.async_accept([this, &s](const boost::system::error_code& ec, tcp::socket socket) {
      if (ec || stopping) return;
      boost::system::error_code opt_ec;
      socket.set_option(tcp::no_delay(true), opt_ec);
      // One host per device, as on a serial port: while a live host holds the device a
      // newcomer is closed at once, so it can neither steal the port nor reset the device
      // under a running scan. A host that has gone (its close not yet seen) gives way.
      const auto previous = s.connections;
      for (auto& c : previous) {
        if (!c->peer_alive()) c->shutdown();
      }
      if (!s.connections.empty()) {
        ++s.refused;
        boost::system::error_code close_ec;
        socket.shutdown(tcp::socket::shutdown_both, close_ec);
        socket.close(close_ec);
        accept(s);
        return;
      }
      auto c = std::make_shared<Connection>(*this, s, std::move(socket));
      ++open_count;
      s.connections.push_back(c);
      c->start();
      recompute_next();
      accept(s);
    });
  }

  void remove(Server& s, Connection* c) {
    s.connections.erase(std::remove_if(s.connections.begin(), s.connections.end(),
                                       [c](const std::shared_ptr<Connection>& p) { return p.get() == c; }),
                        s.connections.end());
  }

  void pump_all() {
    pump_posted = false;
    for (auto& s : servers) {
      const auto conns = s->connections;  // pump may remove
      for (auto& c : conns) c->pump();
    }
    recompute_next();
  }

  void pump_others(const Connection* except) {
    for (auto& s : servers) {
      const auto conns = s->connections;
      for (auto& c : conns) {
        if (c.get() != except) c->pump();
      }
    }
  }

  void recompute_next() {
    Duration best = Duration::max();
    for (auto& s : servers) {
      if (s->connections.empty()) continue;
      if (const auto t = s->port->next_event()) best = std::min(best, *t);
    }
    next_event = best.count();
  }

  // Waits until simulated time moves past `now` (instant clock: the next sleep_for of a
  // host, which is what a host does right before it wants the next reading), or at most
  // `wall` on a wall-driven clock, or until stop.
  void wait_for_clock_step(Duration now, std::chrono::microseconds wall) {
    if (clock->mode() == ClockMode::kInstant) {
      clock->wait_until(now + Duration(1), wall);
      return;
    }
    std::unique_lock lock(stop_mutex);
    stop_cv.wait_for(lock, wall, [this] { return stopping.load(); });
  }

  // Posts a pump whenever simulated time reaches the next scheduled output (a load-cell
  // reading, a status refresh). In instant mode the wake-up comes from the clock itself,
  // so a host that sleeps one sample period gets its reading without a wall-clock delay.
  void tick_loop() {
    while (!stopping) {
      const Duration now = clock->now();
      const Duration next{next_event.load()};
      if (now >= next) {
        if (!pump_posted.exchange(true)) asio::post(io, [this] { pump_all(); });
        // Until the pump has moved next_event on, wake at the next step of the clock.
        wait_for_clock_step(now, std::chrono::microseconds(500));
        continue;
      }
      if (next == Duration::max()) {
        // Nothing scheduled: look again when time moves or a connection may have come.
        wait_for_clock_step(now, std::chrono::milliseconds(2));
        continue;
      }
      // (SimClock converts t to wall time: keep it finite.)
      clock->wait_until(std::min(next, now + std::chrono::hours(24)), std::chrono::milliseconds(5));
    }
  }

  // Runs the io_context. With an instant clock a host answers within microseconds, so after
  // each burst of work the thread polls for a short while before it blocks: the next
  // request is then served without the wake-up of a sleeping thread (tens of microseconds
  // on a VM), which is most of a simulated scan's host time over loopback.
  void serve() {
    if (clock->mode() != ClockMode::kInstant) {
      io.run();
      return;
    }
    constexpr auto kSpin = std::chrono::microseconds(200);
    while (!io.stopped()) {
      if (io.run_one() == 0) break;  // blocks until work (or the io_context stops)
      auto until = std::chrono::steady_clock::now() + kSpin;
      while (std::chrono::steady_clock::now() < until && !io.stopped()) {
        if (io.poll() > 0) until = std::chrono::steady_clock::now() + kSpin;
      }
    }
  }

  void close_all() {
    for (auto& s : servers) {
      boost::system::error_code ec;
      s->acceptor.close(ec);
      const auto conns = s->connections;
      for (auto& c : conns) c->shutdown();
      s->connections.clear();
    }
  }
};

namespace {

Connection::Connection(SimTcpServers::Impl& i, Server& s, tcp::socket sock)
    : impl(i), server(s), socket(std::move(sock)), delay_timer(socket.get_executor()) {}

void Connection::start() {
  DevicePort::Io io;
  session = server.port->open(io);
  deliver(std::move(io));
  do_read();
}

void Connection::do_read() {
  if (closed) return;
  socket.async_read_some(
      asio::buffer(buffer), [self = shared_from_this()](const boost::system::error_code& ec, std::size_t n) {
        if (self->closed) return;
        if (ec) {
          self->shutdown();
          return;
        }
        const Duration before = self->impl.clock->now();
        DevicePort::Io io = self->server.port->write(self->session, std::string_view(self->buffer.data(), n));
        // A line that moved an instant clock (G4 finishing a move): let the other devices
        // catch up (load-cell readings of the elapsed time) before this answer goes out, so
        // that a host draining the load cells after the `ok` finds them already there.
        if (self->impl.clock->now() != before) self->impl.pump_others(self.get());
        self->deliver(std::move(io));
        self->impl.recompute_next();
        self->do_read();
      });
}

void Connection::pump() {
  if (closed) return;
  if (!server.port->is_current(session)) {
    shutdown();
    return;
  }
  deliver(server.port->poll(session));
}

void Connection::deliver(DevicePort::Io io) {
  if (io.delay.count() > 0 || !delayed.empty()) {
    if (!io.out.empty() || io.drop) {
      delayed.push_back({std::chrono::steady_clock::now() + io.delay, std::move(io.out), io.drop});
    }
    arm_delay_timer();
    return;
  }
  enqueue(std::move(io.out), io.drop);
}

void Connection::enqueue(std::string bytes, bool drop) {
  if (closed) return;
  if (pending.size() + bytes.size() <= impl.options.max_pending_output) {
    if (pending.empty()) {
      pending.swap(bytes);
    } else {
      pending += bytes;
    }
  }
  if (drop) close_after_flush = true;
  flush();
}

void Connection::flush() {
  if (writing || closed) return;
  if (pending.empty()) {
    if (close_after_flush) shutdown();
    return;
  }
  inflight.swap(pending);
  pending.clear();
  writing = true;
  asio::async_write(socket, asio::buffer(inflight),
                    [self = shared_from_this()](const boost::system::error_code& ec, std::size_t) {
                      self->writing = false;
                      self->inflight.clear();
                      if (self->closed) return;
                      if (ec) {
                        self->shutdown();
                        return;
                      }
                      self->flush();
                    });
}

void Connection::arm_delay_timer() {
  if (delayed.empty() || timer_armed || closed) return;
  timer_armed = true;
  delay_timer.expires_at(delayed.front().release);
  delay_timer.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    self->timer_armed = false;
    if (ec || self->closed) return;
    const auto now = std::chrono::steady_clock::now();
    while (!self->delayed.empty() && self->delayed.front().release <= now) {
      Delayed d = std::move(self->delayed.front());
      self->delayed.pop_front();
      self->enqueue(std::move(d.bytes), d.drop);
    }
    self->arm_delay_timer();
  });
}

bool Connection::peer_alive() {
  if (closed) return false;
  char byte = 0;
  const ssize_t n = ::recv(socket.native_handle(), &byte, 1, MSG_PEEK | MSG_DONTWAIT);
  if (n > 0) return true;
  if (n == 0) return false;  // orderly close
  return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
}

void Connection::shutdown() {
  if (closed) return;
  closed = true;
  server.port->close(session);
  boost::system::error_code ec;
  socket.shutdown(tcp::socket::shutdown_both, ec);
  socket.close(ec);
  delay_timer.cancel();
  --impl.open_count;
  impl.remove(server, this);
}

}  // namespace

SimTcpServers::SimTcpServers(const std::vector<Endpoint>& endpoints, std::shared_ptr<SimClock> clock,
                             SimServerOptions options)
    : impl_(std::make_unique<Impl>(std::move(clock), std::move(options))) {
  const auto address = asio::ip::make_address(impl_->options.host);
  for (const auto& e : endpoints) {
    if (!e.port) throw std::invalid_argument("SimTcpServers: null device port");
    auto s = std::make_unique<Server>(impl_->io, e.port);
    boost::system::error_code ec;
    const tcp::endpoint ep(address, e.requested_port);
    s->acceptor.open(ep.protocol(), ec);
    if (!ec) s->acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
    if (!ec) s->acceptor.bind(ep, ec);
    if (!ec) s->acceptor.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) {
      throw std::runtime_error("simulator: cannot listen for " + s->name + " on " + impl_->options.host +
                               ":" + std::to_string(e.requested_port) + ": " + ec.message());
    }
    s->bound_port = s->acceptor.local_endpoint().port();
    impl_->servers.push_back(std::move(s));
  }
  for (auto& s : impl_->servers) impl_->accept(*s);
  running_ = true;
  impl_->io_thread = std::thread([impl = impl_.get()] { impl->serve(); });
  impl_->ticker = std::thread([impl = impl_.get()] { impl->tick_loop(); });
  if (impl_->clock->mode() == ClockMode::kInstant) {
    // A host's sleep_for posts the pump directly: no hand-off through the ticker.
    impl_->advance_listener = impl_->clock->add_advance_listener([impl = impl_.get()](Duration now) {
      if (!impl->stopping && now >= Duration{impl->next_event.load()} && !impl->pump_posted.exchange(true)) {
        asio::post(impl->io, [impl] { impl->pump_all(); });
      }
    });
  }
}

SimTcpServers::~SimTcpServers() { stop(); }

void SimTcpServers::stop() {
  if (!running_.exchange(false)) return;
  if (impl_->advance_listener) impl_->clock->remove_advance_listener(impl_->advance_listener);
  {
    std::lock_guard lock(impl_->stop_mutex);
    impl_->stopping = true;
  }
  impl_->stop_cv.notify_all();
  impl_->clock->interrupt_waiters();
  if (impl_->ticker.joinable()) impl_->ticker.join();
  asio::post(impl_->io, [impl = impl_.get()] { impl->close_all(); });
  impl_->work.reset();
  if (impl_->io_thread.joinable()) impl_->io_thread.join();
}

std::uint16_t SimTcpServers::port(const std::string& device) const {
  for (const auto& s : impl_->servers) {
    if (s->name == device) return s->bound_port;
  }
  throw std::invalid_argument("simulator: no TCP server for device '" + device + "'");
}

std::string SimTcpServers::uri(const std::string& device) const {
  return "tcp://" + impl_->options.host + ":" + std::to_string(port(device));
}

std::vector<std::string> SimTcpServers::devices() const {
  std::vector<std::string> names;
  for (const auto& s : impl_->servers) names.push_back(s->name);
  return names;
}

std::size_t SimTcpServers::open_connections() const { return impl_->open_count.load(); }

std::size_t SimTcpServers::refused_connections(const std::string& device) const {
  for (const auto& s : impl_->servers) {
    if (s->name == device) return s->refused.load();
  }
  throw std::invalid_argument("no simulated device named '" + device + "'");
}

}  // namespace palp::devices::sim
