#pragma once
// Private: the database file stays the file it was. A file moved over the database's name or
// the name removed while a scan runs would otherwise go unnoticed: SQLite keeps writing to the
// file it opened (now nameless, or under no name at all), and its -wal file, found by name,
// would later be replayed into the replacement and corrupt it. So every commit first checks,
// with one stat, that the name still leads to the file that was opened, and is rolled back if
// not: nothing is written once the file has changed, and the caller gets a
// StorageError::Kind::kReplaced.

#include <sys/types.h>

#include <string>

struct sqlite3;

namespace palp::storage::detail {

class DatabaseIdentity {
 public:
  // Records the device and inode `path` names now.
  explicit DatabaseIdentity(std::string path);
  // True while `path` names the recorded file (it exists, with the same device and inode).
  bool still_same() const;
  // From now on every commit of `db` is refused (rolled back) once still_same() is false.
  // This object must outlive the connection's use.
  void guard_commits(sqlite3* db);

 private:
  std::string path_;
  dev_t device_ = 0;
  ino_t inode_ = 0;
  bool known_ = false;
};

}  // namespace palp::storage::detail
