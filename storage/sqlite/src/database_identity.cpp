#include "database_identity.hpp"

#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

namespace palp::storage::detail {

// SQLite's commit hook: non-zero turns the commit into a rollback (SQLITE_CONSTRAINT_COMMITHOOK).
int refuse_commit_if_replaced(void* identity) {
  auto* self = static_cast<DatabaseIdentity*>(identity);
  if (!self->still_same()) return 1;
  if (!self->wal_.known) self->wal_ = DatabaseIdentity::identify(self->path_ + "-wal");
  if (!self->shm_.known) self->shm_ = DatabaseIdentity::identify(self->path_ + "-shm");
  return 0;
}

DatabaseIdentity::FileId DatabaseIdentity::identify(const std::string& path) {
  FileId id;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    id.device = st.st_dev;
    id.inode = st.st_ino;
    id.known = true;
  }
  return id;
}

DatabaseIdentity::DatabaseIdentity(std::string path) : path_(std::move(path)) {
  file_ = identify(path_);
  wal_ = identify(path_ + "-wal");
  shm_ = identify(path_ + "-shm");
}

bool DatabaseIdentity::still_same() const {
  const FileId now = identify(path_);
  return file_.known && now.known && now.device == file_.device && now.inode == file_.inode;
}

void DatabaseIdentity::guard_commits(sqlite3* db) {
  ::sqlite3_commit_hook(db, &refuse_commit_if_replaced, this);
}

void DatabaseIdentity::retire(sqlite3* db) const {
  // Writes only through this connection's own descriptor, i.e. into the file it opened.
  ::sqlite3_wal_checkpoint_v2(db, nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr, nullptr);
  for (const auto& [suffix, id] : {std::pair{"-wal", wal_}, std::pair{"-shm", shm_}}) {
    const std::string companion = path_ + suffix;
    const FileId now = identify(companion);
    if (id.known && now.known && now.device == id.device && now.inode == id.inode)
      ::unlink(companion.c_str());
  }
}

}  // namespace palp::storage::detail
