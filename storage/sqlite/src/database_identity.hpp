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
  // Once the file was replaced or removed, before the connection `db` closes: SQLite would
  // leave the -wal and -shm files (it checkpoints on close only an unmoved file), and the next
  // reader of the file now at the path would replay them into it. So the WAL is checkpointed
  // into the file it belongs to (where it went, if it was moved away), and those two files,
  // when still the ones this connection made, are removed.
  void retire(sqlite3* db) const;

 private:
  struct FileId {
    dev_t device = 0;
    ino_t inode = 0;
    bool known = false;
  };
  static FileId identify(const std::string& path);
  friend int refuse_commit_if_replaced(void* identity);

  std::string path_;
  FileId file_;
  FileId wal_;  // "<path>-wal", once it exists
  FileId shm_;  // "<path>-shm", once it exists
};

}  // namespace palp::storage::detail
