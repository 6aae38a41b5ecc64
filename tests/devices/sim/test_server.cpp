// Loopback TCP servers and in-process transports of the simulator: bytes on the wire,
// one host per device, state across connections, clean shutdown.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <dirent.h>

#include <chrono>
#include <string>

#include "palp/devices/load_cell_protocol.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/devices/tcp_transport.hpp"
#include "palp/devices/transport_factory.hpp"
#include "wait_until.hpp"

namespace palp::devices::sim {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

std::size_t thread_count() {
  std::size_t n = 0;
  if (DIR* d = opendir("/proc/self/task")) {
    while (const dirent* e = readdir(d)) n += e->d_name[0] != '.';
    closedir(d);
  }
  return n;
}

SimulatorConfig instant() {
  SimulatorConfig c;
  c.world.clock.mode = ClockMode::kInstant;
  return c;
}

std::unique_ptr<LineTransport> tcp(const Simulator& sim, const char* device) {
  TransportOptions o;
  o.device = device;
  auto t = TcpTransport::connect("127.0.0.1", sim.tcp_port(device), o);
  EXPECT_TRUE(t.has_value()) << (t ? "" : t.error().describe());
  if (!t) return nullptr;
  return std::move(*t);
}

std::string line(LineTransport& t, std::chrono::milliseconds timeout = 2000ms) {
  auto l = t.read_line(timeout);
  return l ? *l : "<" + l.error().describe() + ">";
}

TEST(SimServer, ServesTheThreeDevicesOnOsChosenLoopbackPorts) {
  Simulator sim(instant());
  sim.start_tcp();
  for (const char* d : {kStage, kActuators, kLoadCells}) {
    EXPECT_GT(sim.tcp_port(d), 0);
    EXPECT_EQ(sim.tcp_uri(d), "tcp://127.0.0.1:" + std::to_string(sim.tcp_port(d)));
  }
  EXPECT_NE(sim.tcp_port(kStage), sim.tcp_port(kActuators));
}

TEST(SimServer, GrblBytesOverTcp) {
  Simulator sim(instant());
  sim.start_tcp();
  auto t = tcp(sim, kStage);
  ASSERT_TRUE(t);
  EXPECT_EQ(line(*t), "Grbl 1.1h ['$' for help]");  // the framer skips the empty line
  ASSERT_TRUE(t->write_line("G91 G1 X1 F600").has_value());
  EXPECT_EQ(line(*t), "ok");
  ASSERT_TRUE(t->write_line("G4 P0").has_value());
  EXPECT_EQ(line(*t), "ok");
  ASSERT_TRUE(t->write_byte('?').has_value());
  EXPECT_EQ(line(*t).substr(0, 29), "<Idle|MPos:51.000,25.000,0.00");
  ASSERT_TRUE(t->write_line("$I").has_value());
  EXPECT_EQ(line(*t), "[VER:1.1h.20190830:]");
  EXPECT_EQ(line(*t), "[OPT:V,15,128]");
  EXPECT_EQ(line(*t), "ok");
}

TEST(SimServer, ASecondHostIsRefusedWhileOneHoldsTheDeviceAndStateIsKeptAcrossConnections) {
  Simulator sim(instant());
  sim.start_tcp();
  auto a = tcp(sim, kStage);
  ASSERT_TRUE(a);
  line(*a);
  ASSERT_TRUE(a->write_line("G91 G0 Y-4").has_value());
  EXPECT_EQ(line(*a), "ok");
  ASSERT_TRUE(a->write_line("G4 P0").has_value());
  EXPECT_EQ(line(*a), "ok");
  // A second host while the first is connected: closed at once, no banner, no reset.
  {
    auto b = tcp(sim, kStage);
    ASSERT_TRUE(b);
    auto r = b->read_line(1000ms);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, DeviceErrorKind::kDisconnected);
  }
  EXPECT_EQ(sim.refused_tcp_connections(kStage), 1u);
  // The first host still has the device, undisturbed.
  ASSERT_TRUE(a->write_byte('?').has_value());
  EXPECT_THAT(line(*a), HasSubstr("MPos:50.000,21.000,0.000"));
  // Once it has gone, the next host gets the device with its state kept.
  a.reset();
  std::unique_ptr<TcpTransport> c;
  for (int attempt = 0; attempt < 50 && !c; ++attempt) {
    TransportOptions o;
    o.device = kStage;
    auto t = TcpTransport::connect("127.0.0.1", sim.tcp_port(kStage), o);
    if (!t) continue;
    std::unique_ptr<TcpTransport> candidate = std::move(*t);
    auto banner = candidate->read_line(1000ms);
    if (banner && *banner == "Grbl 1.1h ['$' for help]") c = std::move(candidate);
  }
  ASSERT_TRUE(c) << "the device stayed busy after its host closed";
  ASSERT_TRUE(c->write_byte('?').has_value());
  EXPECT_THAT(line(*c), HasSubstr("MPos:50.000,21.000,0.000"));
}

