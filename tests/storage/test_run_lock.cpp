// The run lock of a scan: one holder at a time, the holder named, released on
// destruction and by the kernel when the holding process dies.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "palp/storage/run_lock.hpp"
#include "scratch_dir.hpp"

namespace palp::storage {
namespace {

using palp::testing::ScratchDir;

TEST(ScanRunLock, OneHolderAtATimeNamedByPidAndTime) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  EXPECT_FALSE(ScanRunLock::holder(db, 1));  // no lock file yet
  RunLockHolder who;
  auto first = ScanRunLock::try_acquire(db, 1, &who);
  ASSERT_TRUE(first);
  // A second taker is refused, even in the same process, and learns who holds it.
  EXPECT_FALSE(ScanRunLock::try_acquire(db, 1, &who));
  EXPECT_EQ(who.pid, static_cast<long>(::getpid()));
  EXPECT_FALSE(who.since.empty());
  const auto h = ScanRunLock::holder(db, 1);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->pid, static_cast<long>(::getpid()));
  // Another scan of the same database is independent.
  EXPECT_TRUE(ScanRunLock::try_acquire(db, 2, &who));
  first.reset();
  EXPECT_FALSE(ScanRunLock::holder(db, 1));
  EXPECT_TRUE(ScanRunLock::try_acquire(db, 1, &who));
}

TEST(ScanRunLock, ADeadHolderHoldsNothing) {
  ScratchDir dir;
  const std::string db = dir.file("scan.db");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto lock = ScanRunLock::try_acquire(db, 7, nullptr);
    if (!lock) ::_exit(1);
    ::pause();
    ::_exit(0);
  }
  std::optional<RunLockHolder> h;
  for (int i = 0; i < 500 && !h; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    h = ScanRunLock::holder(db, 7);
  }
  ASSERT_TRUE(h);
  RunLockHolder who;
  EXPECT_FALSE(ScanRunLock::try_acquire(db, 7, &who));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_FALSE(ScanRunLock::holder(db, 7));
  EXPECT_TRUE(ScanRunLock::try_acquire(db, 7, &who));
}

}  // namespace
}  // namespace palp::storage
