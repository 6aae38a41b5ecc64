#pragma once
// Line-oriented byte transports to devices (GRBL controllers, the load-cell board).
// A transport frames incoming bytes into lines, tolerating what real serial links and
// TCP bridges deliver: lines split across reads or merged into one read, `\r\n` or `\n`,
// bursts, non-printable garbage bytes and overlong lines. Every blocking read takes a
// std::chrono timeout and ends in a typed kTimeout instead of hanging.
//
// Transport timeouts are wall-clock (real I/O); physical waits belong to palp::devices::Clock.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <string_view>
#include <vector>

#include "palp/devices/device_error.hpp"

namespace palp::devices {

// How a transport is opened and how it frames lines.
struct TransportOptions {
  std::string device = "device";  // name used in errors: "stage", "actuators", "loadcells"
  std::chrono::milliseconds connect_timeout{2000};
  std::chrono::milliseconds write_timeout{1000};
  // Incoming lines longer than this are garbage (a real GRBL line is < 100 chars): they
  // are discarded up to the next line end and counted in LineFramer::discarded_lines().
  std::size_t max_line_length = 256;
};

// Splits a byte stream into lines. Line ends are '\n'; a '\r' right before (or alone at
// the end of a line) is dropped; other control bytes (< 0x20 except '\t', and >= 0x7f)
// are dropped as line noise. Empty lines are skipped. Usable by simulated servers too.
class LineFramer {
 public:
  explicit LineFramer(std::size_t max_line_length = 256) : max_line_length_(max_line_length) {}

  // Feed raw bytes; completed lines become available through pop().
  void feed(std::string_view bytes);
  bool has_line() const { return !lines_.empty(); }
  // The oldest complete line without its terminator. Precondition: has_line().
  std::string pop();
  // Drop all complete lines and the partial one; returns how many complete lines went.
  std::size_t clear();
  std::size_t discarded_lines() const { return discarded_; }
  std::size_t dropped_bytes() const { return dropped_bytes_; }
  // Bytes of an incomplete line received so far.
  const std::string& partial() const { return partial_; }

 private:
  std::size_t max_line_length_;
  std::string partial_;
  bool overlong_ = false;  // discarding until the next '\n'
  std::deque<std::string> lines_;
  std::size_t discarded_ = 0;
  std::size_t dropped_bytes_ = 0;
};

// A bidirectional, line-oriented connection to one device.
class LineTransport {
 public:
  virtual ~LineTransport() = default;

  // Sends `line` followed by '\n' (the line must not contain '\n').
  virtual Status write_line(std::string_view line) = 0;
  // Sends one byte without newline (GRBL real-time commands: '?', '!', '~', 0x18, 0x85).
  virtual Status write_byte(std::uint8_t byte) = 0;
  // Next complete line (terminator stripped). kTimeout if none is complete within
  // `timeout` (zero: only what is already buffered or readable without waiting); the
  // timeout is a deadline for the whole call, however the peer trickles bytes.
  // kDisconnected if the peer closed or the transport is closed.
  virtual Expected<std::string> read_line(std::chrono::nanoseconds timeout) = 0;
  // Non-blocking: reads whatever is readable now and discards every buffered line and
  // partial line; returns the discarded complete lines (oldest first), e.g. stale
  // load-cell readings.
  virtual std::vector<std::string> drain() = 0;
  virtual void close() = 0;
  // Closes (if open) and opens the connection again; buffered input is dropped.
  virtual Status reconnect() = 0;
  virtual bool is_open() const = 0;
  // The address this transport talks to, e.g. "tcp://127.0.0.1:5023".
  virtual std::string address() const = 0;
  // Device name used in errors ("stage", ...).
  virtual const std::string& device() const = 0;
};

// The LineTransport a concrete link derives from: framing, the line and byte writes,
// read_line, drain, close and reconnect are written here once, over two primitives of
// the link (send bytes by a deadline, receive some bytes by a deadline) and its
// open/close. Every blocking call ends by its deadline, however the peer trickles bytes.
class FramedTransport : public LineTransport {
 public:
  using TimePoint = std::chrono::steady_clock::time_point;

  Status write_line(std::string_view line) final;
  Status write_byte(std::uint8_t byte) final;
  Expected<std::string> read_line(std::chrono::nanoseconds timeout) final;
  std::vector<std::string> drain() final;
  void close() final;
  Status reconnect() final;
  const std::string& device() const final { return options_.device; }

  // "'LINE'" for a line written by write_line, "real-time byte N" for a byte: for errors.
  static std::string describe_write(std::string_view bytes);

 protected:
  explicit FramedTransport(TransportOptions options);

  // Sends all of `bytes` (a line with its '\n', or one real-time byte) by `deadline`:
  // kTimeout or kDisconnected otherwise. Called only while is_open().
  virtual Status send(std::string_view bytes, TimePoint deadline) = 0;
  // Waits until bytes arrive or `deadline` passes and appends what arrived to `out`
  // (nothing at the deadline); a deadline already past only takes what is readable now.
  // kDisconnected when the peer closed or the link failed. Called only while is_open().
  virtual Status receive(std::string& out, TimePoint deadline) = 0;
  // Opens the link (after close_link()); buffered input is already dropped.
  virtual Status open_link() = 0;
  virtual void close_link() = 0;
  // The time deadlines are measured in: wall time for real links (a scripted fake
  // substitutes its own).
  virtual TimePoint now() const { return std::chrono::steady_clock::now(); }

 private:
  TransportOptions options_;
  LineFramer framer_;
  std::string received_;  // scratch buffer of receive()
};

}  // namespace palp::devices
