#pragma once
// A scripted LineTransport for unit tests: no sockets, no threads, no real sleeping.
//
// Incoming bytes are queued as chunks; each chunk may carry a delay (in the fake's own
// time, which advances only while read_line waits) or a disconnect. A read takes every
// chunk that has arrived by then, so split and merged lines behave as on a real link;
// read_line's deadline is measured in the fake's time.
//
//   FakeTransport fake("stage");
//   fake.on_byte(0x18, "\r\nGrbl 1.1h ['$' for help]\r\n");      // soft reset -> banner
//   fake.on_line("$$", {"$130=200.000\r\n$131=200.000\r\n", "ok\r\n"});  // two chunks
//   fake.on_line("G4 P0", FakeTransport::Chunk{"ok\r\n", 300ms});  // answers after 300 ms
//   fake.push("<Idle|MPos:0.000,0.000,0.000|FS:0,0>\r\n");          // readable now
//
// Rules answer written lines/bytes: expect_* rules are one-shot and consumed in the order
// given (first unconsumed matching one wins); on_* rules answer every time. Expectation
// rules are tried before persistent ones; then the responder; unmatched writes are
// recorded in unmatched().

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "palp/devices/transport.hpp"

namespace palp::devices {

class FakeTransport final : public FramedTransport {
 public:
  struct Chunk {
    std::string bytes;
    std::chrono::nanoseconds delay{0};  // fake time between the previous chunk and this one
    bool disconnect = false;            // the link drops when this chunk is reached
    Chunk() = default;
    Chunk(std::string b, std::chrono::nanoseconds d = std::chrono::nanoseconds{0})
        : bytes(std::move(b)), delay(d) {}  // NOLINT
    Chunk(const char* b) : bytes(b) {}      // NOLINT(implicit)
    static Chunk drop(std::chrono::nanoseconds d = std::chrono::nanoseconds{0}) {
      Chunk c;
      c.delay = d;
      c.disconnect = true;
      return c;
    }
  };
  using Reply = std::vector<Chunk>;
  // Dynamic answers: gets the written line (without '\n') or the one real-time byte
  // (as a 1-char string, realtime = true); returns the chunks to queue, or nullopt when it
  // does not handle the write.
  using Responder = std::function<std::optional<Reply>(const std::string& written, bool realtime)>;

  explicit FakeTransport(std::string device = "device", std::size_t max_line_length = 256);

  FakeTransport& expect_line(std::string line, Reply reply);
  FakeTransport& on_line(std::string line, Reply reply);
  FakeTransport& expect_byte(std::uint8_t byte, Reply reply);
  FakeTransport& on_byte(std::uint8_t byte, Reply reply);
  FakeTransport& responder(Responder r);
  // Queues bytes (a push message, garbage, a partial line) after what is already queued.
  FakeTransport& push(Chunk chunk);
  FakeTransport& push(Reply chunks);
  // Bytes queued after every successful reconnect() (e.g. a banner).
  FakeTransport& on_reconnect(Reply reply);
  // The next write fails with kDisconnected (and the link is down) after `n` more writes succeed.
  FakeTransport& fail_writes_after(std::size_t n);
  // reconnect() fails with kConnectFailed while this is set.
  FakeTransport& refuse_reconnect(bool refuse);

  // LineTransport
  bool is_open() const override { return open_; }
  std::string address() const override { return "fake://" + device(); }

  // What the driver wrote: lines (without '\n') in order, and every byte including
  // real-time bytes and newlines.
  const std::vector<std::string>& written_lines() const { return written_lines_; }
  const std::string& written_bytes() const { return written_bytes_; }
  std::size_t count_written(const std::string& line) const;
  std::size_t count_written_byte(std::uint8_t byte) const;
  const std::vector<std::string>& unmatched() const { return unmatched_; }
  // Fake time consumed by read_line waits.
  std::chrono::nanoseconds elapsed() const { return elapsed_; }
  std::size_t pending_chunks() const { return incoming_.size(); }
  std::size_t reconnects() const { return reconnects_; }
  void clear_written();

 private:
  struct Rule {
    bool realtime = false;
    std::string line;
    std::uint8_t byte = 0;
    Reply reply;
    bool once = false;
    bool used = false;
  };
  void answer(const std::string& written, bool realtime);
  // FramedTransport
  Status send(std::string_view bytes, TimePoint deadline) override;
  Status receive(std::string& out, TimePoint deadline) override;
  Status open_link() override;
  void close_link() override;
  TimePoint now() const override { return TimePoint{} + elapsed_; }

  std::deque<Chunk> incoming_;
  std::vector<Rule> rules_;
  Responder responder_;
  Reply on_reconnect_;
  std::optional<std::size_t> writes_left_;
  bool refuse_reconnect_ = false;
  bool open_ = true;
  std::vector<std::string> written_lines_;
  std::string written_bytes_;
  std::vector<std::string> unmatched_;
  std::chrono::nanoseconds elapsed_{0};
  std::size_t reconnects_ = 0;
};

}  // namespace palp::devices
