#pragma once
// A PostgreSQL cluster of one test or benchmark of its own (tests/support/pg_cluster.sh), apart
// from the one ctest shares between the suites: stopped and removed when this goes, and by the
// script's watchdog when this process ends without that (killed, crashed), so that nothing is
// left running. `environment` is put before the script's command line (e.g. "PALP_PG_FSYNC=on").

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace palp::testing {

class PgPrivateCluster {
 public:
  // Throws std::runtime_error when the cluster cannot be started.
  explicit PgPrivateCluster(std::string state_dir, const std::string& environment = {})
      : state_(std::move(state_dir)) {
    run("PALP_PG_WATCH_PID=" + std::to_string(::getpid()) + " " + environment + " '" + script() +
        "' start '" + state_ + "' >/dev/null");
    uri_ = first_line(state_ + "/uri");
    port_ = first_line(state_ + "/port");
  }
  ~PgPrivateCluster() { std::system(("'" + script() + "' stop '" + state_ + "' >/dev/null 2>&1").c_str()); }
  PgPrivateCluster(const PgPrivateCluster&) = delete;
  PgPrivateCluster& operator=(const PgPrivateCluster&) = delete;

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
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    return line;
  }
  std::string state_;
  std::string uri_;
  std::string port_;
};

}  // namespace palp::testing
