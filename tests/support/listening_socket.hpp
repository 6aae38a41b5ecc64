#pragma once
// A TCP socket listening on 127.0.0.1 at a port the OS picks, that accepts nobody by itself:
// a test points a device URI at it and then sees whether anything connected, and what it sent.
// The kernel completes a connection into the backlog without accept(), so a client that
// connects finds a peer that never answers. Closed by the destructor.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>

namespace palp::testing {

class ListeningSocket {
 public:
  ListeningSocket() : fd_(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) {
    if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "socket");
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(fd_, 8) != 0) {
      const int e = errno;
      ::close(fd_);
      throw std::system_error(e, std::generic_category(), "bind/listen 127.0.0.1:0");
    }
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~ListeningSocket() {
    if (accepted_ >= 0) ::close(accepted_);
    ::close(fd_);
  }
  ListeningSocket(const ListeningSocket&) = delete;
  ListeningSocket& operator=(const ListeningSocket&) = delete;

  std::uint16_t port() const { return port_; }
  std::string uri() const { return "tcp://127.0.0.1:" + std::to_string(port_); }

  // A connection is waiting in the backlog now (nothing waits for one).
  bool connection_pending() const {
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, 0) > 0 && (p.revents & POLLIN) != 0;
  }

  // Accepts the waiting connection and returns the bytes it has sent so far (not waiting for
  // more); nullopt when none is waiting.
  std::optional<std::string> accept_and_read() {
    if (!connection_pending()) return std::nullopt;
    accepted_ = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (accepted_ < 0) throw std::system_error(errno, std::generic_category(), "accept");
    std::string bytes;
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::recv(accepted_, buffer, sizeof buffer, 0);
      if (n <= 0) break;
      bytes.append(buffer, static_cast<std::size_t>(n));
    }
    return bytes;
  }

 private:
  int fd_;
  int accepted_ = -1;
  std::uint16_t port_ = 0;
};

}  // namespace palp::testing
