#pragma once
// The adaptive strategy as a ProbeSequence: the scan session asks an AdaptivePlanner for the
// next grid point and feeds every result back, so an adaptive scan shares the raster's probe
// loop, storage, resume and safety behaviour. A flagged probe (NaN stiffness) is skipped: never
// chosen again, not modelled. Resume replays the stored samples in probe order through
// observe(); the planner is deterministic, so the scan continues exactly as it would have.

#include <memory>

#include "palp/mapping/adaptive/adaptive_planner.hpp"
#include "palp/mapping/scan/plan/probe_sequence.hpp"
#include "palp/mapping/scan/scan_config.hpp"

namespace palp::scan {

class AdaptiveSequence final : public ProbeSequence {
 public:
  // Throws std::invalid_argument for an invalid grid or options.
  AdaptiveSequence(const adaptive::CandidateGrid& grid, const adaptive::AdaptivePlannerOptions& options);

  std::optional<field::GridIndex> next() override;
  // NaN (or any non-finite value): the point is skipped. Throws std::invalid_argument for a point
  // outside the grid or one already observed.
  void observe(const field::GridIndex& point, double stiffness_n_per_mm) override;
  int planned_points() const override { return planner_.budget(); }
  // Every nx probes, so that the "every_row" tare policy tares as often as in a raster.
  bool starts_row(const field::GridIndex& point) const override;
  const char* strategy_name() const override { return "adaptive"; }

  [[nodiscard]] adaptive::AdaptivePlanner& planner() { return planner_; }
  [[nodiscard]] const adaptive::AdaptivePlanner& planner() const { return planner_; }

 private:
  adaptive::AdaptivePlanner planner_;
};

// The candidate grid of a scan's region (nx x ny at region.step_mm, index 0 at region.origin_mm).
[[nodiscard]] adaptive::CandidateGrid candidate_grid(const RegionConfig& region);

// The adaptive sequence a configuration asks for: its region's grid and its [adaptive] table.
// Throws core::ConfigError("adaptive.<key>", reason) for a bad table.
[[nodiscard]] std::unique_ptr<AdaptiveSequence> make_adaptive_sequence(const ScanConfig& config);

}  // namespace palp::scan
