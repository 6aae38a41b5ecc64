#pragma once
// The load-cell board's line protocol (HX711-style, 3 channels; team contract):
//   "1023,-17,2048"        one reading: three signed decimal raw counts, commas,
//                          optional spaces/tabs around them
//   "# palpate-hx711x3 1.0 rate=80"   informational
// Pure functions; fuzzed by tests/fuzz/fuzz_load_cell_line.cpp.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace palp::devices {

using RawCounts = std::array<std::int32_t, 3>;

enum class LoadCellLineKind { kReading, kInfo, kInvalid };

struct LoadCellLine {
  LoadCellLineKind kind = LoadCellLineKind::kInvalid;
  RawCounts counts{0, 0, 0};  // kReading
  std::string_view text;      // kInfo: after "#" (trimmed); kInvalid: the line
};

// Never throws. Values outside int32 or with junk are kInvalid.
LoadCellLine parse_load_cell_line(std::string_view line);

// "rate=80" from an info line, if present.
std::optional<double> parse_load_cell_rate_hz(std::string_view info);

// Formats a reading as the board does: "a,b,c\r\n" (for simulated boards).
std::string format_load_cell_line(const RawCounts& counts);

}  // namespace palp::devices
