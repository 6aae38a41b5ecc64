#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/devices/grbl/grbl_protocol.hpp"

namespace palp::devices::grbl {
namespace {

using ::testing::HasSubstr;

struct Case {
  const char* line;
  GrblLineKind kind;
  int code;
  const char* body;
};

TEST(GrblClassify, EveryResponseAndPushKind) {
  const Case cases[] = {
      {"ok", GrblLineKind::kOk, 0, "ok"},
      {"error:9", GrblLineKind::kError, 9, "9"},
      {"error:20", GrblLineKind::kError, 20, "20"},
      {"error: Expected command letter", GrblLineKind::kError, -1, " Expected command letter"},
      {"ALARM:1", GrblLineKind::kAlarm, 1, "1"},
      {"<Idle|MPos:0.000,0.000,0.000|FS:0,0>", GrblLineKind::kStatus, 0,
       "Idle|MPos:0.000,0.000,0.000|FS:0,0"},
      {"Grbl 1.1h ['$' for help]", GrblLineKind::kBanner, 0, "1.1h ['$' for help]"},
      {"[MSG:'$H'|'$X' to unlock]", GrblLineKind::kMessage, 0, "'$H'|'$X' to unlock"},
      {"[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]", GrblLineKind::kGcodeState, 0,
       "G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0"},
      {"[PRB:0.000,0.000,1.492:1]", GrblLineKind::kProbe, 0, "0.000,0.000,1.492:1"},
      {"[VER:1.1h.20190830:]", GrblLineKind::kVersion, 0, "1.1h.20190830:"},
      {"[OPT:V,15,128]", GrblLineKind::kOptions, 0, "V,15,128"},
      {"[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]", GrblLineKind::kHelp, 0,
       "$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x"},
      {"[echo:G1X0.0F100]", GrblLineKind::kEcho, 0, "G1X0.0F100"},
      {"[G54:0.000,0.000,0.000]", GrblLineKind::kFeedback, 0, "0.000,0.000,0.000"},
      {"[TLO:0.000]", GrblLineKind::kFeedback, 0, "0.000"},
      {"$130=200.000", GrblLineKind::kSetting, 130, "200.000"},
      {">G20G54G17:ok", GrblLineKind::kStartupEcho, 0, "G20G54G17"},
      {"Hello world", GrblLineKind::kUnknown, 0, "Hello world"},
      {"<Idle", GrblLineKind::kUnknown, 0, "<Idle"},
      {"[noclose", GrblLineKind::kUnknown, 0, "[noclose"},
  };
  for (const auto& c : cases) {
    const GrblLine l = classify_grbl_line(c.line);
    EXPECT_EQ(l.kind, c.kind) << c.line << " -> " << to_string(l.kind);
    EXPECT_EQ(l.code, c.code) << c.line;
    EXPECT_EQ(l.body, c.body) << c.line;
  }
}

TEST(GrblStatus, MposWithOptionalFieldsInAnyOrder) {
  auto s = parse_grbl_status(
      "<Run|MPos:10.500,-2.000,0.125|Ov:100,50,120|Bf:15,127|FS:600,0|Pn:XZP|Ln:42|WCO:1.000,2.000,3.000>");
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->state, GrblState::kRun);
  ASSERT_TRUE(s->mpos_mm);
  EXPECT_DOUBLE_EQ((*s->mpos_mm)[0], 10.5);
  EXPECT_DOUBLE_EQ((*s->mpos_mm)[1], -2.0);
  EXPECT_DOUBLE_EQ((*s->mpos_mm)[2], 0.125);
  EXPECT_FALSE(s->wpos_mm);
  ASSERT_TRUE(s->wco_mm);
  EXPECT_DOUBLE_EQ((*s->wco_mm)[2], 3.0);
  EXPECT_EQ(*s->planner_blocks, 15);
  EXPECT_EQ(*s->rx_bytes, 127);
  EXPECT_EQ(*s->line_number, 42);
  EXPECT_EQ(s->pins, "XZP");
  EXPECT_EQ((*s->overrides_pct)[1], 50);
  EXPECT_DOUBLE_EQ(*s->feed_mm_per_min, 600.0);
  EXPECT_DOUBLE_EQ(*s->spindle_rpm, 0.0);
}

TEST(GrblStatus, WposResolvedWithRememberedWco) {
  auto s = parse_grbl_status("<Hold:1|WPos:5.000,5.000,5.000|F:300>");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state, GrblState::kHold);
  EXPECT_EQ(s->substate, 1);
  EXPECT_DOUBLE_EQ(*s->feed_mm_per_min, 300.0);
  EXPECT_FALSE(machine_position_mm(*s, std::nullopt));
  const auto m = machine_position_mm(*s, AxisValues{1.0, -1.0, 0.5});
  ASSERT_TRUE(m);
  EXPECT_DOUBLE_EQ((*m)[0], 6.0);  // MPos = WPos + WCO
  EXPECT_DOUBLE_EQ((*m)[1], 4.0);
  EXPECT_DOUBLE_EQ((*m)[2], 5.5);
}

