// The run lock of a scan: one holder at a time, the holder named, released on
// destruction and by the kernel when the holding process dies.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "palp/storage/run_lock.hpp"
#include "palp/storage/storage_error.hpp"
#include "run_lock_contract.hpp"
#include "scoped_lock_dir.hpp"
#include "scratch_dir.hpp"
#include "wait_until.hpp"

namespace palp::storage {
namespace {

using palp::testing::ScopedLockDir;
using palp::testing::ScratchDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

TEST(ScanRunLock, OneHolderAtATimeNamedByPidAndTime) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  const std::string db = dir.file("scan.db");
  ::palp::testing::write_file(db, "");
  // No lock file yet.
  testing::expect_one_holder_at_a_time(db);
}

TEST(ScanRunLock, ADeadHolderHoldsNothing) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  const std::string db = dir.file("scan.db");
  ::palp::testing::write_file(db, "");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto lock = ScanRunLock::try_acquire(db, 7, nullptr);
    if (!lock) ::_exit(1);
    ::pause();
    ::_exit(0);
  }
  std::optional<RunLockHolder> h;
  ASSERT_TRUE(::palp::testing::wait_until([&] {
    h = ScanRunLock::holder(db, 7);
    return h.has_value();
  })) << "the child never held the run lock";
  RunLockHolder who;
  EXPECT_FALSE(ScanRunLock::try_acquire(db, 7, &who));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_FALSE(ScanRunLock::holder(db, 7));
  EXPECT_TRUE(ScanRunLock::try_acquire(db, 7, &who));
}

// Every name of one database file meets one lock: through a symlink or a hard link a second
// process would otherwise run the same scan, and mark it interrupted while the first runs it.
TEST(ScanRunLock, ASymlinkAndAHardLinkToTheDatabaseMeetTheSameLock) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  const std::string db = dir.file("scan.db");
  ::palp::testing::write_file(db, "");
  const std::string hard = dir.file("hard.db");
  const std::string soft = dir.file("soft.db");
  fs::create_hard_link(db, hard);
  fs::create_symlink(db, soft);
  const std::string relative = fs::relative(db, fs::current_path()).string();

  auto lock = ScanRunLock::try_acquire(db, 3, nullptr);
  ASSERT_TRUE(lock);
  for (const std::string& other : {hard, soft, relative}) {
    RunLockHolder who;
    EXPECT_FALSE(ScanRunLock::try_acquire(other, 3, &who)) << other;
    EXPECT_EQ(who.pid, static_cast<long>(::getpid())) << other;
    const auto h = ScanRunLock::holder(other, 3);
    ASSERT_TRUE(h) << other;
    EXPECT_EQ(h->pid, static_cast<long>(::getpid()));
    ScanRecord running;
    running.id = 3;
    running.status = ScanStatus::kRunning;
    EXPECT_EQ(live_status(other, running), ScanStatus::kRunning) << other;
  }
  lock.reset();
  ScanRecord running;
  running.id = 3;
  running.status = ScanStatus::kRunning;
  EXPECT_EQ(live_status(hard, running), ScanStatus::kInterrupted);
  EXPECT_TRUE(ScanRunLock::try_acquire(soft, 3, nullptr));
}

// A symlink planted at the lock file's name would make the lock write into its target.
TEST(ScanRunLock, ALockFileThatIsASymlinkIsRefusedAndItsTargetLeftAsItIs) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  const std::string db = dir.file("scan.db");
  ::palp::testing::write_file(db, "");
  const std::string victim = dir.file("victim.txt");
  const std::string text(400, 'v');
  ::palp::testing::write_file(victim, text);
  const std::string lock_path = ScanRunLock::lock_path(db);
  fs::create_directories(fs::path(lock_path).parent_path());
  fs::create_symlink(victim, lock_path);
  try {
    (void)ScanRunLock::try_acquire(db, 1, nullptr);
    ADD_FAILURE() << "a symlinked lock file was accepted";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr(lock_path));
    EXPECT_THAT(e.what(), HasSubstr("symlink"));
  }
  EXPECT_EQ(::palp::testing::read_file(victim), text);
  EXPECT_FALSE(ScanRunLock::holder(db, 1));
  // Nor is a lock file that is not a regular file.
  fs::remove(lock_path);
  fs::create_directory(lock_path);
  try {
    (void)ScanRunLock::try_acquire(db, 1, nullptr);
    ADD_FAILURE() << "a folder was accepted as the lock file";
  } catch (const StorageError& e) {
    EXPECT_THAT(e.what(), HasSubstr(lock_path));
    EXPECT_THAT(e.what(), HasSubstr("not a regular file"));
  }
}

// The old lock file beside the database ("<db>.lock") is never opened: a symlink there
// leaves its target untouched.
TEST(ScanRunLock, NothingIsWrittenBesideTheDatabase) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  const std::string db = dir.file("X.db");
  ::palp::testing::write_file(db, "");
  const std::string victim = dir.file("victim.txt");
  const std::string text(400, 'v');
  ::palp::testing::write_file(victim, text);
  fs::create_symlink(victim, db + ".lock");
  EXPECT_TRUE(ScanRunLock::try_acquire(db, 1, nullptr));
  EXPECT_EQ(::palp::testing::read_file(victim), text);
}

}  // namespace
}  // namespace palp::storage
