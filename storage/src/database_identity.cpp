#include "database_identity.hpp"

#include <sqlite3.h>
#include <sys/stat.h>

namespace palp::storage::detail {
namespace {

// SQLite's commit hook: non-zero turns the commit into a rollback (SQLITE_CONSTRAINT_COMMITHOOK).
int refuse_commit_if_replaced(void* identity) {
  return static_cast<const DatabaseIdentity*>(identity)->still_same() ? 0 : 1;
}

}  // namespace

DatabaseIdentity::DatabaseIdentity(std::string path) : path_(std::move(path)) {
  struct stat st {};
  if (::stat(path_.c_str(), &st) == 0) {
    device_ = st.st_dev;
    inode_ = st.st_ino;
    known_ = true;
  }
}

bool DatabaseIdentity::still_same() const {
  struct stat st {};
  if (!known_ || ::stat(path_.c_str(), &st) != 0) return false;
  return st.st_dev == device_ && st.st_ino == inode_ && st.st_nlink > 0;
}

void DatabaseIdentity::guard_commits(sqlite3* db) {
  ::sqlite3_commit_hook(db, &refuse_commit_if_replaced, this);
}

}  // namespace palp::storage::detail
