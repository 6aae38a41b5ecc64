#pragma once
// Scan sessions on the in-process simulator for the probe-cycle and session tests: a scan
// config from a fixture (with textual edits), the rig open_rig() builds for it (the
// simulator included, so tests can read its ground truth), and a scan database in a
// fresh temporary folder.

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/sequence_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/continuous_session.hpp"
#include "palp/mapping/scan/session/scan_session.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "scratch_dir.hpp"
#include "sim_truth.hpp"

namespace palp::scan::testing {

using ::palp::testing::read_fixture;

// Replaces the one occurrence of `from` (throws if it is absent, so a fixture edit that no
// longer applies fails loudly instead of silently testing the unedited config).
inline std::string edit(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("fixture text not found: " + from);
  if (text.find(from, at + 1) != std::string::npos)
    throw std::runtime_error("fixture text not unique: " + from);
  text.replace(at, from.size(), to);
  return text;
}

using TempFolder = ::palp::testing::ScratchDir;

// One scan: config, simulated rig, database, a scan row. `reopen_rig()` gives a fresh
// simulator (as a new process would have) for resume tests.
class ScanHarness {
 public:
  explicit ScanHarness(const std::string& config_text)
      : config_(parse_scan_config(config_text, "test")), plan_(plan_scan(config_)) {
    open();
    db_.emplace(storage::Database::open(folder_ / "scan.db"));
    repo_.emplace(*db_);
    storage::NewScan scan;
    scan.sample_name = config_.scan.sample_name;
    scan.config_text = config_.text;
    scan.software_version = "test";
    scan.strategy = to_string(config_.scan.strategy);
    scan.planned_points = static_cast<std::int64_t>(plan_.points.size());
    scan_id_ = repo_->create_scan(scan);
  }

  void open() {
    opened_.reset();  // the old simulator goes first: only one sim backend at a time
    auto rig = rig::open_rig(config_);
    if (!rig) throw std::runtime_error("open_rig: " + rig.error().describe());
    opened_.emplace(std::move(*rig));
  }

  ScanResult run(const std::atomic<bool>& stop, const ScanSession::ProgressCallback& on_progress = {}) {
    auto sequence = make_probe_sequence(config_, plan_);
    ScanSession session(config_, opened_->rig(), *repo_, scan_id_);
    return session.run(*sequence, psi(), stop, on_progress);
  }
  ScanResult run() {
    const std::atomic<bool> never{false};
    return run(never);
  }
  // A continuous scan's session (continuous_session.hpp) on the same rig and scan row.
  ScanResult run_continuous(const std::atomic<bool>& stop,
                            const ContinuousSession::ProgressCallback& on_progress = {}) {
    ContinuousSession session(config_, opened_->rig(), *repo_, scan_id_);
    return session.run(psi(), stop, on_progress);
  }

  core::Configuration psi() const { return *config_.robot.configuration; }
  const ScanConfig& config() const { return config_; }
  const ScanPlan& plan() const { return plan_; }
  rig::Rig rig() { return opened_->rig(); }
  devices::sim::Simulator& sim() { return *opened_->simulator; }
  devices::sim::World& world() { return opened_->simulator->world(); }
  storage::Repository& repo() { return *repo_; }
  std::int64_t scan_id() const { return scan_id_; }
  std::vector<storage::SampleRecord> samples() { return repo_->list_samples(scan_id_); }
  storage::ScanStatus status() { return repo_->get_scan(scan_id_)->status; }
  std::filesystem::path db_path() const { return folder_ / "scan.db"; }

  // Stage Z now (mm).
  double stage_z_mm() {
    auto p = opened_->stage->position_m();
    if (!p) throw std::runtime_error("stage position: " + p.error().describe());
    return (*p)(2) * 1e3;
  }

 private:
  TempFolder folder_;
  ScanConfig config_;
  ScanPlan plan_;
  std::optional<rig::OpenedRig> opened_;
  std::optional<storage::Database> db_;
  std::optional<storage::Repository> repo_;
  std::int64_t scan_id_ = 0;
};

// Every grid point of the plan has exactly one sample.
using palp::testing::expected_contact_z_mm;

inline void expect_one_sample_per_point(const std::vector<storage::SampleRecord>& samples,
                                        const ScanPlan& plan) {
  std::set<storage::GridIndex> seen;
  for (const auto& s : samples) {
    EXPECT_TRUE(seen.insert({s.ix, s.iy}).second) << "duplicate sample at (" << s.ix << ", " << s.iy << ")";
  }
  EXPECT_EQ(samples.size(), plan.points.size());
  for (const auto& p : plan.points)
    EXPECT_EQ(seen.count({p.ix, p.iy}), 1u) << "no sample at (" << p.ix << ", " << p.iy << ")";
}

}  // namespace palp::scan::testing
