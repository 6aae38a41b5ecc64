#include "palp/devices/grbl/grbl_protocol.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace palp::devices::grbl {
namespace {

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

bool parse_int(std::string_view s, long& out) {
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end;
}

bool parse_double(std::string_view s, double& out) {
  if (s.empty() || s.size() > 64) return false;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out, std::chars_format::fixed);
  return ec == std::errc() && p == end && std::isfinite(out);
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  while (true) {
    const auto pos = s.find(sep);
    parts.push_back(s.substr(0, pos));
    if (pos == std::string_view::npos) break;
    s.remove_prefix(pos + 1);
  }
  return parts;
}

bool parse_axes(std::string_view s, AxisValues& out) {
  const auto parts = split(s, ',');
  if (parts.size() < 3 || parts.size() > 6) return false;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    double v = 0;
    if (!parse_double(parts[i], v)) return false;
    if (i < 3) out[i] = v;
  }
  return true;
}

template <std::size_t N>
bool parse_ints(std::string_view s, std::array<long, N>& out, std::size_t min_count) {
  const auto parts = split(s, ',');
  if (parts.size() < min_count || parts.size() > N) return false;
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (!parse_int(parts[i], out[i])) return false;
  return true;
}

DeviceError protocol(std::string_view line, const std::string& why) {
  std::string shown(line.substr(0, 120));
  return make_error(DeviceErrorKind::kProtocol, "", why + ": '" + shown + "'");
}

}  // namespace

const char* to_string(GrblLineKind kind) {
  switch (kind) {
    case GrblLineKind::kOk: return "ok";
    case GrblLineKind::kError: return "error";
    case GrblLineKind::kAlarm: return "alarm";
    case GrblLineKind::kStatus: return "status";
    case GrblLineKind::kBanner: return "banner";
    case GrblLineKind::kMessage: return "message";
    case GrblLineKind::kGcodeState: return "gcode-state";
    case GrblLineKind::kProbe: return "probe";
    case GrblLineKind::kVersion: return "version";
    case GrblLineKind::kOptions: return "options";
    case GrblLineKind::kHelp: return "help";
    case GrblLineKind::kEcho: return "echo";
    case GrblLineKind::kFeedback: return "feedback";
    case GrblLineKind::kSetting: return "setting";
    case GrblLineKind::kStartupEcho: return "startup-echo";
    case GrblLineKind::kUnknown: return "unknown";
  }
  return "unknown";
}

GrblLine classify_grbl_line(std::string_view line) {
  // Tolerate stray spaces around the line (some USB bridges pad).
  while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
  while (!line.empty() && (line.back() == ' ' || line.back() == '\t' || line.back() == '\r'))
    line.remove_suffix(1);
  GrblLine out;
  out.body = line;
  if (line == "ok") {
    out.kind = GrblLineKind::kOk;
    return out;
  }
  if (starts_with(line, "error:")) {
    out.kind = GrblLineKind::kError;
    out.body = line.substr(6);
    long n = 0;
    out.code = parse_int(out.body, n) && n >= 0 && n < 1000 ? static_cast<int>(n) : -1;
    return out;
  }
  if (starts_with(line, "ALARM:")) {
    out.kind = GrblLineKind::kAlarm;
    out.body = line.substr(6);
    long n = 0;
    out.code = parse_int(out.body, n) && n >= 0 && n < 1000 ? static_cast<int>(n) : -1;
    return out;
  }
  if (line.size() >= 2 && line.front() == '<' && line.back() == '>') {
    out.kind = GrblLineKind::kStatus;
    out.body = line.substr(1, line.size() - 2);
    return out;
  }
  if (starts_with(line, "Grbl ")) {
    out.kind = GrblLineKind::kBanner;
    out.body = line.substr(5);
    return out;
  }
  if (line.size() >= 2 && line.front() == '[' && line.back() == ']') {
    const std::string_view inner = line.substr(1, line.size() - 2);
    const auto colon = inner.find(':');
    const std::string_view tag = inner.substr(0, colon);
    out.body = colon == std::string_view::npos ? inner : inner.substr(colon + 1);
    if (tag == "MSG")
      out.kind = GrblLineKind::kMessage;
    else if (tag == "GC")
      out.kind = GrblLineKind::kGcodeState;
    else if (tag == "PRB")
      out.kind = GrblLineKind::kProbe;
    else if (tag == "VER")
      out.kind = GrblLineKind::kVersion;
    else if (tag == "OPT")
      out.kind = GrblLineKind::kOptions;
    else if (tag == "HLP")
      out.kind = GrblLineKind::kHelp;
    else if (tag == "echo")
      out.kind = GrblLineKind::kEcho;
    else if (colon != std::string_view::npos)
      out.kind = GrblLineKind::kFeedback;
    else
      out.body = line;
    return out;
  }
  if (line.size() >= 3 && line.front() == '$') {
    const auto eq = line.find('=');
    long n = 0;
    if (eq != std::string_view::npos && parse_int(line.substr(1, eq - 1), n) && n >= 0 && n < 100000) {
      out.kind = GrblLineKind::kSetting;
      out.code = static_cast<int>(n);
      out.body = line.substr(eq + 1);
      return out;
    }
  }
  if (line.size() >= 4 && line.front() == '>' && line.substr(line.size() - 3) == ":ok") {
    out.kind = GrblLineKind::kStartupEcho;
    out.body = line.substr(1, line.size() - 4);
    return out;
  }
  return out;
}

