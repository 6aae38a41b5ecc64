#pragma once
// The real palpate executable as a child process (fork/exec), with bounded waits, for the
// scan end-to-end and kill-and-resume tests.

#include <fcntl.h>
#include <grp.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>

namespace palp::cli::testing {

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

inline std::string fixture(const std::string& name) {
  return read_text(std::string(PALP_FIXTURES_DIR) + "/" + name);
}

inline std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("text not found: " + from);
  text.replace(at, from.size(), to);
  return text;
}

// How a child runs, besides its arguments.
struct ChildSetup {
  // RLIMIT_FSIZE in bytes (negative: none): a write beyond it fails with EFBIG, as on a full
  // disk (SIGXFSZ is ignored, so the program sees the error).
  long long file_size_limit = -1;
  // Run as this user and group (negative: as the test): permission bits bind an unprivileged
  // user, whereas root ignores them.
  long long uid = -1;
  // Standard input from /dev/null (not a terminal, whatever the test runs under).
  bool null_stdin = false;
};

// The exit code of a child whose setup failed (e.g. it may not change its user).
inline constexpr int kChildSetupFailed = 126;

// A running child; the destructor kills it (SIGKILL) if it is still running.
class Child {
 public:
  // stdout and stderr go to the given files.
  Child(const std::vector<std::string>& args, const std::string& out_path, const std::string& err_path,
        const ChildSetup& setup = {}) {
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (out < 0 || err < 0) ::_exit(127);
      ::dup2(out, STDOUT_FILENO);
      ::dup2(err, STDERR_FILENO);
      if (setup.null_stdin) {
        const int in = ::open("/dev/null", O_RDONLY);
        if (in < 0 || ::dup2(in, STDIN_FILENO) < 0) ::_exit(kChildSetupFailed);
      }
      if (setup.file_size_limit >= 0) {
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{static_cast<rlim_t>(setup.file_size_limit),
                           static_cast<rlim_t>(setup.file_size_limit)};
        if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(kChildSetupFailed);
      }
      if (setup.uid >= 0) {
        const auto id = static_cast<uid_t>(setup.uid);
        if (::geteuid() == 0 && ::setgroups(0, nullptr) != 0) ::_exit(kChildSetupFailed);
        if (::setgid(static_cast<gid_t>(id)) != 0 || ::setuid(id) != 0) ::_exit(kChildSetupFailed);
      }
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0 && !reaped_; }

  // Waits up to `timeout`; returns the exit code, 128 + signal if killed by one, or -1 on
  // timeout (the child is then still running).
  int wait_for(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (reaped_) return exit_code_;  // asked again after it ended
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        reaped_ = true;
        exit_code_ =
            WIFEXITED(status) ? WEXITSTATUS(status) : (WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -2);
        return exit_code_;
      }
      if (std::chrono::steady_clock::now() >= deadline) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  // SIGTERM, then SIGKILL if it has not ended within `grace`.
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000)) {
    if (!running()) return -3;
    ::kill(pid_, SIGTERM);
    const int code = wait_for(grace);
    if (code != -1) return code;
    ::kill(pid_, SIGKILL);
    return wait_for(std::chrono::milliseconds(5000));
  }

  int kill9() {
    if (reaped_) return exit_code_;  // its pid may belong to another process by now
    ::kill(pid_, SIGKILL);
    return wait_for(std::chrono::milliseconds(5000));
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int exit_code_ = -1;
};

struct ExeResult {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs palpate to completion (bounded) and returns its exit code and output.
inline ExeResult run_exe(const std::vector<std::string>& args, const std::string& scratch_prefix,
                         std::chrono::milliseconds timeout = std::chrono::seconds(60),
                         const ChildSetup& setup = {}) {
  std::vector<std::string> full{PALP_PALPATE_EXE};
  full.insert(full.end(), args.begin(), args.end());
  const std::string out = scratch_prefix + ".out";
  const std::string err = scratch_prefix + ".err";
  ExeResult r;
  {
    Child child(full, out, err, setup);
    r.code = child.wait_for(timeout);
  }
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

struct StoredSample {
  std::int64_t id = 0;
  int ix = 0;
  int iy = 0;
};

// The samples of a scan, read directly with SQLite (read-only, like an outside observer).
inline std::vector<StoredSample> stored_samples(const std::string& db_path, std::int64_t scan_id) {
  SQLite::Database db(db_path, SQLite::OPEN_READONLY);
  db.setBusyTimeout(5000);
  SQLite::Statement q(db, "SELECT id, ix, iy FROM samples WHERE scan_id = ? ORDER BY probe_order");
  q.bind(1, static_cast<std::int64_t>(scan_id));
  std::vector<StoredSample> out;
  while (q.executeStep())
    out.push_back({q.getColumn(0).getInt64(), q.getColumn(1).getInt(), q.getColumn(2).getInt()});
  return out;
}

// "" when the database or the scan does not exist (yet): a process killed while it created the
// file leaves it without tables.
inline std::string scan_status(const std::string& db_path, std::int64_t scan_id) {
  if (!std::filesystem::exists(db_path)) return "";
  SQLite::Database db(db_path, SQLite::OPEN_READONLY);
  db.setBusyTimeout(5000);
  if (!db.tableExists("scans")) return "";
  SQLite::Statement q(db, "SELECT status FROM scans WHERE id = ?");
  q.bind(1, static_cast<std::int64_t>(scan_id));
  if (!q.executeStep()) return "";
  return q.getColumn(0).getString();
}

}  // namespace palp::cli::testing
