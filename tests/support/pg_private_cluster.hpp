#pragma once
// A PostgreSQL cluster of one test (or one benchmark) of its own (tests/support/pg_cluster.sh),
// stopped and removed whatever happens, for what the shared cluster must not undergo: a server
// lost (crash) and started again. Its watchdog watches this process: killed, it leaves no server
// behind either.

#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "fixtures.hpp"
#include "scratch_dir.hpp"

namespace palp::testing {

class PrivateCluster {
 public:
  explicit PrivateCluster(const ScratchDir& dir) : state_(dir.file("pg_state")) {
    run("PALP_PG_WATCH_PID=" + std::to_string(::getpid()) + " '" + script() + "' start '" + state_ +
        "' >/dev/null");
    uri_ = first_line(state_ + "/uri");
    port_ = first_line(state_ + "/port");
  }
  ~PrivateCluster() { std::system(("'" + script() + "' stop '" + state_ + "' >/dev/null 2>&1").c_str()); }
  PrivateCluster(const PrivateCluster&) = delete;
  PrivateCluster& operator=(const PrivateCluster&) = delete;

  const std::string& uri() const { return uri_; }
  const std::string& port() const { return port_; }
  // The server lost as a crash or a pulled cable loses it: no goodbye to its clients.
  void crash() { run("'" + script() + "' crash '" + state_ + "'"); }
  void restart() { run("'" + script() + "' restart '" + state_ + "'"); }

 private:
  static std::string script() { return std::string(PALP_TESTS_DIR) + "/support/pg_cluster.sh"; }
  static void run(const std::string& command) {
    if (std::system(command.c_str()) != 0) throw std::runtime_error("failed: " + command);
  }
  static std::string first_line(const std::string& path) {
    std::string text = read_file(path);
    while (!text.empty() && text.back() == '\n') text.pop_back();
    return text;
  }
  std::string state_;
  std::string uri_;
  std::string port_;
};

}  // namespace palp::testing
