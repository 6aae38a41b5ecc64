// What the controller does on its own (an ALARM:N, a reset banner) ends the call that meets it,
// through the link's one place for it (GrblLink::take_interruption): one test per way through
// it, at each moment a call can meet it.
#include <gtest/gtest.h>

#include "palp/devices/grbl/grbl_controller.hpp"
#include "test_grbl_fake.hpp"

namespace palp::devices::grbl {
namespace {

using namespace std::chrono_literals;
using testing::kBanner;
using testing::kIdleReport;
using testing::make_grbl_fake;
using Chunk = FakeTransport::Chunk;

struct Rig {
  FakeTransport* fake = nullptr;
  std::shared_ptr<ManualClock> clock = std::make_shared<ManualClock>();
  std::unique_ptr<GrblController> grbl;

  explicit Rig(std::unique_ptr<FakeTransport> f, const GrblControllerOptions& o = {}) {
    fake = f.get();
    grbl = std::make_unique<GrblController>(std::move(f), clock, o);
  }
  void connect() {
    auto s = grbl->connect();
    ASSERT_TRUE(s) << s.error().describe();
    fake->clear_written();
  }
};

bool wrote_a_move(const FakeTransport& fake) {
  for (const auto& line : fake.written_lines())
    if (line.find("G1") != std::string::npos) return true;
  return false;
}

// Before sending: an alarm pushed while nothing was asked (a soft limit tripped by a jog from
// the pendant, say) is seen by a status poll; the next move is refused unsent, with its code,
// and only once.
TEST(GrblInterruption, AnAlarmWhileIdleRefusesTheNextMoveUnsentOnce) {
  Rig rig(make_grbl_fake());
  rig.connect();
  rig.fake->push("ALARM:2\r\n");
  ASSERT_TRUE(rig.grbl->status());
  AxisTargets t;
  t.x_mm = 10.0;
  auto s = rig.grbl->move_to(t, 600.0);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kAlarm);
  EXPECT_EQ(s.error().code, 2);
  EXPECT_NE(s.error().describe().find("not sent"), std::string::npos) << s.error().describe();
  EXPECT_FALSE(wrote_a_move(*rig.fake));
  EXPECT_FALSE(rig.grbl->position_lost());  // ALARM:2 keeps the position
  // Reported once: the controller, unlocked by the operator, takes the next move.
  EXPECT_TRUE(rig.grbl->move_to(t, 600.0));
}

// Awaiting an answer: an alarm while the move's dwell is outstanding ends the move at once,
// and what GRBL still says about the flushed lines is dropped, so the next command is paired
// with its own answer.
TEST(GrblInterruption, AnAlarmDuringADwellSyncedMoveDropsTheFlushedAnswers) {
  auto fake = make_grbl_fake();
  fake->expect_line("G4 P0", {Chunk{"ALARM:2\r\nok\r\n", 200ms}});
  fake->expect_line("$I", {"error:3\r\n"});
  Rig rig(std::move(fake));
  rig.connect();
  AxisTargets t;
  t.x_mm = 50.0;
  auto s = rig.grbl->move_to(t, 600.0);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kAlarm);
  EXPECT_EQ(s.error().code, 2);
  EXPECT_NE(s.error().describe().find("while waiting for"), std::string::npos) << s.error().describe();
  auto next = rig.grbl->send_command("$I");
  ASSERT_FALSE(next);  // the stale ok was not taken for the answer to $I
  EXPECT_EQ(next.error().kind, DeviceErrorKind::kDeviceError);
  EXPECT_EQ(next.error().code, 3);
}

// Following motion: in polling sync the move's line was answered long ago; an alarm seen in a
// progress poll ends the move with its code.
TEST(GrblInterruption, AnAlarmDuringAPolledMoveEndsIt) {
  auto fake = make_grbl_fake();
  fake->expect_byte(grbl_rt::kStatusQuery, {kIdleReport});  // connect
  fake->expect_byte(grbl_rt::kStatusQuery, {kIdleReport});  // the move's start
  fake->expect_byte(grbl_rt::kStatusQuery, {"<Run|MPos:1.000,0.000,0.000|FS:600,0>\r\n"});
  fake->expect_byte(grbl_rt::kStatusQuery, {"ALARM:2\r\n<Alarm|MPos:2.000,0.000,0.000|FS:0,0>\r\n"});
  GrblControllerOptions o;
  o.sync = SyncMode::kPoll;
  Rig rig(std::move(fake), o);
  rig.connect();
  AxisTargets t;
  t.x_mm = 10.0;
  auto s = rig.grbl->move_to(t, 600.0);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kAlarm);
  EXPECT_EQ(s.error().code, 2);
  EXPECT_NE(s.error().describe().find("during motion"), std::string::npos) << s.error().describe();
}

// Awaiting answers while streaming: a reset banner between the answers means the lines after
// it were flushed; the stream ends at once with the position lost instead of pairing a later
// ok with a line that never ran.
TEST(GrblInterruption, AResetBannerMidStreamEndsItWithThePositionLost) {
  auto fake = make_grbl_fake();
  fake->expect_line("G91 G1 X0.200 F500.000", {kBanner});
  Rig rig(std::move(fake));
  rig.connect();
  const std::vector<std::string> lines = {"G91 G1 X0.100 F500.000", "G91 G1 X0.200 F500.000",
                                          "G91 G1 X0.300 F500.000"};
  auto s = rig.grbl->stream(lines, 1s);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().kind, DeviceErrorKind::kProtocol);
  EXPECT_NE(s.error().describe().find("reset unexpectedly while streaming"), std::string::npos)
      << s.error().describe();
  EXPECT_TRUE(rig.grbl->position_lost());
}

}  // namespace
}  // namespace palp::devices::grbl
