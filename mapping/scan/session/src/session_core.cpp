#include "palp/mapping/scan/session/session_core.hpp"

#include "palp/mapping/scan/session/continuous_session.hpp"
#include "palp/mapping/scan/session/scan_session.hpp"

namespace palp::scan {

void SessionCore::log(storage::EventLevel level, const std::string& kind, const std::string& message) {
  repository_.log_event(scan_id_, level, kind, message);
  if (on_event_) on_event_(level, kind, message);
}

std::unique_ptr<SessionCore> make_session(const ScanConfig& config, rig::Rig rig,
                                          storage::Repository& repository, std::int64_t scan_id) {
  switch (config.scan.strategy) {
    case Strategy::kContinuous: return std::make_unique<ContinuousSession>(config, rig, repository, scan_id);
    case Strategy::kRaster:
    case Strategy::kAdaptive: break;
  }
  return std::make_unique<ScanSession>(config, rig, repository, scan_id);
}

}  // namespace palp::scan
