#include "command_context.hpp"

#include <exception>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>

#include "map_report.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::cli {

DeviceFailure::DeviceFailure(devices::DeviceError error, std::string hint)
    : std::runtime_error(error.describe()), error_(std::move(error)), hint_(std::move(hint)) {}

int report_exception(std::ostream& err) {
  try {
    throw;
  } catch (const UsageError& e) {
    err << "palpate: " << e.what() << "\n";
    return kExitUsage;
  } catch (const scan::NothingToMapError& e) {
    err << "palpate: " << e.what() << "\n";
    return kExitFailure;
  } catch (const DeviceFailure& e) {
    if (e.error().kind == devices::DeviceErrorKind::kLimit) {
      err << "palpate: " << e.what()
          << (e.hint().empty() ? "" : " (refused before sending; check " + e.hint() + ")") << "\n";
      return kExitUsage;
    }
    err << "palpate: " << e.what() << "\n";
    return kExitDevice;
  } catch (const palp::storage::StorageError& e) {
    err << "palpate: " << e.what() << "\n";
    return kExitStorage;
  } catch (const std::invalid_argument& e) {
    // Bad values reaching the model (out-of-range angles, bad config) are usage errors.
    err << "palpate: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    err << "palpate: internal error: " << e.what() << "\n";
    return kExitFailure;
  }
}

CLI::Validator database_path_check() {
  return CLI::Validator(
      [](const std::string& value) { return value.empty() ? std::string("must not be empty") : ""; },
      "FILE|URI");
}

std::string counted(long long count, const std::string& singular, const std::string& plural) {
  return std::to_string(count) + " " + (count == 1 ? singular : plural.empty() ? singular + "s" : plural);
}

}  // namespace palp::cli
