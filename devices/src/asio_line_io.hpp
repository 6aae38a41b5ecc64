#pragma once
// Private: the Boost.Asio machinery shared by TcpTransport and SerialTransport, i.e. the
// two FramedTransport primitives over an Asio stream. Each blocking step runs one async
// operation on a private io_context until its deadline; on expiry the operation is
// cancelled and its handler drained, so an operation past its deadline is a kTimeout (or
// an empty read) and never a hang.

#include <array>
#include <chrono>
#include <optional>
#include <string>

#include <boost/asio/error.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>

#include "palp/devices/transport.hpp"

namespace palp::devices::detail {

template <typename Stream>
class AsioLineIo {
 public:
  using TimePoint = FramedTransport::TimePoint;

  explicit AsioLineIo(const TransportOptions& options) : options_(options) {}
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

  // FramedTransport::send. A failed write closes the stream.
  Status write_bytes(std::string_view bytes, TimePoint deadline) {
    bool done = false;
    boost::system::error_code result;
    boost::asio::async_write(*stream_, boost::asio::buffer(bytes.data(), bytes.size()),
                             [&](const boost::system::error_code& ec, std::size_t) {
                               result = ec;
                               done = true;
                             });
    if (!run_until(done, until(deadline))) {
      close();
      return make_error(DeviceErrorKind::kTimeout, device(),
                        "write of " + FramedTransport::describe_write(bytes) + " did not complete within " +
                            std::to_string(options_.write_timeout.count()) + " ms");
    }
    if (result) {
      close();
      return make_error(DeviceErrorKind::kDisconnected, device(), "write failed: " + result.message());
    }
    return ok();
  }

  // FramedTransport::receive: one read_some. kDisconnected on EOF or error (the stream
  // is closed then).
  Status read_some(std::string& out, TimePoint deadline) {
    bool done = false;
    boost::system::error_code result;
    std::size_t n = 0;
    stream_->async_read_some(boost::asio::buffer(buf_),
                             [&](const boost::system::error_code& ec, std::size_t bytes) {
                               result = ec;
                               n = bytes;
                               done = true;
                             });
    const bool completed = run_until(done, until(deadline));
    out.append(buf_.data(), n);
    if (!completed || result == boost::asio::error::operation_aborted) return ok();
    if (result) {
      const std::string why =
          result == boost::asio::error::eof ? "peer closed the connection" : result.message();
      close();
      return make_error(DeviceErrorKind::kDisconnected, device(), why);
    }
    return ok();
  }

  void close() {
    if (stream_) {
      if (stream_->is_open()) before_close();
      boost::system::error_code ignored;
      stream_->close(ignored);  // close errors carry no information worth reporting
    }
    stream_.reset();
  }

 protected:
  // What a link undoes on its open stream before it closes.
  virtual void before_close() {}
  virtual void cancel_pending() {
    if (stream_) {
      boost::system::error_code ignored;
      stream_->cancel(ignored);
    }
  }

  static std::chrono::nanoseconds until(TimePoint deadline) {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - std::chrono::steady_clock::now());
  }

  TransportOptions options_;
  boost::asio::io_context io_;
  std::optional<Stream> stream_;
  std::array<char, 4096> buf_{};
};

}  // namespace palp::devices::detail