TEST(GrblStatus, AllStatesAndFourAxes) {
  for (const char* st : {"Idle", "Run", "Hold:0", "Jog", "Alarm", "Door:3", "Check", "Home", "Sleep"}) {
    auto s = parse_grbl_status(std::string("<") + st + "|MPos:0,0,0>");
    ASSERT_TRUE(s) << st;
    EXPECT_EQ(std::string(st).substr(0, std::string(st).find(':')), to_string(s->state));
  }
  auto four = parse_grbl_status("<Idle|MPos:1,2,3,4|FS:0,0>");
  ASSERT_TRUE(four);
  EXPECT_DOUBLE_EQ((*four->mpos_mm)[2], 3.0);
}

TEST(GrblStatus, RefusesGrbl09AndMalformedReports) {
  auto old = parse_grbl_status("<Idle,MPos:0.000,0.000,0.000,WPos:0.000,0.000,0.000>");
  ASSERT_FALSE(old);
  EXPECT_EQ(old.error().kind, DeviceErrorKind::kProtocol);
  EXPECT_THAT(old.error().message, HasSubstr("0.9"));
  for (const char* bad :
       {"<Idle>", "<Dancing|MPos:0,0,0>", "<Idle|MPos:0,0>", "<Idle|MPos:a,b,c>", "<Idle|MPos:nan,0,0>",
        "<Idle|MPos:0,0,0|Bf:x>", "<Hold:x|MPos:0,0,0>", "Idle|MPos:0,0,0", "<Idle|WCO:0,0,0>",
        "<Idle|MPos:0,0,0|FS:1>", "<Idle|MPos:0,0,0|junk>"}) {
    auto s = parse_grbl_status(bad);
    EXPECT_FALSE(s) << bad;
    if (!s) {
      EXPECT_EQ(s.error().kind, DeviceErrorKind::kProtocol);
    }
  }
}

TEST(GrblSettings, ParsesDumpLines) {
  GrblSettings s;
  for (const char* l :
       {"$10=0", "$22=1", "$20=1", "$110=800.000", "$121=30.5", "$132=45.000 (z max travel, mm)"}) {
    auto p = parse_grbl_setting(l);
    ASSERT_TRUE(p) << l;
    s.apply(p->first, p->second);
  }
  EXPECT_EQ(s.status_report_mask, 0);
  EXPECT_TRUE(s.homing_enabled);
  EXPECT_TRUE(s.soft_limits);
  EXPECT_DOUBLE_EQ(s.max_rate_mm_per_min[0], 800.0);
  EXPECT_DOUBLE_EQ(s.acceleration_mm_per_s2[1], 30.5);
  EXPECT_DOUBLE_EQ(s.max_travel_mm[2], 45.0);
  EXPECT_TRUE(s.has(110));
  EXPECT_FALSE(parse_grbl_setting("$N0=G20"));
  EXPECT_FALSE(parse_grbl_setting("$130=abc"));
  EXPECT_FALSE(parse_grbl_setting("ok"));
}

TEST(GrblCodes, ErrorsAndAlarmsCarryCodeAndMeaning) {
  const DeviceError e = grbl_error(9, "stage", "G1 X1 F100");
  EXPECT_EQ(e.kind, DeviceErrorKind::kDeviceError);
  EXPECT_EQ(e.code, 9);
  EXPECT_THAT(e.message, HasSubstr("locked out during alarm"));
  EXPECT_THAT(e.message, HasSubstr("'G1 X1 F100'"));
  const DeviceError a = grbl_alarm(1, "stage");
  EXPECT_EQ(a.kind, DeviceErrorKind::kAlarm);
  EXPECT_EQ(a.code, 1);
  EXPECT_THAT(a.describe(), HasSubstr("hard limit"));
  EXPECT_STREQ(grbl_error_meaning(15), "jog target exceeds machine travel; command ignored");
  EXPECT_STREQ(grbl_error_meaning(999), "unknown error code");
  EXPECT_THAT(std::string(grbl_alarm_meaning(3)), HasSubstr("reset while in motion"));
  for (int c = 1; c <= 38; ++c)
    if (c < 18 || c > 19) {
      EXPECT_STRNE(grbl_error_meaning(c), "unknown error code") << c;
    }
  for (int c = 1; c <= 10; ++c) EXPECT_STRNE(grbl_alarm_meaning(c), "unknown alarm code") << c;
}

TEST(GrblFormat, ThreeDecimalsNoNegativeZero) {
  EXPECT_EQ(format_grbl_number(1.23456), "1.235");
  EXPECT_EQ(format_grbl_number(-0.0001), "0.000");
  EXPECT_EQ(format_grbl_number(-12.5), "-12.500");
}

}  // namespace
}  // namespace palp::devices::grbl
