#pragma once
// `palpate serve` as a child process on a loopback port the OS picks, with a descriptor limit
// (RLIMIT_NOFILE) of its own set between fork and exec; killed (SIGKILL) and reaped when
// destroyed, so a failing test leaks no process.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace palp::console::testing {

class ServeChild {
 public:
  // `descriptor_limit` 0: the test's own.
  ServeChild(const std::string& db_path, std::vector<std::string> more_args, rlim_t descriptor_limit) {
    args_ = {PALP_PALPATE_EXE, "serve", "--db", db_path, "--listen", "127.0.0.1:0"};
    args_.insert(args_.end(), more_args.begin(), more_args.end());
    // Everything the child needs is prepared before fork: only exec-safe calls after it.
    std::vector<char*> argv;
    argv.reserve(args_.size() + 1);
    for (auto& a : args_) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int null_fd = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    int fds[2];
    if (null_fd < 0 || ::pipe2(fds, O_CLOEXEC) != 0) return;
    const rlimit limit{descriptor_limit, descriptor_limit};
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);  // dup2 clears close-on-exec on the copy
      ::dup2(null_fd, STDERR_FILENO);
      if (descriptor_limit > 0 && ::setrlimit(RLIMIT_NOFILE, &limit) != 0) ::_exit(126);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(null_fd);
    ::close(fds[1]);
    out_fd_ = fds[0];
    const auto line = read_line(std::chrono::seconds(30));
    std::smatch m;
    if (line && std::regex_search(*line, m, std::regex(R"(http://127\.0\.0\.1:(\d+)/)")))
      port_ = static_cast<std::uint16_t>(std::stoi(m[1].str()));
  }
  ~ServeChild() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
  }
  ServeChild(const ServeChild&) = delete;
  ServeChild& operator=(const ServeChild&) = delete;

  // 0 when it printed no URL.
  std::uint16_t port() const { return port_; }
  pid_t pid() const { return pid_; }

  // The CPU time the child has used so far (user and system, all its threads), in seconds.
  double cpu_seconds() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // The fields after the command name, which is in parentheses and may hold spaces.
    std::istringstream fields(text.substr(text.rfind(')') + 2));
    std::string f;
    double ticks = 0;
    for (int i = 3; i <= 15 && fields >> f; ++i) {
      if (i == 14 || i == 15) ticks += std::stod(f);  // utime, stime
    }
    return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }

 private:
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{out_fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[256];
      const ssize_t n = ::read(out_fd_, chunk, sizeof chunk);
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  std::vector<std::string> args_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::uint16_t port_ = 0;
  std::string buffer_;
};

}  // namespace palp::console::testing
