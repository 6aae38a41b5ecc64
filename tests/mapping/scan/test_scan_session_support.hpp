#pragma once
// The one scan harness of the probe-cycle, session and strategy tests: a scan config from a
// fixture (with textual edits), the rig open_rig() builds for it (the simulator included, so tests
// can read its ground truth), and a scan database in a fresh temporary folder. The scan is
// created, run and resumed through the product's own path (ScanLifecycle, scan_lifecycle.hpp):
// the same rows, events and resume as `palpate scan`.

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
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "palp/devices/sim/simulator.hpp"
#include "palp/mapping/rig/rig_factory.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/plan/sequence_factory.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/mapping/scan/session/scan_lifecycle.hpp"
#include "palp/mapping/scan/session/session_core.hpp"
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

// The simulator seeds a statistical test runs (its noise, drift and modulus field): one scan's
// medians scatter with their draw as much as the tolerances they are held to, so such a test
// holds the median over these seeds (the estimator's bias) to the tolerance, and each seed to a
// wider band (its scatter).
inline constexpr int kSeeds[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};

// A fixture's text with its [simulator] seed (`seed = 7` in the fixtures) set to `seed`.
inline std::string with_seed(const std::string& text, int seed) {
  return edit(text, "seed = 7", "seed = " + std::to_string(seed));
}

// fixtures/uniform_phantom.toml cut to an 8 x 4 mm region (45 points), its silicone of
// `modulus_kpa` and `thickness_mm` ([sample] told the same), tilted by `tilt_x_deg` about y,
// searched from 8 mm over 25 mm.
inline std::string small_uniform_phantom(double modulus_kpa, double thickness_mm, double tilt_x_deg) {
  std::string text = edit(read_fixture("uniform_phantom.toml"), "size_mm = [80, 25]", "size_mm = [8, 4]");
  text = edit(text, "youngs_modulus_kpa = 90", "youngs_modulus_kpa = " + std::to_string(modulus_kpa));
  text = edit(text, "thickness_mm = 15", "thickness_mm = " + std::to_string(thickness_mm));
  text = edit(text, "poisson_ratio = 0.5", "poisson_ratio = 0.5\ntilt_x_deg = " + std::to_string(tilt_x_deg));
  text = edit(text, "safe_z_mm = 15", "safe_z_mm = 8");
  text = edit(text, "search_range_mm = 15", "search_range_mm = 25");
  return edit(text, "thickness_mm  = 15", "thickness_mm  = " + std::to_string(thickness_mm));  // [sample]
}

using TempFolder = ::palp::testing::ScratchDir;

// One scan: config, simulated rig, database, the scan recorded by ScanLifecycle::begin. Each
// run() after the first resumes the scan as a new `palpate scan --resume` would (a new lifecycle
// on the stored scan); `open()` gives a fresh simulator first, as a new process would have. The
// lifecycle is handed the harness's rig, so what a test does to the simulator before a run holds.
class ScanHarness {
 public:
  explicit ScanHarness(const std::string& config_text)
      : ScanHarness(parse_scan_config(config_text, "test")) {}
  // A config the test changed after parsing (calibrations), kept in memory for every run.
  explicit ScanHarness(ScanConfig config) : config_(std::move(config)), plan_(plan_scan(config_)) {
    open();
    life_.emplace(config_, db_path().string(), "test");
    auto id = life_->begin(opener());
    if (!id) throw std::runtime_error("begin: " + id.error().describe());
    scan_id_ = *id;
    // The tests' own connection, to look at what the scan stored (from any thread).
    db_.emplace(storage::Database::open(db_path()));
    repo_.emplace(*db_);
  }

  void open() {
    life_.reset();    // the lifecycle borrows the rig: it goes first
    opened_.reset();  // the old simulator goes first: only one sim backend at a time
    auto rig = rig::open_rig(config_);
    if (!rig) throw std::runtime_error("open_rig: " + rig.error().describe());
    opened_.emplace(std::move(*rig));
  }

  // What a run is handed besides the stop (ScanControls).
  struct Controls {
    SessionCore::ProgressCallback on_progress;
    const std::atomic<bool>* pause = nullptr;
    SessionCore::EventCallback on_event;
  };
  ScanResult run(const std::atomic<bool>& stop, const SessionCore::ProgressCallback& on_progress = {}) {
    Controls controls;
    controls.on_progress = on_progress;
    return run(stop, controls);
  }
  // A database failure mid-run is thrown (after the lifecycle has marked the scan, if it could).
  ScanResult run(const std::atomic<bool>& stop, const Controls& controls) {
    if (!life_) {
      ran_.reset();  // its run lock goes with it
      // A resume: the stored scan's row, with the config as the test made it (the stored text parses
      // to the same); ScanRefused is find_scan_to_resume's, which would refuse a complete scan that a
      // test runs again.
      life_.emplace(ScanToResume{*repo_->get_scan(scan_id_), config_}, std::vector<std::string>{},
                    db_path().string(), "test");
      auto id = life_->begin(opener());
      if (!id) throw std::runtime_error("begin: " + id.error().describe());
    }
    ScanControls scan_controls{.stop = &stop,
                               .pause = controls.pause,
                               .on_progress = controls.on_progress,
                               .on_event = controls.on_event,
                               .on_storage_failure = {}};
    ScanOutcome outcome = life_->run(scan_controls);
    ran_.emplace(std::move(*life_));  // its sequence stays for the test to look at
    life_.reset();
    if (outcome.storage_failure) throw *outcome.storage_failure;
    return outcome.result;
  }
  ScanResult run() {
    const std::atomic<bool> never{false};
    return run(never);
  }
  // A continuous scan's run: the config's strategy is what runs.
  ScanResult run_continuous(const std::atomic<bool>& stop,
                            const SessionCore::ProgressCallback& on_progress = {}) {
    return run(stop, on_progress);
  }
  // The probe sequence of the next run (before it), else of the last (until the next begins).
  ProbeSequence& sequence() { return *(life_ ? life_->start() : ran_->start()).sequence; }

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
  ScanLifecycle::RigOpener opener() {
    return [this](const ScanConfig&,
                  const devices::factory::PositionerOpenOptions&) -> devices::Expected<rig::Rig> {
      return opened_->rig();
    };
  }

  TempFolder folder_;
  ScanConfig config_;
  ScanPlan plan_;
  std::optional<rig::OpenedRig> opened_;
  std::optional<ScanLifecycle> life_;  // the next run's (begun)
  std::optional<ScanLifecycle> ran_;   // the last run's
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
