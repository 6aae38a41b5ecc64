#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "palp/devices/grbl/grbl_controller.hpp"
#include "test_grbl_fake.hpp"

namespace palp::devices::grbl {
namespace {

using namespace std::chrono_literals;
using testing::kBanner;
using testing::kIdleReport;
using testing::kSettingsDump;
using testing::make_grbl_fake;
using Chunk = FakeTransport::Chunk;
using ::testing::HasSubstr;

struct Rig {
  FakeTransport* fake = nullptr;
  std::shared_ptr<ManualClock> clock = std::make_shared<ManualClock>();
  std::unique_ptr<GrblController> grbl;

  explicit Rig(std::unique_ptr<FakeTransport> f = make_grbl_fake(), const GrblControllerOptions& o = {}) {
    fake = f.get();
    grbl = std::make_unique<GrblController>(std::move(f), clock, o);
  }
  void connect() {
    auto s = grbl->connect();
    ASSERT_TRUE(s) << s.error().describe();
    fake->clear_written();
  }
};

TEST(GrblController, ConnectResetsWaitsForBannerAndReadsSettings) {
  GrblControllerOptions o;
  o.reset_on_connect = true;
  Rig rig(make_grbl_fake(), o);
  auto s = rig.grbl->connect();
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(rig.fake->written_bytes(), std::string("\x18$$\n?", 5));
  EXPECT_EQ(rig.grbl->banner(), "Grbl 1.1h ['$' for help]");
  const auto& st = rig.grbl->settings();
  EXPECT_DOUBLE_EQ(st.max_travel_mm[1], 150.0);
  EXPECT_DOUBLE_EQ(st.max_rate_mm_per_min[2], 500.0);
  EXPECT_DOUBLE_EQ(st.acceleration_mm_per_s2[0], 50.0);
  EXPECT_FALSE(st.homing_enabled);
  EXPECT_EQ(rig.fake->count_written("$X"), 0u);
}

TEST(GrblController, ConnectToleratesError7SettingsDumpAndUnknownPushes) {
  auto fake = std::make_unique<FakeTransport>("stage");
  // A fresh controller: error:7, a settings dump and odd lines around the banner; the
  // `$$` answer arrives split into pieces, with another error:7 interleaved.
  fake->push({"error:7\r\n$130=300.000\r\n", "[VER:1.1h.20190830:]\r\ngarbage\xff line\r\n"});
  fake->on_byte(grbl_rt::kSoftReset, {Chunk{"error:7\r\n"}, Chunk{kBanner}, Chunk{"[MSG:Hello]\r\n"}});
  fake->on_line("$$", {"$130=1", "20.000\r\n[OPT:V,15,128]\r\nerror:7\r\n$131=80\r\n", "o", "k\r\n"});
  fake->on_byte('?', {kIdleReport});
  Rig rig(std::move(fake));
  auto s = rig.grbl->connect();
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_DOUBLE_EQ(rig.grbl->settings().max_travel_mm[0], 120.0);
  EXPECT_DOUBLE_EQ(rig.grbl->settings().max_travel_mm[1], 80.0);
}

std::unique_ptr<FakeTransport> locked_fake() {
  auto fake = std::make_unique<FakeTransport>("stage");
  fake->on_byte(grbl_rt::kSoftReset, {kBanner + "[MSG:'$H'|'$X' to unlock]\r\n"});
  fake->on_line("$$", {"$22=1\r\n$130=200\r\nok\r\n"});
  fake->on_byte('?', {"<Alarm|MPos:0.000,0.000,0.000|FS:0,0>\r\n"});
  fake->on_line("$X", {"[MSG:Caution: Unlocked]\r\nok\r\n"});
  fake->on_line("$H", {Chunk{"ok\r\n", 5s}});
  return fake;
}

TEST(GrblController, BootAlarmPolicyUnlock) {
  GrblControllerOptions o;
  o.boot_alarm = BootAlarmPolicy::kUnlock;
  Rig rig(locked_fake(), o);
  ASSERT_TRUE(rig.grbl->connect());
  EXPECT_EQ(rig.fake->count_written("$X"), 1u);
  EXPECT_EQ(rig.fake->count_written("$H"), 0u);
  EXPECT_TRUE(rig.grbl->settings().homing_enabled);
}

TEST(GrblController, BootAlarmPolicyHome) {
  GrblControllerOptions o;
  o.boot_alarm = BootAlarmPolicy::kHome;
  Rig rig(locked_fake(), o);
  ASSERT_TRUE(rig.grbl->connect());
  EXPECT_EQ(rig.fake->count_written("$H"), 1u);
  EXPECT_EQ(rig.fake->count_written("$X"), 0u);
}

TEST(GrblController, BootAlarmPolicyRefuse) {
  GrblControllerOptions o;
  o.boot_alarm = BootAlarmPolicy::kRefuse;
  Rig rig(locked_fake(), o);
  auto s = rig.grbl->connect();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kAlarm);
  EXPECT_EQ(s.error().device, "stage");
  EXPECT_EQ(rig.fake->count_written("$X") + rig.fake->count_written("$H"), 0u);
}

TEST(GrblController, BootAlarmCodeIsReported) {
  auto fake = locked_fake();
  fake->expect_byte(grbl_rt::kSoftReset, {kBanner + "ALARM:1\r\n[MSG:Reset to continue]\r\n"});
  GrblControllerOptions o;
  o.boot_alarm = BootAlarmPolicy::kRefuse;
  o.reset_on_connect = true;
  Rig rig(std::move(fake), o);
  auto s = rig.grbl->connect();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, 1);
  EXPECT_THAT(s.error().message, HasSubstr("hard limit"));
}

