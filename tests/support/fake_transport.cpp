#include "fake_transport.hpp"

#include <algorithm>
#include <utility>

namespace palp::devices {

FakeTransport::FakeTransport(std::string device, std::size_t max_line_length)
    : device_(std::move(device)), framer_(max_line_length) {}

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
           (realtime ? written.size() == 1 && static_cast<std::uint8_t>(written[0]) == r.byte : r.line == written);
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

Status FakeTransport::write_line(std::string_view line) {
  if (!open_) return make_error(DeviceErrorKind::kDisconnected, device_, "write on a closed link");
  if (writes_left_) {
    if (*writes_left_ == 0) {
      open_ = false;
      return make_error(DeviceErrorKind::kDisconnected, device_, "connection lost while writing");
    }
    --*writes_left_;
  }
  std::string text(line);
  written_lines_.push_back(text);
  written_bytes_ += text;
  written_bytes_ += '\n';
  answer(text, false);
  return ok();
}

Status FakeTransport::write_byte(std::uint8_t byte) {
  if (!open_) return make_error(DeviceErrorKind::kDisconnected, device_, "write on a closed link");
  if (writes_left_) {
    if (*writes_left_ == 0) {
      open_ = false;
      return make_error(DeviceErrorKind::kDisconnected, device_, "connection lost while writing");
    }
    --*writes_left_;
  }
  const std::string text(1, static_cast<char>(byte));
  written_bytes_ += text;
  answer(text, true);
  return ok();
}

Expected<std::string> FakeTransport::read_line(std::chrono::nanoseconds timeout) {
  auto remaining = std::max(timeout, std::chrono::nanoseconds{0});
  while (true) {
    if (framer_.has_line()) return framer_.pop();
    if (!open_) return make_error(DeviceErrorKind::kDisconnected, device_, "connection closed");
    if (incoming_.empty()) {
      elapsed_ += remaining;
      return make_error(DeviceErrorKind::kTimeout, device_, "no complete line (fake)");
    }
    Chunk& next = incoming_.front();
    if (next.delay > remaining) {
      next.delay -= remaining;
      elapsed_ += remaining;
      return make_error(DeviceErrorKind::kTimeout, device_, "no complete line (fake)");
    }
    remaining -= next.delay;
    elapsed_ += next.delay;
    next.delay = std::chrono::nanoseconds{0};
    if (next.disconnect) {
      incoming_.pop_front();
      open_ = false;
      continue;
    }
    framer_.feed(next.bytes);
    incoming_.pop_front();
  }
}

void FakeTransport::feed_due() {
  while (!incoming_.empty() && incoming_.front().delay <= std::chrono::nanoseconds{0}) {
    if (incoming_.front().disconnect) {
      incoming_.pop_front();
      open_ = false;
      return;
    }
    framer_.feed(incoming_.front().bytes);
    incoming_.pop_front();
  }
}

std::vector<std::string> FakeTransport::drain() {
  std::vector<std::string> out;
  if (open_) feed_due();
  while (framer_.has_line()) out.push_back(framer_.pop());
  framer_.clear();
  return out;
}

void FakeTransport::close() {
  open_ = false;
  framer_.clear();
  incoming_.clear();
}

Status FakeTransport::reconnect() {
  close();
  if (refuse_reconnect_) return make_error(DeviceErrorKind::kConnectFailed, device_, "connection refused (fake)");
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
  return static_cast<std::size_t>(std::count(written_bytes_.begin(), written_bytes_.end(), static_cast<char>(byte)));
}

void FakeTransport::clear_written() {
  written_lines_.clear();
  written_bytes_.clear();
  unmatched_.clear();
}

}  // namespace palp::devices
