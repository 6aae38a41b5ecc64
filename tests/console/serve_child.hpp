#pragma once
// `palpate serve` as a child process (tests/support/child_process.hpp) on a loopback port the OS
// picks, with a descriptor limit (RLIMIT_NOFILE) of its own; killed and reaped when destroyed.

#include <sys/resource.h>

#include <chrono>
#include <cstdint>
#include <regex>
#include <string>
#include <vector>

#include "child_process.hpp"

namespace palp::console::testing {

class ServeChild {
 public:
  // `descriptor_limit` 0: the test's own.
  ServeChild(const std::string& db_path, std::vector<std::string> more_args, rlim_t descriptor_limit)
      : child_(args(db_path, std::move(more_args)), {.descriptor_limit = descriptor_limit}) {
    // The URL line, once it is listening.
    const auto line = child_.read_line(std::chrono::seconds(60));
    std::smatch m;
    if (line && std::regex_search(*line, m, std::regex(R"(http://127\.0\.0\.1:(\d+)/)")))
      port_ = static_cast<std::uint16_t>(std::stoi(m[1].str()));
  }

  // 0 when it printed no URL.
  std::uint16_t port() const { return port_; }
  pid_t pid() const { return child_.pid(); }

 private:
  static std::vector<std::string> args(const std::string& db_path, std::vector<std::string> more_args) {
    std::vector<std::string> a =
        ::palp::testing::palpate_args({"serve", "--db", db_path, "--listen", "127.0.0.1:0"});
    a.insert(a.end(), more_args.begin(), more_args.end());
    return a;
  }

  ::palp::testing::ChildProcess child_;
  std::uint16_t port_ = 0;
};

}  // namespace palp::console::testing
