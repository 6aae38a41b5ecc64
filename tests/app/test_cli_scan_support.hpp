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
#include "fixtures.hpp"
#include "scratch_dir.hpp"

namespace palp::cli::testing {

struct CliResult {
  int code = -1;
  std::string out;
  std::string err;
};

// `opener`: the device opener an embedding program passes (palp::cli::run).
inline CliResult run_cli(std::vector<std::string> args, const devices::TransportOpener* opener = nullptr) {
  args.insert(args.begin(), "palpate");
  std::vector<const char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out;
  std::ostringstream err;
  CliResult r;
  r.code = palp::cli::run(static_cast<int>(argv.size()), argv.data(), out, err, opener);
  r.out = out.str();
  r.err = err.str();
  return r;
}

using ::palp::testing::ScratchDir;

using ::palp::testing::read_file;

}  // namespace palp::cli::testing
