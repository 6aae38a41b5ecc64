// One mapping from what went wrong to the exit code, in command_context.cpp: the user's mistakes are 2,
// devices 3, storage 4, and palpate's own faults (a broken invariant) are internal errors with
// exit 1, never passed off as the user's mistake.

#include <sqlite3.h>

#include <sstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::cli {
namespace {

using ::testing::HasSubstr;

template <typename E>
std::pair<int, std::string> report(const E& exception) {
  std::ostringstream err;
  try {
    throw exception;
  } catch (...) {
    const int code = report_exception(err);
    return {code, err.str()};
  }
}

TEST(CliExitCodes, UsageErrorsAreTwo) {
  const auto [code, text] = report(UsageError("--feed: must be > 0"));
  EXPECT_EQ(code, kExitUsage);
  EXPECT_EQ(text, "palpate: --feed: must be > 0\n");
  EXPECT_EQ(report(std::invalid_argument("theta_L outside [0, 90] deg")).first, kExitUsage);
}

TEST(CliExitCodes, DeviceFailuresAreThreeAndNameTheDevice) {
  const auto [code, text] = report(
      DeviceFailure(devices::make_error(devices::DeviceErrorKind::kTimeout, "stage", "no answer to '?'")));
  EXPECT_EQ(code, kExitDevice);
  EXPECT_THAT(text, HasSubstr("stage"));
  EXPECT_THAT(text, HasSubstr("no answer to '?'"));
  EXPECT_EQ(text.find('\n'), text.size() - 1) << "one line: " << text;
}

TEST(CliExitCodes, ATargetRefusedBeforeSendingIsTheRequestsFault) {
  const auto [code, text] = report(
      DeviceFailure(devices::make_error(devices::DeviceErrorKind::kLimit, "stage", "x 500 outside [0, 100]"),
                    "--x/--y/--z"));
  EXPECT_EQ(code, kExitUsage);
  EXPECT_THAT(text, HasSubstr("check --x/--y/--z"));
}

TEST(CliExitCodes, StorageErrorsAreFour) {
  const storage::StorageError e(storage::StorageError::Kind::kLocked, "a.db", SQLITE_BUSY, SQLITE_BUSY,
                                "a.db: database is locked");
  EXPECT_EQ(report(e).first, kExitStorage);
}

TEST(CliExitCodes, ProgrammerErrorsAreInternalErrorsNotUsageErrors) {
  const auto [code, text] = report(std::logic_error("GrblController: null transport"));
  EXPECT_EQ(code, kExitFailure);
  EXPECT_THAT(text, HasSubstr("internal error"));
  EXPECT_EQ(report(std::runtime_error("unexpected")).first, kExitFailure);
}

}  // namespace
}  // namespace palp::cli
