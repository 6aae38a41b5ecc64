#pragma once
// Runs palpate in-process and captures its output, for the scan-command tests.

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"

namespace palp::app::testing {

struct CliResult {
  int code = -1;
  std::string out;
  std::string err;
};

// `opener`: the device opener an embedding program passes (palp::app::run).
inline CliResult run_cli(std::vector<std::string> args, const devices::TransportOpener* opener = nullptr) {
  args.insert(args.begin(), "palpate");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out;
  std::ostringstream err;
  CliResult r;
  r.code = palp::app::run(static_cast<int>(argv.size()), argv.data(), out, err, opener);
  r.out = out.str();
  r.err = err.str();
  return r;
}

class ScratchDir {
 public:
  ScratchDir() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("palp_cli_scan_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace palp::app::testing
