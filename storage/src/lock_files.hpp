#pragma once
// Private: where the run locks live and how a lock file is opened without being fooled by
// what someone left at its name (a symlink to another file, a FIFO, a folder).

#include <string>

namespace palp::storage::detail {

// The folder of palpate's lock files: $PALPATE_LOCK_DIR if set, else /run/lock/palpate
// (or /tmp/palpate-locks where there is no /run/lock). Created if missing; the shared
// default is sticky and world-writable like /run/lock itself, since a rig and a database
// may be used by several accounts of one host.
std::string lock_directory();

// Opens (creating it if `create`) the regular file `name` in the lock folder, never through
// a symlink, read-write if `create` else read-only. Returns -1 with errno set when it cannot;
// a path that is not a regular file gives EINVAL (a symlink ELOOP).
int open_lock_file(const std::string& name, bool create);

}  // namespace palp::storage::detail
