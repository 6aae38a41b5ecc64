#pragma once
// What a run lock promises on either backend (a lock file beside an SQLite file, an advisory lock
// of a PostgreSQL server): one holder of a scan at a time, named by its pid and since when, the
// scans of one database independent, released when its holder lets go. Called by each backend's
// run-lock test with a database that holds no lock yet.

#include <unistd.h>

#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "palp/storage/run_lock.hpp"

namespace palp::storage::testing {

// `while_held` runs while this process holds scan 1 (a backend's own independence checks).
inline void expect_one_holder_at_a_time(const std::string& db, const std::function<void()>& while_held = {}) {
  EXPECT_FALSE(ScanRunLock::holder(db, 1));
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
  if (while_held) while_held();
  first.reset();
  EXPECT_FALSE(ScanRunLock::holder(db, 1));
  EXPECT_TRUE(ScanRunLock::try_acquire(db, 1, &who));
}

}  // namespace palp::storage::testing
