#pragma once
// Raster and adaptive: the points of the run's ProbeSequence probed one by one with a ProbeCycle,
// each sample committed before the next probe starts. Resuming replays the stored samples into
// the sequence first, so the completed points are skipped and an adaptive strategy sees what it
// saw before. A probe whose indentation or readings a feed hold interrupted is measured again
// (probe_cycle.hpp); one the stop cut short is probed again on resume.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "palp/mapping/scan/plan/probe_sequence.hpp"
#include "palp/mapping/scan/probe/probe_cycle.hpp"
#include "palp/mapping/scan/session/session_strategy.hpp"

namespace palp::scan::detail {

class PointStrategy final : public SessionStrategy {
 public:
  void resume(SessionRun& run) override;
  devices::Expected<StepEnd> prepare(SessionRun& run) override;
  bool next(SessionRun& run) override;
  devices::Expected<StepEnd> run_unit(SessionRun& run) override;
  devices::Status finish(SessionRun& run) override;
  void conclude(SessionRun& run) override;
  devices::Status retract(SessionRun& run, Why why) override;

  std::string paused_message() const override;
  std::string retract_failed_message() const override;
  std::string stopped_message(bool in_unit) const override;
  std::string held_in_unit_note() const override;
  std::string complete_message() const override;
  void report(ScanResult& result) const override;

 private:
  std::unique_ptr<ProbeCycle> cycle_;      // from prepare(), once the robot holds psi
  std::optional<field::GridIndex> point_;  // the one next() picked
  std::int64_t order_ = 0;                 // the next sample's probe_order
  int done_ = 0;                           // samples stored, this run's and before
  int probed_ = 0;                         // this run's
  bool tared_once_ = false;
  std::vector<core::Vector3> stored_contacts_;  // a resumed run's fitted contacts, stage (x, y, z) mm
};

// The stage position (mm) of grid point (ix, iy) of the region.
std::pair<double, double> grid_point_mm(const RegionConfig& region, int ix, int iy);

}  // namespace palp::scan::detail