const char* to_string(GrblState state) {
  switch (state) {
    case GrblState::kIdle: return "Idle";
    case GrblState::kRun: return "Run";
    case GrblState::kHold: return "Hold";
    case GrblState::kJog: return "Jog";
    case GrblState::kAlarm: return "Alarm";
    case GrblState::kDoor: return "Door";
    case GrblState::kCheck: return "Check";
    case GrblState::kHome: return "Home";
    case GrblState::kSleep: return "Sleep";
  }
  return "Unknown";
}

Expected<GrblStatus> parse_grbl_status(std::string_view line) {
  if (line.size() < 2 || line.front() != '<' || line.back() != '>')
    return protocol(line, "not a status report");
  const std::string_view body = line.substr(1, line.size() - 2);
  if (body.find('|') == std::string_view::npos) {
    if (body.find(',') != std::string_view::npos && body.find("Pos:") != std::string_view::npos)
      return protocol(line, "GRBL 0.9 status report; GRBL 1.1 required");
  }
  const auto fields = split(body, '|');
  GrblStatus st;
  // State[:sub]
  const std::string_view state_field = fields[0];
  const auto colon = state_field.find(':');
  const std::string_view name = state_field.substr(0, colon);
  if (name == "Idle")
    st.state = GrblState::kIdle;
  else if (name == "Run")
    st.state = GrblState::kRun;
  else if (name == "Hold")
    st.state = GrblState::kHold;
  else if (name == "Jog")
    st.state = GrblState::kJog;
  else if (name == "Alarm")
    st.state = GrblState::kAlarm;
  else if (name == "Door")
    st.state = GrblState::kDoor;
  else if (name == "Check")
    st.state = GrblState::kCheck;
  else if (name == "Home")
    st.state = GrblState::kHome;
  else if (name == "Sleep")
    st.state = GrblState::kSleep;
  else
    return protocol(line, "unknown machine state '" + std::string(name.substr(0, 20)) + "'");
  if (colon != std::string_view::npos) {
    long sub = 0;
    if (!parse_int(state_field.substr(colon + 1), sub) || sub < 0 || sub > 9)
      return protocol(line, "bad substate");
    st.substate = static_cast<int>(sub);
  }
  for (std::size_t i = 1; i < fields.size(); ++i) {
    const std::string_view f = fields[i];
    const auto c = f.find(':');
    if (c == std::string_view::npos) return protocol(line, "status field without ':'");
    const std::string_view key = f.substr(0, c);
    const std::string_view value = f.substr(c + 1);
    AxisValues axes{};
    if (key == "MPos" || key == "WPos" || key == "WCO") {
      if (!parse_axes(value, axes)) return protocol(line, "bad " + std::string(key) + " values");
      (key == "MPos" ? st.mpos_mm : key == "WPos" ? st.wpos_mm : st.wco_mm) = axes;
    } else if (key == "Bf") {
      std::array<long, 2> v{};
      if (!parse_ints(value, v, 2)) return protocol(line, "bad Bf values");
      st.planner_blocks = static_cast<int>(v[0]);
      st.rx_bytes = static_cast<int>(v[1]);
    } else if (key == "Ln") {
      long n = 0;
      if (!parse_int(value, n)) return protocol(line, "bad Ln value");
      st.line_number = n;
    } else if (key == "Pn") {
      st.pins = std::string(value);
    } else if (key == "Ov") {
      std::array<long, 3> v{};
      if (!parse_ints(value, v, 3)) return protocol(line, "bad Ov values");
      st.overrides_pct =
          std::array<int, 3>{static_cast<int>(v[0]), static_cast<int>(v[1]), static_cast<int>(v[2])};
    } else if (key == "FS") {
      const auto parts = split(value, ',');
      double feed = 0, speed = 0;
      if (parts.size() != 2 || !parse_double(parts[0], feed) || !parse_double(parts[1], speed))
        return protocol(line, "bad FS values");
      st.feed_mm_per_min = feed;
      st.spindle_rpm = speed;
    } else if (key == "F") {
      double feed = 0;
      if (!parse_double(value, feed)) return protocol(line, "bad F value");
      st.feed_mm_per_min = feed;
    }
    // Other fields (A: accessories, future ones) are ignored on purpose.
  }
  if (!st.mpos_mm && !st.wpos_mm) return protocol(line, "status report without MPos or WPos");
  return st;
}

