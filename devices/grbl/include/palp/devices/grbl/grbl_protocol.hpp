#pragma once
// GRBL 1.1 host protocol: classification of every incoming line, the status report,
// the `$$` settings dump, and the error:N / ALARM:N tables (gnea/grbl 1.1h report.h and
// doc/markdown/interface.md). Pure functions, no I/O:
// the fuzz target tests/fuzz/fuzz_grbl_line.cpp drives them with arbitrary bytes.

#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "palp/devices/device_error.hpp"

namespace palp::devices::grbl {

using AxisValues = std::array<double, 3>;  // X, Y, Z

enum class GrblLineKind {
  kOk,           // "ok": answers one command
  kError,        // "error:N": answers one command (code = N)
  kAlarm,        // "ALARM:N" push (code = N)
  kStatus,       // "<...>" status report push
  kBanner,       // "Grbl 1.1h ['$' for help]" after power-up and every reset
  kMessage,      // "[MSG:...]"
  kGcodeState,   // "[GC:...]"
  kProbe,        // "[PRB:x,y,z:0|1]"
  kVersion,      // "[VER:...]"
  kOptions,      // "[OPT:...]"
  kHelp,         // "[HLP:...]"
  kEcho,         // "[echo:...]"
  kFeedback,     // any other "[...:...]" (G54..G92, TLO, ...)
  kSetting,      // "$N=value"
  kStartupEcho,  // ">...:ok" startup line executed
  kUnknown,      // anything else (tolerated, ignored by the driver)
};

struct GrblLine {
  GrblLineKind kind = GrblLineKind::kUnknown;
  int code = 0;           // error / alarm number; setting number for kSetting
  std::string_view body;  // text inside the brackets / after the prefix (views the input)
};

// Classifies one line (terminator already stripped). Never throws.
GrblLine classify_grbl_line(std::string_view line);
const char* to_string(GrblLineKind kind);

enum class GrblState { kIdle, kRun, kHold, kJog, kAlarm, kDoor, kCheck, kHome, kSleep };
const char* to_string(GrblState state);  // "Idle", "Run", ... (without substate)

struct GrblStatus {
  GrblState state = GrblState::kIdle;
  int substate = -1;                  // Hold:0/1, Door:0..3; -1 if absent
  std::optional<AxisValues> mpos_mm;  // as reported (one of mpos/wpos is always set)
  std::optional<AxisValues> wpos_mm;
  std::optional<AxisValues> wco_mm;   // only in the reports that carry WCO
  std::optional<int> planner_blocks;  // Bf:blocks,bytes
  std::optional<int> rx_bytes;
  std::optional<long> line_number;                  // Ln:
  std::string pins;                                 // Pn: (empty if absent)
  std::optional<std::array<int, 3>> overrides_pct;  // Ov:feed,rapid,spindle
  std::optional<double> feed_mm_per_min;            // FS: or F:
  std::optional<double> spindle_rpm;                // FS: second value
};

// Parses "<State|MPos:x,y,z|...>". Optional fields may come in any order or not at all;
// unknown fields are ignored (forward compatible), more than three axes are accepted
// (first three kept). kProtocol with a clear message for anything else, including a GRBL
// 0.9 report ("<Idle,MPos:...,WPos:...>", refused: "GRBL 0.9 status report; 1.1 required").
Expected<GrblStatus> parse_grbl_status(std::string_view line);

// Machine position from a report: MPos, or WPos + WCO (the report's or `last_wco_mm`).
// nullopt if the report has WPos but no WCO is known.
std::optional<AxisValues> machine_position_mm(const GrblStatus& status,
                                              const std::optional<AxisValues>& last_wco_mm);

// "$130=200.000" -> {130, 200.0}; nullopt if the line is not a numeric setting.
std::optional<std::pair<int, double>> parse_grbl_setting(std::string_view line);

// The settings a driver needs, from a `$$` dump (GRBL defaults if a line is missing).
struct GrblSettings {
  std::map<int, double> values;                         // every $N seen
  AxisValues max_travel_mm{200.0, 200.0, 200.0};        // $130..$132
  AxisValues max_rate_mm_per_min{500.0, 500.0, 500.0};  // $110..$112
  AxisValues acceleration_mm_per_s2{10.0, 10.0, 10.0};  // $120..$122
  int status_report_mask = 1;                           // $10 (bit 0 set: MPos reported)
  bool homing_enabled = false;                          // $22
  bool soft_limits = false;                             // $20

