#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/core/config_error.hpp"
#include "palp/devices/transport_factory.hpp"
#include "palp/devices/uri.hpp"

namespace palp::devices {
namespace {

using ::testing::HasSubstr;

TEST(DeviceUri, ParsesTcp) {
  const DeviceUri u = parse_device_uri("tcp://127.0.0.1:5023");
  EXPECT_EQ(u.scheme, DeviceUri::Scheme::kTcp);
  EXPECT_EQ(u.host, "127.0.0.1");
  EXPECT_EQ(u.port, 5023);
  const DeviceUri v6 = parse_device_uri("tcp://[::1]:80");
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.port, 80);
}

TEST(DeviceUri, ParsesSerialWithQuery) {
  const DeviceUri u = parse_device_uri("serial:///dev/ttyUSB0?baud=250000&flow=hardware");
  EXPECT_EQ(u.scheme, DeviceUri::Scheme::kSerial);
  EXPECT_EQ(u.serial_path, "/dev/ttyUSB0");
  EXPECT_EQ(u.baud, 250000u);
  EXPECT_EQ(u.flow, FlowControl::kHardware);
  const DeviceUri d = parse_device_uri("serial:///dev/ttyACM1");
  EXPECT_EQ(d.baud, 115200u);
  EXPECT_EQ(d.flow, FlowControl::kNone);
}

TEST(DeviceUri, ParsesSim) {
  EXPECT_EQ(parse_device_uri("sim").scheme, DeviceUri::Scheme::kSim);
  EXPECT_EQ(parse_device_uri("sim:stage").sim_target, "stage");
  EXPECT_EQ(parse_device_uri("sim://loadcells").sim_target, "loadcells");
}

void expect_rejected(const std::string& uri, const std::string& reason_part) {
  try {
    (void)parse_device_uri(uri);
    ADD_FAILURE() << uri << " was accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.key(), uri.empty() ? "<empty>" : uri);
    EXPECT_THAT(std::string(e.what()), HasSubstr(reason_part)) << e.what();
  }
}

TEST(DeviceUri, RejectsBadUrisNamingThem) {
  expect_rejected("", "empty");
  expect_rejected("http://x:1", "unknown scheme");
  expect_rejected("tcp://127.0.0.1", "missing port");
  expect_rejected("tcp://:5000", "missing host");
  expect_rejected("tcp://host:0", "port");
  expect_rejected("tcp://host:70000", "port");
  expect_rejected("tcp://host:12a", "port");
  expect_rejected("serial://", "device path");
  expect_rejected("serial:///dev/ttyUSB0?baud=fast", "baud");
  expect_rejected("serial:///dev/ttyUSB0?flow=rts", "flow");
  expect_rejected("serial:///dev/ttyUSB0?parity=even", "unknown query key");
}

TEST(TransportFactory, SimWithoutBackendIsConnectFailed) {
  TransportOptions o;
  o.device = "stage";
  auto t = open_transport("sim", o);
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().kind, DeviceErrorKind::kConnectFailed);
  EXPECT_EQ(t.error().device, "stage");
  auto direct = default_transport_opener().open("sim", o);
  ASSERT_FALSE(direct);
  EXPECT_EQ(direct.error().kind, DeviceErrorKind::kConnectFailed);
  // Without a simulator, a `sim` device runs on the caller's clock.
  const auto fallback = make_steady_clock();
  EXPECT_EQ(default_transport_opener().clock_for(parse_device_uri("sim"), fallback), fallback);
}

TEST(TransportFactory, SerialMissingPortIsConnectFailed) {
  TransportOptions o;
  o.device = "stage";
  auto t = open_transport("serial:///dev/palpate-no-such-tty", o);
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().kind, DeviceErrorKind::kConnectFailed);
  EXPECT_THAT(t.error().message, HasSubstr("/dev/palpate-no-such-tty"));
}

}  // namespace
}  // namespace palp::devices
