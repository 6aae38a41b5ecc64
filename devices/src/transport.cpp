#include "palp/devices/transport.hpp"

#include <utility>

namespace palp::devices {

void LineFramer::feed(std::string_view bytes) {
  for (char ch : bytes) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n') {
      if (overlong_) {
        overlong_ = false;
      } else if (!partial_.empty()) {
        lines_.push_back(std::move(partial_));
      }
      partial_.clear();
      continue;
    }
    // '\r' (from "\r\n") and other control or non-ASCII bytes are line noise.
    if ((c < 0x20 && c != '\t') || c >= 0x7f) {
      ++dropped_bytes_;
      continue;
    }
    if (overlong_) {
      ++dropped_bytes_;
      continue;
    }
    if (partial_.size() >= max_line_length_) {
      // Garbage: drop the whole line up to its end rather than deliver a fragment.
      ++discarded_;
      dropped_bytes_ += partial_.size() + 1;
      partial_.clear();
      overlong_ = true;
      continue;
    }
    partial_.push_back(ch);
  }
}

std::string LineFramer::pop() {
  std::string line = std::move(lines_.front());
  lines_.pop_front();
  return line;
}

std::size_t LineFramer::clear() {
  const std::size_t n = lines_.size();
  lines_.clear();
  partial_.clear();
  overlong_ = false;
  return n;
}

}  // namespace palp::devices
