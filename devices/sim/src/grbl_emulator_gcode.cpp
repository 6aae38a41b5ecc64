// The G-code block parser of the GRBL emulator (gcode.c of gnea/grbl 1.1h, the subset a
// stage needs): word syntax, modal groups, error codes, then the block's effect.

#include <array>
#include <cmath>
#include <optional>

#include "palp/devices/sim/grbl_emulator.hpp"

#include "grbl_number.hpp"
#include "palp/devices/grbl/grbl_protocol.hpp"

namespace palp::devices::sim {
namespace {

using enum grbl::GrblError;  // the error:N answers

struct Parsed {
  std::optional<int> motion;     // group 1: 0, 1, 80
  std::optional<int> non_modal;  // group 0: 4, 53
  std::optional<int> distance;   // group 3: 90, 91
  std::optional<int> units;      // group 6: 20, 21
  bool other_g = false;          // G17/G40/G49/G54/G61/G94 and friends (no effect here)
  bool program_end = false;      // M2 / M30
  bool m_words = false;          // any M
  std::array<std::optional<double>, 3> axis;
  std::optional<double> f, p, n;
  bool arc_or_l_words = false;  // I J K L R
};

// Returns 0 or a GRBL status code.
int parse_block(const std::string& line, Parsed& b) {
  std::size_t i = 0;
  unsigned group_seen = 0;  // bit per modal group
  unsigned words_seen = 0;  // bit per letter
  auto group = [&](int g) -> bool {
    const unsigned bit = 1u << g;
    if (group_seen & bit) return false;
    group_seen |= bit;
    return true;
  };
  while (i < line.size()) {
    const char letter = line[i];
    if (letter < 'A' || letter > 'Z') return grbl::grbl_code(kExpectedCommandLetter);
    ++i;
    double value = 0;
    if (!read_grbl_float(line, i, value)) return grbl::grbl_code(kBadNumberFormat);
    const int int_value = static_cast<int>(std::trunc(value));
    const int mantissa = static_cast<int>(std::lround(100 * (value - int_value)));
    if (letter == 'G') {
      if (mantissa != 0) {
        if (int_value == 38 || int_value == 43 || int_value == 59 || int_value == 28 || int_value == 30 ||
            int_value == 92) {
          return grbl::grbl_code(kGcodeUnsupportedCommand);
        }
        return grbl::grbl_code(kGcodeCommandValueNotInteger);
      }
      switch (int_value) {
        case 0:
        case 1:
        case 80:
          if (!group(1)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.motion = int_value;
          break;
        case 4:
        case 53:
          if (!group(0)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.non_modal = int_value;
          break;
        case 90:
        case 91:
          if (!group(3)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.distance = int_value;
          break;
        case 20:
        case 21:
          if (!group(6)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.units = int_value;
          break;
        case 17:
          if (!group(2)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.other_g = true;
          break;
        case 94:
          if (!group(5)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.other_g = true;
          break;
        case 40:
          if (!group(7)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.other_g = true;
          break;
        case 49:
          if (!group(8)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.other_g = true;
          break;
        case 54:
          if (!group(12)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.other_g = true;
          break;
        case 61:
          if (!group(13)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.other_g = true;
          break;
        default:
          return grbl::grbl_code(
              kGcodeUnsupportedCommand);  // arcs, probing, offsets, G18/G19, G93, G55-G59, ...
      }
    } else if (letter == 'M') {
      if (mantissa != 0) return grbl::grbl_code(kGcodeCommandValueNotInteger);
      b.m_words = true;
      switch (int_value) {
        case 2:
        case 30:
          if (!group(14)) return grbl::grbl_code(kGcodeModalGroupViolation);
          b.program_end = true;
          break;
        case 3:
        case 4:
        case 5:
          if (!group(15)) return grbl::grbl_code(kGcodeModalGroupViolation);
          break;
        case 7:
        case 8:
        case 9:
          if (!group(16)) return grbl::grbl_code(kGcodeModalGroupViolation);
          break;
        default:
          return grbl::grbl_code(kGcodeUnsupportedCommand);  // M0/M1 pauses and the rest are not emulated
      }
    } else {
      const unsigned bit = 1u << (letter - 'A');
      if (words_seen & bit) return grbl::grbl_code(kGcodeWordRepeated);
      words_seen |= bit;
      switch (letter) {
        case 'F': b.f = value; break;
        case 'N': b.n = value; break;
        case 'P': b.p = value; break;
        case 'X': b.axis[0] = value; break;
        case 'Y': b.axis[1] = value; break;
        case 'Z': b.axis[2] = value; break;
        case 'S':
        case 'T': break;
        case 'I':
        case 'J':
        case 'K':
        case 'L':
        case 'R': b.arc_or_l_words = true; break;
        default: return grbl::grbl_code(kGcodeUnsupportedCommand);
      }
      if (value < 0 && (letter == 'F' || letter == 'N' || letter == 'P' || letter == 'S' || letter == 'T')) {
        return grbl::grbl_code(kNegativeValue);
      }
    }
  }
  return 0;
}

}  // namespace

int GrblEmulator::execute_gcode(const std::string& line, bool jog) {
  Parsed b;
  if (const int e = parse_block(line, b); e != 0) return e;
  if (b.n && *b.n > 9999999) return grbl::grbl_code(kGcodeInvalidLineNumber);
  const bool axis_words = b.axis[0] || b.axis[1] || b.axis[2];

  // The parser's position follows the machine once nothing is planned (after a hold,
  // cancel, alarm or clamp the commanded and the real position differ).
  const StageStatus st = world_.status(unit_);
  if (st.planned_blocks == 0) parser_.position_mm = st.position_mm;

  const bool inches = b.units ? *b.units == 20 : parser_.inches;
  const double unit = inches ? 25.4 : 1.0;
  const bool relative = b.distance ? *b.distance == 91 : parser_.relative;
  const bool machine_coords = b.non_modal && *b.non_modal == 53;

  auto target_of = [&](bool rel) {
    Eigen::Vector3d target = parser_.position_mm;
    for (int i = 0; i < 3; ++i) {
      if (!b.axis[static_cast<std::size_t>(i)]) continue;
      const double v = *b.axis[static_cast<std::size_t>(i)] * unit;
      target[i] = (rel && !machine_coords) ? parser_.position_mm[i] + v : v;
    }
    return target;
  };

  if (jog) {
    // jog_execute: distance/units/G53 and F/N/XYZ only; the parser's modes stay untouched.
    if (b.motion || b.m_words || b.other_g || b.program_end || b.p || b.arc_or_l_words)
      return grbl::grbl_code(kInvalidJogCommand);
    if (b.non_modal && *b.non_modal != 53) return grbl::grbl_code(kInvalidJogCommand);
    if (!b.f) return grbl::grbl_code(kGcodeUndefinedFeedRate);
    if (!axis_words) return grbl::grbl_code(kGcodeNoAxisWords);
    PendingMove m{target_of(relative), *b.f * unit, MoveKind::kJog};
    if (st.planned_blocks >= kPlannerBlocks) {
      blocked_ = Block::kPlannerFull;
      pending_line_ = line;
      pending_jog_ = true;
      return kDeferred;
    }
    return queue_motion(m);
  }

  if (b.arc_or_l_words) return grbl::grbl_code(kGcodeUnusedWords);
  if (b.p && !(b.non_modal && *b.non_modal == 4)) return grbl::grbl_code(kGcodeUnusedWords);
  const int motion = b.motion ? *b.motion : parser_.motion;
  if (machine_coords && !(motion == 0 || motion == 1)) return grbl::grbl_code(kGcodeG53InvalidMotionMode);
  if (motion == 80 && axis_words) return grbl::grbl_code(kGcodeAxisWordsExist);
  if (b.non_modal && *b.non_modal == 4 && !b.p) return grbl::grbl_code(kGcodeValueWordMissing);
  const double feed = b.f ? *b.f * unit : parser_.feed_mm_per_min;
  if (motion == 1 && axis_words && feed <= 0) return grbl::grbl_code(kGcodeUndefinedFeedRate);

  std::optional<PendingMove> move;
  if (axis_words && (motion == 0 || motion == 1)) {
    move = PendingMove{target_of(relative), feed, motion == 0 ? MoveKind::kRapid : MoveKind::kFeed};
    if (st.planned_blocks >= kPlannerBlocks && !(b.non_modal && *b.non_modal == 4)) {
      blocked_ = Block::kPlannerFull;  // mc_line waits for room; nothing committed yet
      pending_line_ = line;
      pending_jog_ = false;
      return kDeferred;
    }
  }

  // Commit the block's modal state (gc_state).
  if (b.f) parser_.feed_mm_per_min = *b.f * unit;
  if (b.units) parser_.inches = inches;
  if (b.distance) parser_.relative = relative;
  if (b.motion) parser_.motion = *b.motion;

  if (b.non_modal && *b.non_modal == 4) {
    // mc_dwell: protocol_buffer_synchronize, then P seconds; a move in the block comes after.
    if (*b.p > 0)
      world_.queue_dwell(unit_, std::chrono::duration_cast<Duration>(std::chrono::duration<double>(*b.p)));
    pending_move_ = move;
    blocked_ = Block::kDwell;
    if (b.program_end) reset_parser();
    return kDeferred;
  }
  int status = 0;
  if (move) status = queue_motion(*move);
  if (b.program_end && status == 0) {
    // M2/M30 also wait for the planner to drain.
    parser_.motion = 1;
    parser_.relative = false;
    blocked_ = Block::kDwell;
    return kDeferred;
  }
  return status;
}

int GrblEmulator::queue_motion(const PendingMove& m) {
  const MoveResult r = world_.queue_move(unit_, m.target_mm, m.feed_mm_per_min, m.kind);
  switch (r) {
    case MoveResult::kQueued: parser_.position_mm = m.target_mm; return 0;
    case MoveResult::kSoftLimitAlarm:
      (void)world_.take_alarm(unit_);
      enter_alarm(grbl::grbl_code(grbl::GrblAlarm::kSoftLimit));
      return kNoAnswer;
    case MoveResult::kJogOutOfTravel: return grbl::grbl_code(kTravelExceeded);
    case MoveResult::kLocked: return grbl::grbl_code(kSystemGcLock);
    case MoveResult::kBadFeed: return grbl::grbl_code(kGcodeUndefinedFeedRate);
  }
  return grbl::grbl_code(kGcodeUnsupportedCommand);
}

}  // namespace palp::devices::sim