TEST(GrblController, NoBannerIsTimeout) {
  auto fake = std::make_unique<FakeTransport>("stage");
  fake->push("some noise\r\n");
  Rig rig(std::move(fake));
  auto s = rig.grbl->connect();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kTimeout);
  EXPECT_THAT(s.error().message, HasSubstr("banner"));
}

TEST(GrblController, Grbl09BannerIsRefused) {
  auto fake = std::make_unique<FakeTransport>("stage");
  fake->on_byte(grbl_rt::kSoftReset, {"\r\nGrbl 0.9j ['$' for help]\r\n"});
  Rig rig(std::move(fake));
  auto s = rig.grbl->connect();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kProtocol);
  EXPECT_THAT(s.error().message, HasSubstr("1.1 required"));
}

TEST(GrblController, Grbl09StatusReportIsRefused) {
  Rig rig(make_grbl_fake("stage", "<Idle,MPos:0.000,0.000,0.000,WPos:0.000,0.000,0.000>\r\n"));
  auto s = rig.grbl->connect();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kProtocol);
  EXPECT_THAT(s.error().message, HasSubstr("0.9"));
}

TEST(GrblController, AbsoluteMoveSendsMachineCoordinatesAndDwellSync) {
  Rig rig;
  rig.connect();
  AxisTargets t;
  t.x_mm = 10.0;
  t.y_mm = 20.0;
  auto s = rig.grbl->move_to(t, 600.0);
  ASSERT_TRUE(s) << s.error().describe();
  ASSERT_EQ(rig.fake->written_lines().size(), 2u);
  EXPECT_EQ(rig.fake->written_lines()[0], "G90 G53 G1 X10.000 Y20.000 F600.000");
  EXPECT_EQ(rig.fake->written_lines()[1], "G4 P0");
  // The next move starts from the commanded position: no status poll needed.
  rig.fake->clear_written();
  AxisTargets d;
  d.z_mm = -1.0;
  // Z=-1 from 0 is outside [0, 50]: refused before sending.
  auto lim = rig.grbl->move_by(d, 100.0);
  ASSERT_FALSE(lim);
  EXPECT_EQ(lim.error().kind, DeviceErrorKind::kLimit);
  EXPECT_TRUE(rig.fake->written_bytes().empty());
}

TEST(GrblController, RelativeMoveFromReportedPosition) {
  Rig rig(make_grbl_fake("stage", "<Idle|MPos:5.000,6.000,7.000|FS:0,0>\r\n"));
  rig.connect();
  AxisTargets d;
  d.x_mm = 1.5;
  ASSERT_TRUE(rig.grbl->move_by(d, 300.0));
  EXPECT_EQ(rig.fake->written_lines()[0], "G91 G1 X1.500 F300.000");
}

