#pragma once
// Points palpate's lock folder (PALPATE_LOCK_DIR: the rig locks and the scans' run locks) at a
// folder of the test's own while it lives, so that a test never meets the locks of another
// test or of a palpate running on the host. Children started meanwhile inherit it.

#include <cstdlib>
#include <optional>
#include <string>

namespace palp::testing {

class ScopedLockDir {
 public:
  explicit ScopedLockDir(const std::string& dir) {
    if (const char* old = std::getenv("PALPATE_LOCK_DIR")) previous_ = old;
    ::setenv("PALPATE_LOCK_DIR", dir.c_str(), 1);
  }
  ~ScopedLockDir() {
    if (previous_) {
      ::setenv("PALPATE_LOCK_DIR", previous_->c_str(), 1);
    } else {
      ::unsetenv("PALPATE_LOCK_DIR");
    }
  }
  ScopedLockDir(const ScopedLockDir&) = delete;
  ScopedLockDir& operator=(const ScopedLockDir&) = delete;

 private:
  std::optional<std::string> previous_;
};

}  // namespace palp::testing