std::optional<AxisValues> machine_position_mm(const GrblStatus& status,
                                              const std::optional<AxisValues>& last_wco_mm) {
  if (status.mpos_mm) return status.mpos_mm;
  const auto& wco = status.wco_mm ? status.wco_mm : last_wco_mm;
  if (!status.wpos_mm || !wco) return std::nullopt;
  AxisValues m{};
  for (int i = 0; i < 3; ++i) m[i] = (*status.wpos_mm)[i] + (*wco)[i];  // WPos = MPos - WCO
  return m;
}

std::optional<std::pair<int, double>> parse_grbl_setting(std::string_view line) {
  const GrblLine l = classify_grbl_line(line);
  if (l.kind != GrblLineKind::kSetting) return std::nullopt;
  // Some forks append a comment: "$130=200.000 (x max travel, mm)".
  std::string_view value = l.body.substr(0, l.body.find(' '));
  double v = 0;
  if (!parse_double(value, v)) return std::nullopt;
  return std::make_pair(l.code, v);
}

void GrblSettings::apply(int number, double value) {
  values[number] = value;
  if (number >= 130 && number <= 132)
    max_travel_mm[number - 130] = value;
  else if (number >= 110 && number <= 112)
    max_rate_mm_per_min[number - 110] = value;
  else if (number >= 120 && number <= 122)
    acceleration_mm_per_s2[number - 120] = value;
  else if (number == 10)
    status_report_mask = static_cast<int>(value);
  else if (number == 22)
    homing_enabled = value != 0.0;
  else if (number == 20)
    soft_limits = value != 0.0;
}