TEST(GrblController, LimitsCheckedBeforeSending) {
  Rig rig;
  rig.connect();
  AxisTargets far;
  far.y_mm = 150.5;  // $131 = 150
  auto a = rig.grbl->move_to(far, 600.0);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().kind, DeviceErrorKind::kLimit);
  EXPECT_THAT(a.error().message, HasSubstr("Y target 150.500"));
  AxisTargets z;
  z.z_mm = 10.0;
  auto zero = rig.grbl->move_to(z, 0.0);
  ASSERT_FALSE(zero);
  EXPECT_EQ(zero.error().kind, DeviceErrorKind::kLimit);
  EXPECT_TRUE(rig.fake->written_lines().empty());
  AxisTargets nan;
  nan.x_mm = std::nan("");
  EXPECT_THROW((void)rig.grbl->move_to(nan, 100.0), std::invalid_argument);
}

TEST(GrblController, TravelSpans) {
  GrblControllerOptions o;
  o.travel_span = TravelSpan::kCentered;
  Rig rig(make_grbl_fake(), o);
  rig.connect();
  EXPECT_EQ(rig.grbl->travel_range_mm(2), std::make_pair(-25.0, 25.0));
  AxisTargets t;
  t.z_mm = -20.0;
  EXPECT_TRUE(rig.grbl->move_to(t, 100.0));
  GrblControllerOptions n;
  n.travel_span = TravelSpan::kNegative;
  Rig rig2(make_grbl_fake(), n);
  rig2.connect();
  EXPECT_EQ(rig2.grbl->travel_range_mm(0), std::make_pair(-200.0, 0.0));
}

TEST(GrblController, ErrorReplyIsTypedWithCode) {
  auto fake = make_grbl_fake();
  fake->expect_line("G90 G53 G1 X1.000 F100.000", {"error:20\r\n"});
  Rig rig(std::move(fake));
  rig.connect();
  AxisTargets t;
  t.x_mm = 1.0;
  auto s = rig.grbl->move_to(t, 100.0);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kDeviceError);
  EXPECT_EQ(s.error().code, 20);
  EXPECT_THAT(s.error().message, HasSubstr("unsupported or invalid g-code"));
  // The dwell went out with the move (one round trip); its reply was consumed, so the
  // next command's reply is its own.
  EXPECT_EQ(rig.fake->count_written("G4 P0"), 1u);
  EXPECT_TRUE(rig.grbl->send_command("G21")) << "replies stay paired after a refused move";
}

TEST(GrblController, InterleavedPushesMergedAndSplitResponses) {
  auto fake = make_grbl_fake();
  fake->expect_line("G90 G53 G1 X1.000 F100.000",
                    {"[MSG:Pgm End]\r\n<Run|MPos:0.5",
                     "00,0.000,0.000|FS:100,0|WCO:0.000,0.000,0.000>\r\n[GC:G1 G54]\r\n$0=10\r\n"
                     ">G21:ok\r\nsomething new\r\no",
                     "k\r\n"});
  fake->expect_line("G4 P0", {"<Run|MPos:0.900,0,0|FS:100,0>\r\nok\r\n<Idle|MPos:1,0,0|FS:0,0>\r\n"});
  Rig rig(std::move(fake));
  rig.connect();
  AxisTargets t;
  t.x_mm = 1.0;
  auto s = rig.grbl->move_to(t, 100.0);
  ASSERT_TRUE(s) << s.error().describe();
  ASSERT_TRUE(rig.grbl->last_snapshot());
  EXPECT_DOUBLE_EQ(rig.grbl->last_snapshot()->mpos_mm[0], 0.9);
  // The trailing Idle push is consumed by the next status() without confusion.
  auto st = rig.grbl->status();
  ASSERT_TRUE(st);
  EXPECT_EQ(st->status.state, GrblState::kIdle);
}

TEST(GrblController, AlarmDuringMoveThenPositionLostUntilHomed) {
  auto fake = make_grbl_fake();
  fake->expect_line("G4 P0", {Chunk{"ALARM:1\r\n", 200ms}, Chunk{"[MSG:Reset to continue]\r\n"}});
  fake->on_line("$H", {"ok\r\n"});
  Rig rig(std::move(fake));
  rig.connect();
  AxisTargets t;
  t.x_mm = 50.0;
  auto s = rig.grbl->move_to(t, 600.0);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kAlarm);
  EXPECT_EQ(s.error().code, 1);
  EXPECT_TRUE(rig.grbl->position_lost());
  auto again = rig.grbl->move_to(t, 600.0);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().kind, DeviceErrorKind::kPositionLost);
  ASSERT_TRUE(rig.grbl->home());
  EXPECT_FALSE(rig.grbl->position_lost());
  EXPECT_TRUE(rig.grbl->move_to(t, 600.0));
}

