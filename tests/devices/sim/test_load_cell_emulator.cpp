// The load-cell board emulator: one line per elapsed sample period, the board's format,
// faults.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "palp/core/config_error.hpp"
#include "palp/devices/load_cell_protocol.hpp"
#include "palp/devices/sim/load_cell_emulator.hpp"

namespace palp::devices::sim {
namespace {

using ::testing::HasSubstr;

std::vector<std::string> lines_of(const std::string& bytes) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t p = bytes.find("\r\n"); p != std::string::npos; p = bytes.find("\r\n", start)) {
    out.push_back(bytes.substr(start, p - start));
    start = p + 2;
  }
  EXPECT_EQ(start, bytes.size()) << "output does not end with CRLF";
  return out;
}

struct Rig {
  Rig() : world(WorldConfig{}), emu(world) {}
  std::vector<std::string> after(int periods) {
    world.clock()->sleep_for(periods * emu.period());
    emu.advance();
    return lines_of(emu.take_output());
  }
  World world;
  LoadCellEmulator emu;
};

TEST(SimLoadCellEmulator, InfoLineThenOneReadingPerPeriod) {
  Rig rig;
  rig.emu.connect();
  const auto greeting = lines_of(rig.emu.take_output());
  ASSERT_EQ(greeting.size(), 2u);
  EXPECT_EQ(greeting[0], "# palpate-hx711x3 1.0 rate=80");
  EXPECT_EQ(parse_load_cell_line(greeting[1]).kind, LoadCellLineKind::kReading);
  EXPECT_EQ(rig.emu.period(), std::chrono::microseconds(12500));
  rig.emu.advance();
  EXPECT_FALSE(rig.emu.has_output());
  EXPECT_EQ(rig.after(1).size(), 1u);
  const auto three = rig.after(3);
  ASSERT_EQ(three.size(), 3u);
  for (const auto& l : three) {
    const auto p = parse_load_cell_line(l);
    ASSERT_EQ(p.kind, LoadCellLineKind::kReading) << l;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(p.counts[static_cast<std::size_t>(i)], 200, 30) << l;
  }
  ASSERT_TRUE(rig.emu.next_event().has_value());
  EXPECT_EQ(*rig.emu.next_event(), 5 * rig.emu.period());
  rig.emu.receive("anything\n");  // the board ignores what it is sent
  EXPECT_FALSE(rig.emu.has_output());
}

TEST(SimLoadCellEmulator, ReadingsAreTheWorldsSamples) {
  Rig rig;
  rig.emu.connect();
  rig.emu.take_output();
  const auto l = rig.after(1);
  ASSERT_EQ(l.size(), 1u);
  const auto expected = rig.world.load_cell_sample(1).counts;  // sample k at k * period
  EXPECT_EQ(l[0],
            format_load_cell_line(RawCounts{expected[0], expected[1], expected[2]}).substr(0, l[0].size()));
}

TEST(SimLoadCellEmulator, LongJumpKeepsOnlyTheNewestBacklog) {
  Rig rig;
  rig.emu.connect();
  rig.emu.take_output();
  EXPECT_EQ(rig.after(1000).size(), static_cast<std::size_t>(LoadCellEmulator::kMaxBacklog));
  EXPECT_EQ(rig.after(2).size(), 2u);
}

TEST(SimLoadCellEmulator, SilentDropGarbageFaults) {
  Rig rig;
  LoadCellFaults f;
  f.silent_after_lines = 3;
  rig.emu.set_faults(f);
  rig.emu.connect();
  EXPECT_EQ(lines_of(rig.emu.take_output()).size(), 2u);  // info + first reading
  EXPECT_EQ(rig.after(5).size(), 2u);
  EXPECT_TRUE(rig.after(5).empty());
  EXPECT_FALSE(rig.emu.next_event().has_value());

  LoadCellFaults g;
  g.garbage_every_lines = 2;
  g.garbage = "@@\r\n";
  g.drop_after_lines = 4;
  rig.emu.set_faults(g);
  rig.emu.connect();
  rig.emu.take_output();  // info + reading 1
  const auto l = rig.after(10);
  ASSERT_EQ(l.size(), 4u);  // reading 2, garbage, readings 3 and 4, then the drop
  EXPECT_THAT(l[0], ::testing::Not(HasSubstr("@")));
  EXPECT_EQ(l[1], "@@");
  EXPECT_TRUE(rig.emu.take_disconnect_request());
}

TEST(SimLoadCellEmulator, StuckAndSaturatedCells) {
  Rig rig;
  LoadCellFaults f;
  f.saturated_channel = 2;
  rig.emu.set_faults(f);
  rig.emu.connect();
  rig.emu.take_output();
  for (const auto& l : rig.after(3)) {
    const auto p = parse_load_cell_line(l);
    EXPECT_EQ(p.counts[1], 2047) << l;  // 12-bit ADC's upper end
    EXPECT_LT(p.counts[0], 2047) << l;
  }
  LoadCellFaults s;
  s.stuck = true;
  rig.emu.set_faults(s);
  const auto l = rig.after(4);
  ASSERT_EQ(l.size(), 4u);
  for (const auto& x : l) EXPECT_EQ(x, l[0]);
  rig.emu.set_faults(LoadCellFaults{});
  const auto free = rig.after(6);
  bool differs = false;
  for (const auto& x : free) differs |= x != free[0];
  EXPECT_TRUE(differs);
}

TEST(SimLoadCellEmulator, FaultTableFromToml) {
  const auto table = toml::parse(R"(
    [stage]
    error_match = "^G1"
    error_code = 24
    response_delay_ms = 30
    alarm_on_move = 2
    [loadcells]
    stuck = true
    saturated_channel = 3
    silent_after_lines = 7
  )");
  const FaultConfig c = fault_config_from_toml(table);
  EXPECT_TRUE(c.stage.error_match.matches("G1 X1"));
  EXPECT_FALSE(c.stage.error_match.matches("G0 G1"));
  EXPECT_EQ(c.stage.error_code, 24);
  EXPECT_EQ(c.stage.response_delay, std::chrono::milliseconds(30));
  EXPECT_EQ(c.stage.alarm_on_move, 2u);
  EXPECT_FALSE(c.actuators.any());
  EXPECT_TRUE(c.loadcells.stuck);
  EXPECT_EQ(c.loadcells.saturated_channel, 3);
  EXPECT_EQ(c.loadcells.silent_after_lines, 7u);
  EXPECT_THROW(fault_config_from_toml(toml::parse("[stage]\nnope = 1\n")), core::ConfigError);
  EXPECT_THROW(fault_config_from_toml(toml::parse("[loadcells]\nsaturated_channel = 4\n")),
               core::ConfigError);
  EXPECT_THROW(fault_config_from_toml(toml::parse("[stage]\nerror_match = \"(\"\n")), core::ConfigError);
  EXPECT_THROW(fault_config_from_toml(toml::parse("[printer]\n")), core::ConfigError);
}

}  // namespace
}  // namespace palp::devices::sim
