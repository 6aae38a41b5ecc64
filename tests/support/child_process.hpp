#pragma once
// The one child-process helper of the suites: a program (usually the real palpate executable)
// run with fork/exec, its stdout either a pipe read line by line or a file, its stderr a file or
// /dev/null; optionally with a descriptor or file-size limit, standard input from /dev/null, or
// as another user. Killed (SIGKILL) and reaped when destroyed if it is still running, so a
// failing test leaks no process.
//
//   ChildProcess sim(palpate_args({"sim", "--config", path}));   // stdout: a pipe
//   const auto line = sim.read_line(std::chrono::seconds(60));    // nullopt: EOF or deadline
//   sim.send(SIGTERM);
//   EXPECT_EQ(sim.wait_for(std::chrono::seconds(60)), 0);         // -1: still running
//
//   ChildProcess scan(palpate_args({"scan", ...}), dir.file("out"), dir.file("err"));

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace palp::testing {

// How a child runs, besides its arguments and where its output goes.
struct ChildOptions {
  // RLIMIT_FSIZE in bytes (negative: none): a write beyond it fails with EFBIG, as on a full
  // disk (SIGXFSZ is ignored, so the program sees the error).
  long long file_size_limit = -1;
  // Run as this user and group (negative: as the test): permission bits bind an unprivileged
  // user, whereas root ignores them.
  long long uid = -1;
  // Standard input from /dev/null (not a terminal, whatever the test runs under).
  bool null_stdin = false;
  // RLIMIT_NOFILE (0: the test's own).
  rlim_t descriptor_limit = 0;
};

// The exit code of a child whose setup failed (e.g. it may not change its user).
inline constexpr int kChildSetupFailed = 126;

// `args` after the palpate executable (PALP_PALPATE_EXE).
inline std::vector<std::string> palpate_args(std::vector<std::string> args) {
  args.insert(args.begin(), PALP_PALPATE_EXE);
  return args;
}

class ChildProcess {
 public:
  // stdout: a pipe (read_line); stderr: /dev/null.
  explicit ChildProcess(std::vector<std::string> args, const ChildOptions& options = {})
      : args_(std::move(args)) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    start(fds[1], -1, options);
    ::close(fds[1]);
    out_fd_ = fds[0];
  }
  // stdout and stderr to these files (created or truncated).
  ChildProcess(std::vector<std::string> args, const std::string& out_path, const std::string& err_path,
               const ChildOptions& options = {})
      : args_(std::move(args)) {
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out < 0 || err < 0) {
      if (out >= 0) ::close(out);
      if (err >= 0) ::close(err);
      throw std::runtime_error("cannot create " + out_path + " or " + err_path);
    }
    start(out, err, options);
    ::close(out);
    ::close(err);
  }
  ~ChildProcess() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  bool started() const { return pid_ > 0; }
  bool running() const { return pid_ > 0 && !reaped_; }

  // One line of its stdout pipe (without '\n'), or nullopt at end of file or once `timeout`
  // has passed without a whole line.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (const auto nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      if (out_fd_ < 0) return std::nullopt;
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

  // Reads stdout lines until one satisfies `pred` (returned) or the stream ends or `timeout`.
  template <typename Pred>
  std::optional<std::string> read_line_until(Pred pred, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto line = read_line(left);
      if (!line || pred(*line)) return line;
    }
  }

  // It has a handler installed for `signal_number` now (SigCgt of /proc/PID/status): a test
  // waits on this before it sends a signal the program is to handle, rather than on a guess
  // of how long the program takes to get there.
  bool catches(int signal_number) const {
    if (!running()) return false;
    std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("SigCgt:", 0) != 0) continue;
      const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
      return ((mask >> (signal_number - 1)) & 1ULL) != 0;
    }
    return false;
  }

  void send(int signal_number) {
    if (running()) ::kill(pid_, signal_number);
  }

  // Waits up to `timeout` for it to end; returns its exit code, 128 + signal if a signal killed
  // it, or -1 if it is still running then. Asked again after it ended, the same code.
  int wait_for(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (reaped_) return exit_code_;
      if (pid_ <= 0) return -1;
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        reaped_ = true;
        exit_code_ =
            WIFEXITED(status) ? WEXITSTATUS(status) : (WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -2);
        return exit_code_;
      }
      if (std::chrono::steady_clock::now() >= deadline) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // polls waitpid for the exit
    }
  }

  // SIGTERM, then SIGKILL if it has not ended within `grace`.
  int stop(std::chrono::milliseconds grace = std::chrono::seconds(30)) {
    if (!running()) return reaped_ ? exit_code_ : -3;
    ::kill(pid_, SIGTERM);
    const int code = wait_for(grace);
    if (code != -1) return code;
    ::kill(pid_, SIGKILL);
    return wait_for(std::chrono::seconds(60));
  }

  int kill9() {
    if (reaped_) return exit_code_;  // its pid may belong to another process by now
    ::kill(pid_, SIGKILL);
    return wait_for(std::chrono::seconds(60));
  }

 private:
  // `out_fd`/`err_fd` become the child's stdout/stderr (-1: /dev/null).
  void start(int out_fd, int err_fd, const ChildOptions& options) {
    // Everything the child needs is prepared before fork: only exec-safe calls after it.
    std::vector<char*> argv;
    argv.reserve(args_.size() + 1);
    for (auto& a : args_) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int null_out = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    const int null_in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (null_out < 0 || null_in < 0) throw std::runtime_error("cannot open /dev/null");
    const rlimit files{options.descriptor_limit, options.descriptor_limit};
    const rlimit size{static_cast<rlim_t>(options.file_size_limit),
                      static_cast<rlim_t>(options.file_size_limit)};
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      // dup2 clears close-on-exec on the copy.
      if (::dup2(out_fd < 0 ? null_out : out_fd, STDOUT_FILENO) < 0) ::_exit(kChildSetupFailed);
      if (::dup2(err_fd < 0 ? null_out : err_fd, STDERR_FILENO) < 0) ::_exit(kChildSetupFailed);
      if (options.null_stdin && ::dup2(null_in, STDIN_FILENO) < 0) ::_exit(kChildSetupFailed);
      if (options.descriptor_limit > 0 && ::setrlimit(RLIMIT_NOFILE, &files) != 0) ::_exit(kChildSetupFailed);
      if (options.file_size_limit >= 0) {
        ::signal(SIGXFSZ, SIG_IGN);
        if (::setrlimit(RLIMIT_FSIZE, &size) != 0) ::_exit(kChildSetupFailed);
      }
      if (options.uid >= 0) {
        const auto id = static_cast<uid_t>(options.uid);
        if (::geteuid() == 0 && ::setgroups(0, nullptr) != 0) ::_exit(kChildSetupFailed);
        if (::setgid(static_cast<gid_t>(id)) != 0 || ::setuid(id) != 0) ::_exit(kChildSetupFailed);
      }
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(null_out);
    ::close(null_in);
  }

  std::vector<std::string> args_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool reaped_ = false;
  int exit_code_ = -1;
  std::string buffer_;
};

}  // namespace palp::testing