TEST(GrblController, MoveDurationIsTrapezoidal) {
  EXPECT_NEAR(GrblController::move_duration_s(10.0, 600.0, 50.0), 1.2, 1e-12);                   // trapezoid
  EXPECT_NEAR(GrblController::move_duration_s(1.0, 600.0, 50.0), 2.0 * std::sqrt(0.02), 1e-12);  // triangle
  EXPECT_EQ(GrblController::move_duration_s(0.0, 600.0, 50.0), 0.0);
}

TEST(GrblController, PollingSyncSleepsThroughClockAtMost5Hz) {
  auto fake = std::make_unique<FakeTransport>("stage");
  fake->on_byte(grbl_rt::kSoftReset, {kBanner});
  fake->on_line("$$", {kSettingsDump});
  int polls = 0;
  fake->responder([&polls](const std::string& w, bool realtime) -> std::optional<FakeTransport::Reply> {
    if (!realtime) return FakeTransport::Reply{"ok\r\n"};
    if (w != "?") return std::nullopt;
    ++polls;
    if (polls == 1) return FakeTransport::Reply{kIdleReport};  // connect
    if (polls < 5) return FakeTransport::Reply{"<Run|MPos:1.000,0.000,0.000|FS:600,0>\r\n"};
    return FakeTransport::Reply{"<Idle|MPos:10.000,0.000,0.000|FS:0,0>\r\n"};
  });
  GrblControllerOptions o;
  o.sync = SyncMode::kPoll;
  o.poll_period = 50ms;  // clamped to 200 ms
  Rig rig(std::move(fake), o);
  rig.connect();
  AxisTargets t;
  t.x_mm = 10.0;
  auto s = rig.grbl->move_to(t, 600.0);
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(rig.fake->count_written("G4 P0"), 0u);
  EXPECT_EQ(polls, 5);
  // Poll 2 reads the start position; polls 3..5 follow one 200 ms sleep each.
  EXPECT_EQ(rig.clock->sleeps(), 3);
  EXPECT_EQ(rig.clock->total_slept(), 600ms);
}

TEST(GrblController, PollingTimeoutUsesTheClock) {
  GrblControllerOptions o;
  o.sync = SyncMode::kPoll;
  Rig rig(make_grbl_fake("stage", "<Run|MPos:0,0,0|FS:600,0>\r\n"), o);
  ASSERT_TRUE(rig.grbl->connect());
  auto s = rig.grbl->wait_until_idle(1s);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kTimeout);
  EXPECT_LE(rig.clock->now(), 1400ms);
}

// Counts the bytes of lines sent but not yet answered, as GRBL's receive buffer sees them.
class BufferWatch final : public LineTransport {
 public:
  explicit BufferWatch(std::unique_ptr<FakeTransport> f) : fake_(std::move(f)) {}
  Status write_line(std::string_view line) override {
    sizes_.push_back(line.size() + 1);
    in_flight_ += line.size() + 1;
    max_in_flight_ = std::max(max_in_flight_, in_flight_);
    return fake_->write_line(line);
  }
  Status write_byte(std::uint8_t b) override { return fake_->write_byte(b); }
  Expected<std::string> read_line(std::chrono::nanoseconds t) override {
    auto r = fake_->read_line(t);
    if (r && (*r == "ok" || r->rfind("error:", 0) == 0) && !sizes_.empty()) {
      in_flight_ -= sizes_.front();
      sizes_.erase(sizes_.begin());
    }
    return r;
  }
  std::vector<std::string> drain() override { return fake_->drain(); }
  void close() override { fake_->close(); }
  Status reconnect() override { return fake_->reconnect(); }
  bool is_open() const override { return fake_->is_open(); }
  std::string address() const override { return fake_->address(); }
  const std::string& device() const override { return fake_->device(); }
  std::size_t max_in_flight_ = 0;
  FakeTransport& fake() { return *fake_; }

 private:
  std::unique_ptr<FakeTransport> fake_;
  std::vector<std::size_t> sizes_;
  std::size_t in_flight_ = 0;
};