TEST(SimServer, LoadCellStreamFollowsSimulatedTime) {
  Simulator sim(instant());
  sim.start_tcp();
  auto t = tcp(sim, kLoadCells);
  ASSERT_TRUE(t);
  EXPECT_EQ(line(*t), "# palpate-hx711x3 1.0 rate=80");
  EXPECT_EQ(parse_load_cell_line(line(*t)).kind, LoadCellLineKind::kReading);  // the current one
  EXPECT_FALSE(t->read_line(50ms).has_value());                                // time stands still: no more
  const auto period = sim.world().load_cell_period();
  for (int i = 0; i < 5; ++i) {
    sim.clock()->sleep_for(period);
    const std::string l = line(*t);
    const auto parsed = parse_load_cell_line(l);
    EXPECT_EQ(parsed.kind, LoadCellLineKind::kReading) << l;
    EXPECT_NEAR(parsed.counts[0], 200, 40) << l;  // pretension 200 g at 1 g/count
  }
  EXPECT_FALSE(t->read_line(50ms).has_value());  // exactly one per period
}

TEST(SimServer, InProcessTransportAndSimUri) {
  Simulator sim(instant());
  const TransportOpener& opener = sim.opener();
  TransportOptions o;
  o.device = "stage";
  auto t = opener.open("sim", o);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ((*t)->address(), "sim:stage");
  EXPECT_EQ(line(**t), "Grbl 1.1h ['$' for help]");
  ASSERT_TRUE((*t)->write_line("$J=G91 Z2 F600").has_value());
  EXPECT_EQ(line(**t), "ok");
  EXPECT_EQ(opener.clock_for(parse_device_uri("sim")).get(), sim.clock().get());
  auto lc = opener.open("sim:loadcells", o);
  ASSERT_TRUE(lc.has_value());
  EXPECT_EQ(line(**lc), "# palpate-hx711x3 1.0 rate=80");
  line(**lc);
  sim.clock()->sleep_for(3 * sim.world().load_cell_period());
  const auto drained = (*lc)->drain();
  EXPECT_EQ(drained.size(), 3u);
  auto bad = opener.open("sim:nothing", o);
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().kind, DeviceErrorKind::kConnectFailed);
  t->reset();
  lc->reset();
  // The simulator's opener is no process state: the default opener still has no `sim`.
  EXPECT_FALSE(open_transport("sim", o).has_value());
}

TEST(SimServer, ScaledClockDwellAnswersAfterTheMove) {
  SimulatorConfig c;
  c.world.clock.mode = ClockMode::kScaled;
  c.world.clock.factor = 20.0;
  Simulator sim(c);
  sim.start_tcp();
  auto t = tcp(sim, kStage);
  ASSERT_TRUE(t);
  line(*t);
  const auto t0 = sim.clock()->now();
  ASSERT_TRUE(t->write_line("G91 G1 X2 F600").has_value());  // ~0.25 s simulated
  ASSERT_TRUE(t->write_line("G4 P0").has_value());
  EXPECT_EQ(line(*t), "ok");
  EXPECT_EQ(line(*t), "ok");
  EXPECT_GT(sim.clock()->now() - t0, 200ms);
}

TEST(SimServer, StopJoinsThreadsAndClosesSockets) {
  const std::size_t before = thread_count();
  {
    Simulator sim(instant());
    sim.start_tcp();
    EXPECT_EQ(thread_count(), before + 2);  // io thread + clock ticker
    auto a = tcp(sim, kStage);
    auto b = tcp(sim, kLoadCells);
    ASSERT_TRUE(a && b);
    line(*a);
    line(*b);
    EXPECT_EQ(sim.open_tcp_connections(), 2u);
    a->close();
    EXPECT_TRUE(::palp::testing::wait_until([&] { return sim.open_tcp_connections() == 1; }))
        << sim.open_tcp_connections() << " connections open after one closed";
    sim.stop_tcp();
    EXPECT_FALSE(sim.tcp_running());
    auto r = b->read_line(1000ms);
    for (int i = 0; i < 10 && r.has_value(); ++i) r = b->read_line(1000ms);  // buffered readings
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, DeviceErrorKind::kDisconnected);
  }
  EXPECT_EQ(thread_count(), before);
}

}  // namespace
}  // namespace palp::devices::sim
