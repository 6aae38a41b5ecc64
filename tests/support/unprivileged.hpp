#pragma once
// Read-only media in tests. Permission bits (a folder chmod 0555) bind an ordinary user but not
// root, and CI runs the tests as root; so the code under test runs in a forked child that, when
// the test is root, first becomes an unprivileged user (nobody), for whom the bits hold.

#include <grp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <functional>

namespace palp::testing {

// The user an unprivileged child becomes when the test runs as root; -1: stay the test's user.
inline long long unprivileged_user() { return ::geteuid() == 0 ? 65534 : -1; }

// What run_unprivileged returns when the child could not change its user.
inline constexpr int kCannotDropPrivileges = 126;

// Runs `body` in a forked child (as unprivileged_user()) and returns its result (0..125), or
// kCannotDropPrivileges. `body` must not throw; gtest assertions in it do not reach the parent.
inline int run_unprivileged(const std::function<int()>& body) {
  const pid_t pid = ::fork();
  if (pid < 0) return kCannotDropPrivileges;
  if (pid == 0) {
    const long long user = unprivileged_user();
    if (user >= 0) {
      const auto id = static_cast<uid_t>(user);
      if (::setgroups(0, nullptr) != 0 || ::setgid(static_cast<gid_t>(id)) != 0 || ::setuid(id) != 0) {
        ::_exit(kCannotDropPrivileges);
      }
    }
    int code = 125;
    try {
      code = body();
    } catch (...) {
      code = 124;
    }
    ::_exit(code);
  }
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return 123;
  return WEXITSTATUS(status);
}

// chmod 0555: readable and searchable, not writable (for the unprivileged child).
inline void make_read_only(const std::filesystem::path& p) {
  namespace fs = std::filesystem;
  fs::permissions(p, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                         fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
}

}  // namespace palp::testing
