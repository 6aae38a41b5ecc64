#pragma once
// Number parsing shared by the GRBL emulator's G-code and system-command parsers.

#include <cstddef>
#include <string>

namespace palp::devices::sim {

// read_float of GRBL: [+-]digits[.digits], no exponent. Advances i; false if no digits.
inline bool read_grbl_float(const std::string& s, std::size_t& i, double& value) {
  std::size_t j = i;
  bool negative = false;
  if (j < s.size() && (s[j] == '-' || s[j] == '+')) {
    negative = s[j] == '-';
    ++j;
  }
  double v = 0;
  bool digits = false;
  bool dot = false;
  double scale = 1;
  for (; j < s.size(); ++j) {
    const char c = s[j];
    if (c >= '0' && c <= '9') {
      digits = true;
      if (dot) {
        scale /= 10;
        v += (c - '0') * scale;
      } else {
        v = v * 10 + (c - '0');
      }
    } else if (c == '.' && !dot) {
      dot = true;
    } else {
      break;
    }
  }
  if (!digits) return false;
  value = negative ? -v : v;
  i = j;
  return true;
}

}  // namespace palp::devices::sim
