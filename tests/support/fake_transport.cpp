#include "fake_transport.hpp"

#include <algorithm>
#include <utility>

namespace palp::devices {

namespace {

TransportOptions fake_options(std::string device, std::size_t max_line_length) {
  TransportOptions o;
  o.device = std::move(device);
  o.max_line_length = max_line_length;
  return o;
}

}  // namespace

FakeTransport::FakeTransport(std::string device, std::size_t max_line_length)
    : FramedTransport(fake_options(std::move(device), max_line_length)) {}

FakeTransport& FakeTransport::expect_line(std::string line, Reply reply) {
  rules_.push_back(Rule{false, std::move(line), 0, std::move(reply), true, false});
  return *this;
}
FakeTransport& FakeTransport::on_line(std::string line, Reply reply) {
  rules_.push_back(Rule{false, std::move(line), 0, std::move(reply), false, false});
  return *this;
}
FakeTransport& FakeTransport::expect_byte(std::uint8_t byte, Reply reply) {
  rules_.push_back(Rule{true, {}, byte, std::move(reply), true, false});
  return *this;
}
FakeTransport& FakeTransport::on_byte(std::uint8_t byte, Reply reply) {
  rules_.push_back(Rule{true, {}, byte, std::move(reply), false, false});
  return *this;
}
FakeTransport& FakeTransport::responder(Responder r) {
  responder_ = std::move(r);
  return *this;
}
FakeTransport& FakeTransport::push(Chunk chunk) {
  incoming_.push_back(std::move(chunk));
  return *this;
}
FakeTransport& FakeTransport::push(Reply chunks) {
  for (auto& c : chunks) incoming_.push_back(std::move(c));
  return *this;
}
FakeTransport& FakeTransport::on_reconnect(Reply reply) {
  on_reconnect_ = std::move(reply);
  return *this;
}
FakeTransport& FakeTransport::fail_writes_after(std::size_t n) {
  writes_left_ = n;
  return *this;
}
FakeTransport& FakeTransport::refuse_reconnect(bool refuse) {
  refuse_reconnect_ = refuse;
  return *this;
}

void FakeTransport::answer(const std::string& written, bool realtime) {
  const auto matches = [&](const Rule& r) {
    return r.realtime == realtime &&
           (realtime ? written.size() == 1 && static_cast<std::uint8_t>(written[0]) == r.byte
                     : r.line == written);
  };
  const Reply* reply = nullptr;
  for (auto& r : rules_) {
    if (r.once && !r.used && matches(r)) {
      r.used = true;
      reply = &r.reply;
      break;
    }
  }
  if (reply == nullptr) {
    for (auto& r : rules_) {
      if (!r.once && matches(r)) {
        reply = &r.reply;
        break;
      }
    }
  }
  if (reply != nullptr) {
    push(*reply);
    return;
  }
  if (responder_) {
    if (auto dynamic = responder_(written, realtime)) {
      push(std::move(*dynamic));
      return;
    }
  }
  unmatched_.push_back(written);
}

Status FakeTransport::send(std::string_view bytes, TimePoint /*deadline: writes never block*/) {
  if (writes_left_) {
    if (*writes_left_ == 0) {
      open_ = false;
      return make_error(DeviceErrorKind::kDisconnected, device(), "connection lost while writing");
    }
    --*writes_left_;
  }
  written_bytes_.append(bytes);
  if (!bytes.empty() && bytes.back() == '\n') {
    std::string line(bytes.substr(0, bytes.size() - 1));
    written_lines_.push_back(line);
    answer(line, false);
  } else {
    for (const char c : bytes) answer(std::string(1, c), true);
  }
  return ok();
}

Status FakeTransport::receive(std::string& out, TimePoint deadline) {
  const auto remaining = std::max(deadline - now(), std::chrono::nanoseconds{0});
  if (incoming_.empty() || incoming_.front().delay > remaining) {
    if (!incoming_.empty()) incoming_.front().delay -= remaining;
    elapsed_ += remaining;
    return ok();
  }
  elapsed_ += incoming_.front().delay;
  incoming_.front().delay = std::chrono::nanoseconds{0};
  // Everything that has arrived by now is readable at once; a drop comes after its data.
  while (!incoming_.empty() && incoming_.front().delay <= std::chrono::nanoseconds{0}) {
    if (incoming_.front().disconnect) {
      if (!out.empty()) return ok();
      incoming_.pop_front();
      open_ = false;
      return make_error(DeviceErrorKind::kDisconnected, device(), "connection closed");
    }
    out += incoming_.front().bytes;
    incoming_.pop_front();
  }
  return ok();
}

void FakeTransport::close_link() {
  open_ = false;
  incoming_.clear();
}

Status FakeTransport::open_link() {
  if (refuse_reconnect_)
    return make_error(DeviceErrorKind::kConnectFailed, device(), "connection refused (fake)");
  open_ = true;
  writes_left_.reset();
  ++reconnects_;
  push(on_reconnect_);
  return ok();
}

std::size_t FakeTransport::count_written(const std::string& line) const {
  return static_cast<std::size_t>(std::count(written_lines_.begin(), written_lines_.end(), line));
}

std::size_t FakeTransport::count_written_byte(std::uint8_t byte) const {
  return static_cast<std::size_t>(
      std::count(written_bytes_.begin(), written_bytes_.end(), static_cast<char>(byte)));
}

void FakeTransport::clear_written() {
  written_lines_.clear();
  written_bytes_.clear();
  unmatched_.clear();
}

}  // namespace palp::devices
