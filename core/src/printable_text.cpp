#include "palp/core/printable_text.hpp"

#include <cstdio>

namespace palp::core {
namespace {

bool is_c0_or_del(unsigned char c) { return c < 0x20 || c == 0x7f; }

// A C1 control at text[i]: its UTF-8 lead byte C2 followed by 80..9F.
bool is_c1_at(std::string_view text, std::size_t i) {
  if (static_cast<unsigned char>(text[i]) != 0xc2 || i + 1 >= text.size()) return false;
  const auto next = static_cast<unsigned char>(text[i + 1]);
  return next >= 0x80 && next <= 0x9f;
}

}  // namespace

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    char escape[8];
    if (is_c0_or_del(c)) {
      std::snprintf(escape, sizeof escape, "\\x%02x", c);
      out += escape;
    } else if (is_c1_at(text, i)) {
      std::snprintf(escape, sizeof escape, "\\u%04x", static_cast<unsigned char>(text[i + 1]));
      out += escape;
      ++i;
    } else {
      out += text[i];
    }
  }
  return out;
}

bool has_control_character(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (is_c0_or_del(static_cast<unsigned char>(text[i])) || is_c1_at(text, i)) return true;
  }
  return false;
}

}  // namespace palp::core