TEST(GrblController, StreamingKeepsAtMost127BytesUnanswered) {
  auto watch = std::make_unique<BufferWatch>(make_grbl_fake());
  BufferWatch* w = watch.get();
  GrblController grbl(std::move(watch), std::make_shared<ManualClock>());
  ASSERT_TRUE(grbl.connect());
  const std::vector<std::string> lines(20, "G91 G1 X0.100 Y0.100 Z0.100 F500.000");  // 37 + 1 bytes each
  auto s = grbl.stream(lines, 1s);
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(w->fake().count_written(lines[0]), 20u);
  EXPECT_LE(w->max_in_flight_, kGrblRxBufferBytes);
  EXPECT_GT(w->max_in_flight_, 38u);  // more than one line in flight: not simple mode
}

TEST(GrblController, StreamingStopsAtFirstError) {
  auto fake = make_grbl_fake();
  int n = 0;
  fake->responder([&n](const std::string&, bool realtime) -> std::optional<FakeTransport::Reply> {
    if (realtime) return std::nullopt;
    return FakeTransport::Reply{++n == 3 ? "error:33\r\n" : "ok\r\n"};
  });
  Rig rig(std::move(fake));
  rig.connect();
  n = 0;
  const std::string line = "G1 X1.000 Y1.000 Z1.000 F100.000";  // 33 bytes: 3 fit in the buffer
  std::vector<std::string> lines(10, line);
  auto s = rig.grbl->stream(lines, 1s);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kDeviceError);
  EXPECT_EQ(s.error().code, 33);
  EXPECT_EQ(rig.fake->count_written(line), 5u);  // lines 4 and 5 went out before error 3 came back
  // Every sent line was answered: the next command gets its own answer.
  EXPECT_TRUE(rig.grbl->send_command("G4 P0"));
}

TEST(GrblController, EmergencyStopReportsPositionLostUntilHomed) {
  auto fake = make_grbl_fake();
  fake->on_line("$H", {"ok\r\n"});
  Rig rig(std::move(fake));
  rig.connect();
  rig.fake->expect_byte(grbl_rt::kSoftReset, {"ALARM:3\r\n" + kBanner + "[MSG:'$H'|'$X' to unlock]\r\n"});
  auto s = rig.grbl->emergency_stop();
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kSoftReset), 1u);
  EXPECT_TRUE(rig.grbl->position_lost());
  AxisTargets t;
  t.x_mm = 1.0;
  auto m = rig.grbl->move_by(t, 100.0);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().kind, DeviceErrorKind::kPositionLost);
  ASSERT_TRUE(rig.grbl->unlock());
  EXPECT_TRUE(rig.grbl->position_lost());  // unlocking does not restore the position
  ASSERT_TRUE(rig.grbl->home());
  EXPECT_TRUE(rig.grbl->move_by(t, 100.0));
}

TEST(GrblController, EmergencyStopJustAfterAGreetingReturnsOnlyOnceTheResetIsHandled) {
  // A controller that greets every new connection (an Arduino reset by the port opening, the
  // simulator's servers): the greeting is still on its way when the reset goes out, and the
  // reset's own alarm and banner come 200 ms later.
  Rig rig;
  rig.connect();
  rig.fake->push(Chunk{kBanner});
  rig.fake->expect_byte(grbl_rt::kSoftReset,
                        {Chunk{"ALARM:3\r\n" + kBanner, std::chrono::milliseconds(200)}});
  rig.fake->expect_byte(grbl_rt::kStatusQuery, {"<Alarm|MPos:8.000,6.000,2.000|FS:0,0>\r\n"});
  auto s = rig.grbl->emergency_stop();
  ASSERT_TRUE(s) << s.error().describe();
  EXPECT_EQ(rig.fake->written_bytes(), std::string("\x18?", 2)) << "a status asked after the reset";
  EXPECT_EQ(rig.fake->pending_chunks(), 0u) << "the reset's own alarm and banner were read";
  EXPECT_GE(rig.fake->elapsed(), std::chrono::milliseconds(200));
  EXPECT_TRUE(rig.grbl->position_lost());
  // What follows is answered in turn: no stale banner or alarm is taken for a new reset.
  ASSERT_TRUE(rig.grbl->unlock());
}

TEST(GrblController, HomeWithHomingDisabledIsError5) {
  auto fake = make_grbl_fake();
  fake->on_line("$H", {"error:5\r\n"});
  Rig rig(std::move(fake));
  rig.connect();
  auto s = rig.grbl->home();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kDeviceError);
  EXPECT_EQ(s.error().code, 5);
}