  void apply(int number, double value);  // updates values and the named fields
  bool has(int number) const { return values.count(number) != 0; }
};

// The numbers GRBL 1.1h answers with in "error:N" (report.h STATUS_*). 18 and 19 are unused.
enum class GrblError : int {
  kExpectedCommandLetter = 1,
  kBadNumberFormat = 2,
  kInvalidStatement = 3,
  kNegativeValue = 4,
  kSettingDisabled = 5,  // e.g. $H with homing disabled
  kSettingStepPulseMin = 6,
  kSettingReadFail = 7,  // EEPROM read failed at boot: defaults restored
  kIdleError = 8,        // '$' command that needs Idle
  kSystemGcLock = 9,     // G-code locked out during alarm or jog
  kSoftLimitError = 10,
  kOverflow = 11,  // line longer than the line buffer
  kMaxStepRateExceeded = 12,
  kCheckDoor = 13,
  kLineLengthExceeded = 14,
  kTravelExceeded = 15,  // jog target outside the travel
  kInvalidJogCommand = 16,
  kSettingDisabledLaser = 17,
  kGcodeUnsupportedCommand = 20,
  kGcodeModalGroupViolation = 21,
  kGcodeUndefinedFeedRate = 22,
  kGcodeCommandValueNotInteger = 23,
  kGcodeAxisCommandConflict = 24,
  kGcodeWordRepeated = 25,
  kGcodeNoAxisWords = 26,
  kGcodeInvalidLineNumber = 27,
  kGcodeValueWordMissing = 28,
  kGcodeUnsupportedCoordSys = 29,
  kGcodeG53InvalidMotionMode = 30,
  kGcodeAxisWordsExist = 31,
  kGcodeNoAxisWordsInPlane = 32,
  kGcodeInvalidTarget = 33,
  kGcodeArcRadiusError = 34,
  kGcodeNoOffsetsInPlane = 35,
  kGcodeUnusedWords = 36,
  kGcodeG43DynamicAxisError = 37,
  kGcodeMaxValueExceeded = 38,
};

// The numbers GRBL 1.1h pushes in "ALARM:N" (report.h ALARM_*).
enum class GrblAlarm : int {
  kHardLimit = 1,   // position likely lost
  kSoftLimit = 2,   // target outside the travel; position kept
  kAbortCycle = 3,  // reset while in motion; position likely lost
  kProbeFailInitial = 4,
  kProbeFailContact = 5,
  kHomingFailReset = 6,
  kHomingFailDoor = 7,
  kHomingFailPulloff = 8,
  kHomingFailApproach = 9,
  kHomingFailDualApproach = 10,
};

// The number on the wire: "error:N" / "ALARM:N".
constexpr int grbl_code(GrblError e) { return static_cast<int>(e); }
constexpr int grbl_code(GrblAlarm a) { return static_cast<int>(a); }

// "error:N" and "ALARM:N" as GRBL prints them (without the line end).
std::string format_grbl_error(int code);
std::string format_grbl_alarm(int code);

// Meanings of GRBL 1.1 error and alarm codes ("unknown error code" for others).
const char* grbl_error_meaning(int code);
const char* grbl_alarm_meaning(int code);

// kDeviceError with code N: "error:N (meaning) in reply to 'LINE'".
DeviceError grbl_error(int code, std::string device, std::string_view command);
// kAlarm with code N: "ALARM:N (meaning)" plus `context` if not empty.
DeviceError grbl_alarm(int code, std::string device, std::string_view context = {});

// Real-time command bytes.
namespace grbl_rt {
inline constexpr std::uint8_t kStatusQuery = '?';
inline constexpr std::uint8_t kFeedHold = '!';
inline constexpr std::uint8_t kCycleStart = '~';
inline constexpr std::uint8_t kSoftReset = 0x18;
inline constexpr std::uint8_t kSafetyDoor = 0x84;
inline constexpr std::uint8_t kJogCancel = 0x85;
}  // namespace grbl_rt

inline constexpr std::size_t kGrblRxBufferBytes = 127;  // usable serial receive buffer
inline constexpr std::size_t kGrblMaxLineLength = 80;

// Formats a coordinate for a G-code word: fixed 3 decimals, no "-0.000".
std::string format_grbl_number(double value);

}  // namespace palp::devices::grbl
