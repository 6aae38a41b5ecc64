#include "palp/mapping/scan/plan/sequence_factory.hpp"

#include <stdexcept>

#include "palp/mapping/scan/plan/adaptive_sequence.hpp"

namespace palp::scan {

std::unique_ptr<ProbeSequence> make_probe_sequence(const ScanConfig& config, const ScanPlan& plan) {
  switch (config.scan.strategy) {
    // A continuous scan slides along the raster's lines; its sequence is the grid it maps.
    case Strategy::kRaster:
    case Strategy::kContinuous: {
      std::vector<field::GridIndex> order;
      order.reserve(plan.points.size());
      for (const auto& p : plan.points) order.push_back({p.ix, p.iy});
      return std::make_unique<FixedOrderSequence>(std::move(order));
    }
    case Strategy::kAdaptive: return make_adaptive_sequence(config);
  }
  throw std::logic_error("unknown strategy");
}

}  // namespace palp::scan
