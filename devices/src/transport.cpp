#include "palp/devices/transport.hpp"

#include <algorithm>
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

FramedTransport::FramedTransport(TransportOptions options)
    : options_(std::move(options)), framer_(options_.max_line_length) {}

std::string FramedTransport::describe_write(std::string_view bytes) {
  if (!bytes.empty() && bytes.back() == '\n') {
    std::string quoted(1, '\'');
    quoted.append(bytes.substr(0, bytes.size() - 1));
    quoted.push_back('\'');
    return quoted;
  }
  return "real-time byte " + std::to_string(bytes.empty() ? 0 : static_cast<unsigned char>(bytes.front()));
}

Status FramedTransport::write_line(std::string_view line) {
  std::string bytes;
  bytes.reserve(line.size() + 1);
  bytes.append(line);
  bytes.push_back('\n');
  if (!is_open())
    return make_error(DeviceErrorKind::kDisconnected, device(),
                      "not connected (writing " + describe_write(bytes) + ")");
  return send(bytes, now() + options_.write_timeout);
}

Status FramedTransport::write_byte(std::uint8_t byte) {
  const char c = static_cast<char>(byte);
  const std::string_view bytes(&c, 1);
  if (!is_open())
    return make_error(DeviceErrorKind::kDisconnected, device(),
                      "not connected (writing " + describe_write(bytes) + ")");
  return send(bytes, now() + options_.write_timeout);
}

Expected<std::string> FramedTransport::read_line(std::chrono::nanoseconds timeout) {
  const TimePoint deadline = now() + std::max(timeout, std::chrono::nanoseconds::zero());
  // One receive even at a zero timeout (what is readable now); after that the deadline
  // ends the call whether or not bytes keep coming.
  for (bool first = true;; first = false) {
    if (framer_.has_line()) return framer_.pop();
    if (!first && now() >= deadline) {
      const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count();
      return make_error(DeviceErrorKind::kTimeout, device(),
                        "no complete line within " + std::to_string(ms) + " ms" +
                            (framer_.partial().empty() ? "" : " (partial: '" + framer_.partial() + "')"));
    }
    if (!is_open()) return make_error(DeviceErrorKind::kDisconnected, device(), "connection closed");
    received_.clear();
    if (auto st = receive(received_, deadline); !st) return st.error();
    framer_.feed(received_);
  }
}

std::vector<std::string> FramedTransport::drain() {
  // Bounded: at most a few buffers' worth of reads (a streaming board cannot outrun it).
  const TimePoint deadline = now();
  for (int i = 0; i < 64 && is_open(); ++i) {
    received_.clear();
    if (!receive(received_, deadline) || received_.empty()) break;
    framer_.feed(received_);
  }
  std::vector<std::string> lines;
  while (framer_.has_line()) lines.push_back(framer_.pop());
  framer_.clear();
  return lines;
}

void FramedTransport::close() {
  close_link();
  framer_.clear();
}

Status FramedTransport::reconnect() {
  close();
  return open_link();
}

}  // namespace palp::devices