const char* grbl_error_meaning(int code) {
  switch (static_cast<GrblError>(code)) {
    case GrblError::kExpectedCommandLetter:
      return "G-code words consist of a letter and a value; letter was not found";
    case GrblError::kBadNumberFormat: return "numeric value format is not valid or missing an expected value";
    case GrblError::kInvalidStatement: return "'$' system command was not recognized or supported";
    case GrblError::kNegativeValue: return "negative value received for an expected positive value";
    case GrblError::kSettingDisabled: return "homing cycle is not enabled via settings";
    case GrblError::kSettingStepPulseMin: return "minimum step pulse time must be greater than 3 usec";
    case GrblError::kSettingReadFail: return "EEPROM read failed; reset and restored to default values";
    case GrblError::kIdleError: return "'$' command cannot be used unless Grbl is idle";
    case GrblError::kSystemGcLock: return "G-code locked out during alarm or jog state";
    case GrblError::kSoftLimitError: return "soft limits cannot be enabled without homing also enabled";
    case GrblError::kOverflow: return "max characters per line exceeded; line was not processed";
    case GrblError::kMaxStepRateExceeded: return "'$' setting value exceeds the maximum step rate supported";
    case GrblError::kCheckDoor: return "safety door detected as opened and door state initiated";
    case GrblError::kLineLengthExceeded:
      return "build info or startup line exceeded EEPROM line length limit";
    case GrblError::kTravelExceeded: return "jog target exceeds machine travel; command ignored";
    case GrblError::kInvalidJogCommand: return "jog command with no '=' or contains prohibited g-code";
    case GrblError::kSettingDisabledLaser: return "laser mode requires PWM output";
    case GrblError::kGcodeUnsupportedCommand: return "unsupported or invalid g-code command found in block";
    case GrblError::kGcodeModalGroupViolation:
      return "more than one g-code command from same modal group found in block";
    case GrblError::kGcodeUndefinedFeedRate: return "feed rate has not yet been set or is undefined";
    case GrblError::kGcodeCommandValueNotInteger: return "g-code command in block requires an integer value";
    case GrblError::kGcodeAxisCommandConflict:
      return "two g-code commands that both require the use of the XYZ axis words were detected";
    case GrblError::kGcodeWordRepeated: return "a g-code word was repeated in the block";
    case GrblError::kGcodeNoAxisWords:
      return "a g-code command implicitly or explicitly requires XYZ axis words but none were detected";
    case GrblError::kGcodeInvalidLineNumber:
      return "N line number value is not within the valid range of 1 - 9,999,999";
    case GrblError::kGcodeValueWordMissing:
      return "a g-code command was sent, but is missing some required P or L value words";
    case GrblError::kGcodeUnsupportedCoordSys:
      return "system only supports six work coordinate systems G54-G59";
    case GrblError::kGcodeG53InvalidMotionMode: return "G53 only allowed with G0 and G1 motion modes";
    case GrblError::kGcodeAxisWordsExist:
      return "axis words found in block when no command or current modal state uses them";
    case GrblError::kGcodeNoAxisWordsInPlane: return "G2 and G3 arcs require at least one in-plane axis word";
    case GrblError::kGcodeInvalidTarget: return "motion command target is invalid";
    case GrblError::kGcodeArcRadiusError: return "arc radius value is invalid";
    case GrblError::kGcodeNoOffsetsInPlane: return "G2 and G3 arcs require at least one in-plane offset word";
    case GrblError::kGcodeUnusedWords: return "unused value words found in block";
    case GrblError::kGcodeG43DynamicAxisError:
      return "G43.1 dynamic tool length offset is not assigned to configured tool length axis";
    case GrblError::kGcodeMaxValueExceeded: return "tool number greater than max supported value";
    default: return "unknown error code";
  }
}

const char* grbl_alarm_meaning(int code) {
  switch (static_cast<GrblAlarm>(code)) {
    case GrblAlarm::kHardLimit: return "hard limit triggered; position likely lost, re-homing recommended";
    case GrblAlarm::kSoftLimit: return "soft limit: motion target exceeds machine travel; position retained";
    case GrblAlarm::kAbortCycle: return "reset while in motion; position likely lost, re-homing recommended";
    case GrblAlarm::kProbeFailInitial: return "probe fail: probe not in the expected initial state";
    case GrblAlarm::kProbeFailContact: return "probe fail: probe did not contact the workpiece";
    case GrblAlarm::kHomingFailReset: return "homing fail: reset during active homing cycle";
    case GrblAlarm::kHomingFailDoor: return "homing fail: safety door opened during homing cycle";
    case GrblAlarm::kHomingFailPulloff: return "homing fail: pull-off failed to clear the limit switch";
    case GrblAlarm::kHomingFailApproach: return "homing fail: could not find the limit switch";
    case GrblAlarm::kHomingFailDualApproach:
      return "homing fail: could not find the second limit switch (dual axis)";
    default: return "unknown alarm code";
  }
}

std::string format_grbl_error(int code) { return "error:" + std::to_string(code); }
std::string format_grbl_alarm(int code) { return "ALARM:" + std::to_string(code); }

DeviceError grbl_error(int code, std::string device, std::string_view command) {
  std::string msg = fmt::format("{} ({})", format_grbl_error(code), grbl_error_meaning(code));
  if (!command.empty()) msg += fmt::format(" in reply to '{}'", command);
  return make_error(DeviceErrorKind::kDeviceError, std::move(device), std::move(msg), code);
}

DeviceError grbl_alarm(int code, std::string device, std::string_view context) {
  std::string msg = fmt::format("{} ({})", format_grbl_alarm(code), grbl_alarm_meaning(code));
  if (!context.empty()) msg += fmt::format(" {}", context);
  return make_error(DeviceErrorKind::kAlarm, std::move(device), std::move(msg), code);
}

std::string format_grbl_number(double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", value);
  std::string s(buf);
  if (s == "-0.000") s = "0.000";
  return s;
}

}  // namespace palp::devices::grbl
