#pragma once
// Private: the Boost.Asio machinery shared by TcpTransport and SerialTransport. Each
// blocking step runs one async operation on a private io_context with run_for(deadline);
// on expiry the operation is cancelled and its handler drained, so a read past its
// deadline is a kTimeout and never a hang.

#include <array>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/asio/error.hpp>

#include "palp/devices/transport.hpp"

namespace palp::devices::detail {

template <typename Stream>
class AsioLineIo {
 public:
  explicit AsioLineIo(const TransportOptions& options) : options_(options), framer_(options.max_line_length) {}
  virtual ~AsioLineIo() = default;

  boost::asio::io_context& io() { return io_; }
  const TransportOptions& options() const { return options_; }
  const std::string& device() const { return options_.device; }
  bool is_open() const { return stream_.has_value() && stream_->is_open(); }

  // Runs until `done` or the timeout; on timeout cancels the pending operation and waits
  // for its (aborted) handler. Zero or negative timeout: only polls ready handlers.
  bool run_until(const bool& done, std::chrono::nanoseconds timeout) {
    io_.restart();
    if (timeout > std::chrono::nanoseconds::zero()) {
      io_.run_for(timeout);
    } else {
      io_.poll();
    }
    if (done) return true;
    cancel_pending();
    io_.restart();
    io_.run();
    return false;
  }

  Status write_bytes(const std::string& bytes, const std::string& what) {
    if (!is_open()) return make_error(DeviceErrorKind::kDisconnected, device(), "not connected (writing " + what + ")");
    bool done = false;
    boost::system::error_code result;
    boost::asio::async_write(*stream_, boost::asio::buffer(bytes), [&](const boost::system::error_code& ec, std::size_t) {
      result = ec;
      done = true;
    });
    if (!run_until(done, options_.write_timeout)) {
      close();
      return make_error(DeviceErrorKind::kTimeout, device(), "write of " + what + " did not complete within " +
                                                                 std::to_string(options_.write_timeout.count()) + " ms");
    }
    if (result) {
      close();
      return make_error(DeviceErrorKind::kDisconnected, device(), "write failed: " + result.message());
    }
    return ok();
  }

  Expected<std::string> read_line(std::chrono::nanoseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (framer_.has_line()) return framer_.pop();
      if (!is_open()) return make_error(DeviceErrorKind::kDisconnected, device(), "connection closed");
      const auto remaining = deadline - std::chrono::steady_clock::now();
      const auto got = read_some(std::chrono::duration_cast<std::chrono::nanoseconds>(remaining));
      if (!got) return got.error();
      if (*got == 0) {
        if (framer_.has_line()) return framer_.pop();
        return make_error(DeviceErrorKind::kTimeout, device(),
                          "no complete line within " +
                              std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) +
                              " ms" + (framer_.partial().empty() ? "" : " (partial: '" + framer_.partial() + "')"));
      }
    }
  }

  std::vector<std::string> drain() {
    // Bounded: at most a few buffers' worth of reads (a streaming board cannot outrun it).
    for (int i = 0; i < 64 && is_open(); ++i) {
      const auto got = read_some(std::chrono::nanoseconds::zero());
      if (!got || *got == 0) break;
    }
    std::vector<std::string> lines;
    while (framer_.has_line()) lines.push_back(framer_.pop());
    framer_.clear();
    return lines;
  }

  void close() {
    if (stream_) {
      boost::system::error_code ignored;
      stream_->close(ignored);  // close errors carry no information worth reporting
    }
    stream_.reset();
    framer_.clear();
  }

 protected:
  virtual void cancel_pending() {
    if (stream_) {
      boost::system::error_code ignored;
      stream_->cancel(ignored);
    }
  }

  // Bytes read (0: nothing within the timeout); kDisconnected on EOF or error.
  Expected<std::size_t> read_some(std::chrono::nanoseconds timeout) {
    bool done = false;
    boost::system::error_code result;
    std::size_t n = 0;
    stream_->async_read_some(boost::asio::buffer(buf_), [&](const boost::system::error_code& ec, std::size_t bytes) {
      result = ec;
      n = bytes;
      done = true;
    });
    const bool completed = run_until(done, timeout);
    if (n > 0) framer_.feed(std::string_view(buf_.data(), n));
    if (!completed || result == boost::asio::error::operation_aborted) return n;
    if (result) {
      const std::string why = result == boost::asio::error::eof ? "peer closed the connection" : result.message();
      close_keep_lines();
      return make_error(DeviceErrorKind::kDisconnected, device(), why);
    }
    return n;
  }

  void close_keep_lines() {
    if (stream_) {
      boost::system::error_code ignored;
      stream_->close(ignored);
    }
    stream_.reset();
  }

  TransportOptions options_;
  boost::asio::io_context io_;
  std::optional<Stream> stream_;
  LineFramer framer_;
  std::array<char, 4096> buf_{};
};

}  // namespace palp::devices::detail
