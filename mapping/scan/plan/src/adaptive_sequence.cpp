#include "palp/mapping/scan/plan/adaptive_sequence.hpp"

#include <cmath>

namespace palp::scan {

AdaptiveSequence::AdaptiveSequence(const adaptive::CandidateGrid& grid,
                                   const adaptive::AdaptivePlannerOptions& options)
    : planner_(grid, options) {}

std::optional<field::GridIndex> AdaptiveSequence::next() { return planner_.next(); }

void AdaptiveSequence::observe(const field::GridIndex& point, double stiffness_n_per_mm) {
  if (std::isfinite(stiffness_n_per_mm)) {
    planner_.observe(point, stiffness_n_per_mm);
  } else {
    planner_.skip(point);
  }
}

bool AdaptiveSequence::starts_row(const field::GridIndex& /*point*/) const {
  return planner_.probes() % planner_.grid().nx == 0;
}

adaptive::CandidateGrid candidate_grid(const RegionConfig& region) {
  return {region.nx(), region.ny(), region.step_mm};
}

std::unique_ptr<AdaptiveSequence> make_adaptive_sequence(const ScanConfig& config) {
  return std::make_unique<AdaptiveSequence>(candidate_grid(config.region), config.adaptive);
}

}  // namespace palp::scan
