#include "palp/storage/records.hpp"

#include <stdexcept>

namespace palp::storage {

const char* to_string(ScanStatus status) {
  switch (status) {
    case ScanStatus::kRunning: return "running";
    case ScanStatus::kComplete: return "complete";
    case ScanStatus::kInterrupted: return "interrupted";
    case ScanStatus::kFailed: return "failed";
  }
  return "failed";
}

ScanStatus scan_status_from_string(const std::string& text) {
  if (text == "running") return ScanStatus::kRunning;
  if (text == "complete") return ScanStatus::kComplete;
  if (text == "interrupted") return ScanStatus::kInterrupted;
  if (text == "failed") return ScanStatus::kFailed;
  throw std::invalid_argument("unknown scan status '" + text + "'");
}

const char* to_string(EventLevel level) {
  switch (level) {
    case EventLevel::kDebug: return "debug";
    case EventLevel::kInfo: return "info";
    case EventLevel::kWarning: return "warning";
    case EventLevel::kError: return "error";
  }
  return "error";
}

EventLevel event_level_from_string(const std::string& text) {
  if (text == "debug") return EventLevel::kDebug;
  if (text == "info") return EventLevel::kInfo;
  if (text == "warning") return EventLevel::kWarning;
  if (text == "error") return EventLevel::kError;
  throw std::invalid_argument("unknown event level '" + text + "'");
}

}  // namespace palp::storage
