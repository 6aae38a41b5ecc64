#pragma once
// An adaptive scan on the in-process simulator for the tests: a fixture's config, its rig, a
// scratch database and a scan record, with the session run by run().

#include <atomic>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "fixtures.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/plan/adaptive_sequence.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/scan_session.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "scratch_dir.hpp"

namespace palp::scan::adaptive_testing {

using ::palp::testing::read_fixture;

using ScratchFolder = ::palp::testing::ScratchDir;

class SimulatedScan {
 public:
  explicit SimulatedScan(const std::string& config_text)
      : config_(parse_scan_config(config_text, "test")),
        db_(storage::Database::open(folder_.path() / "scan.db")),
        repo_(db_) {
    storage::NewScan scan;
    scan.strategy = to_string(config_.scan.strategy);
    scan.config_text = config_.text;
    scan.planned_points = make_adaptive_sequence(config_)->planned_points();
    scan_id_ = repo_.create_scan(scan);
    open();
  }

  // A fresh rig on a fresh simulator (what a new process after a crash would get).
  void open() {
    auto opened = rig::open_rig(config_);
    if (!opened) throw std::runtime_error(opened.error().describe());
    rig_.emplace(std::move(*opened));
  }

  // Runs the session until the sequence ends or `stop_after` samples are stored in all.
  ScanResult run(ProbeSequence& sequence, std::optional<int> stop_after = std::nullopt) {
    std::atomic<bool> stop{false};
    ScanSession session(config_, rig_->rig(), repo_, scan_id_);
    return session.run(sequence, *config_.robot.configuration, stop, [&](const ScanProgress& p) {
      if (stop_after && p.done >= *stop_after) stop.store(true);
    });
  }

  const ScanConfig& config() const { return config_; }
  storage::Repository& repo() { return repo_; }
  std::int64_t scan_id() const { return scan_id_; }
  rig::OpenedRig& rig() { return *rig_; }
  const std::filesystem::path& folder() const { return folder_.path(); }

 private:
  ScratchFolder folder_;
  ScanConfig config_;
  storage::Database db_;
  storage::Repository repo_;
  std::int64_t scan_id_ = 0;
  std::optional<rig::OpenedRig> rig_;
};

}  // namespace palp::scan::adaptive_testing