TEST(GrblController, JogHoldResumeCancel) {
  auto fake = make_grbl_fake("stage", "<Idle|MPos:100.000,0.000,0.000|FS:0,0>\r\n");
  fake->expect_line("$J=G91 X-0.500 F300.000", {"error:15\r\n"});
  Rig rig(std::move(fake));
  rig.connect();
  AxisTargets d;
  d.x_mm = 1.0;
  ASSERT_TRUE(rig.grbl->jog(d, 300.0));
  EXPECT_EQ(rig.fake->written_lines().back(), "$J=G91 X1.000 F300.000");
  EXPECT_TRUE(rig.grbl->feed_hold());
  EXPECT_TRUE(rig.grbl->resume());
  EXPECT_TRUE(rig.grbl->jog_cancel());
  EXPECT_EQ(rig.fake->count_written_byte('!'), 1u);
  EXPECT_EQ(rig.fake->count_written_byte('~'), 1u);
  EXPECT_EQ(rig.fake->count_written_byte(grbl_rt::kJogCancel), 1u);
  // Beyond the travel: refused by the driver before GRBL sees it.
  AxisTargets back;
  back.x_mm = -150.0;
  auto lim = rig.grbl->jog(back, 300.0);
  ASSERT_FALSE(lim);
  EXPECT_EQ(lim.error().kind, DeviceErrorKind::kLimit);
  // GRBL's own refusal (error:15) is typed too.
  back.x_mm = -0.5;
  auto e15 = rig.grbl->jog(back, 300.0);
  ASSERT_FALSE(e15);
  EXPECT_EQ(e15.error().code, 15);
}

TEST(GrblController, WposReportsUseRememberedWco) {
  int n = 0;
  auto plain = std::make_unique<FakeTransport>("stage");
  plain->on_byte(grbl_rt::kSoftReset, {kBanner});
  plain->on_line("$$", {"$10=0\r\nok\r\n"});
  plain->responder([&n](const std::string& w, bool realtime) -> std::optional<FakeTransport::Reply> {
    if (!realtime || w != "?") return std::nullopt;
    return FakeTransport::Reply{++n == 1 ? "<Idle|WPos:1.000,2.000,3.000|FS:0,0|WCO:10.000,20.000,30.000>\r\n"
                                         : "<Idle|WPos:2.000,2.000,3.000|FS:0,0>\r\n"};
  });
  Rig rig(std::move(plain));
  rig.connect();
  auto p = rig.grbl->position_mm();
  ASSERT_TRUE(p) << p.error().describe();
  EXPECT_DOUBLE_EQ((*p)[0], 12.0);
  EXPECT_DOUBLE_EQ((*p)[2], 33.0);
}

TEST(GrblController, WposWithoutAnyWcoIsProtocolError) {
  Rig rig(make_grbl_fake("stage", "<Idle|WPos:1.000,2.000,3.000|FS:0,0>\r\n"));
  auto s = rig.grbl->connect();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kProtocol);
}

TEST(GrblController, DisconnectDuringWaitIsTyped) {
  auto fake = make_grbl_fake();
  fake->expect_line("G4 P0", {Chunk::drop(10ms)});
  Rig rig(std::move(fake));
  rig.connect();
  AxisTargets t;
  t.x_mm = 1.0;
  auto s = rig.grbl->move_to(t, 100.0);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kDisconnected);
  EXPECT_EQ(s.error().device, "stage");
}

TEST(GrblController, UnexpectedResetMidCommand) {
  auto fake = make_grbl_fake();
  fake->expect_line("G4 P0", {kBanner});
  Rig rig(std::move(fake));
  rig.connect();
  auto s = rig.grbl->wait_until_idle(1s);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kProtocol);
  EXPECT_TRUE(rig.grbl->position_lost());
}

TEST(GrblController, NoReplyIsTimeoutNamingTheLine) {
  auto fake = make_grbl_fake();
  fake->expect_line("$I", {});
  Rig rig(std::move(fake));
  rig.connect();
  auto s = rig.grbl->send_command("$I", 300ms);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kTimeout);
  EXPECT_THAT(s.error().describe(), HasSubstr("stage: timeout: no reply to '$I'")) << s.error().describe();
  EXPECT_THROW((void)rig.grbl->send_command(std::string(90, 'G')), std::invalid_argument);
}

}  // namespace
}  // namespace palp::devices::grbl
