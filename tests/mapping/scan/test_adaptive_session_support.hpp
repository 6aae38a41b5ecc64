#pragma once
// An adaptive scan on the in-process simulator for the tests: the one scan harness
// (test_scan_session_support.hpp, the product's ScanLifecycle) on a fixture's config, with the
// strategy's own sequence to look at.

#include <atomic>
#include <filesystem>
#include <optional>
#include <string>

#include "fixtures.hpp"
#include "palp/mapping/scan/plan/adaptive_sequence.hpp"
#include "test_scan_session_support.hpp"

namespace palp::scan::adaptive_testing {

using ::palp::testing::read_fixture;
using ScratchFolder = ::palp::testing::ScratchDir;

class SimulatedScan {
 public:
  explicit SimulatedScan(const std::string& config_text) : h_(config_text) {}

  // A fresh rig on a fresh simulator (what a new process after a crash would get).
  void open() { h_.open(); }

  // Runs (or resumes) the scan until its sequence ends or `stop_after` samples are stored in all.
  ScanResult run(std::optional<int> stop_after = std::nullopt) {
    std::atomic<bool> stop{false};
    return h_.run(stop, [&](const ScanProgress& p) {
      if (stop_after && p.done >= *stop_after) stop.store(true);
    });
  }
  // The strategy the next run probes with (before it), else the last run's.
  AdaptiveSequence& sequence() { return dynamic_cast<AdaptiveSequence&>(h_.sequence()); }

  const ScanConfig& config() const { return h_.config(); }
  storage::Repository& repo() { return h_.repo(); }
  std::int64_t scan_id() const { return h_.scan_id(); }
  devices::sim::World& world() { return h_.world(); }
  std::filesystem::path folder() const { return h_.db_path().parent_path(); }

 private:
  testing::ScanHarness h_;
};

}  // namespace palp::scan::adaptive_testing
