#pragma once
// An advisory lock (flock) on a file, held for the object's life: one
// training process per run directory, one sweep per output directory (or
// several shards of one sweep, each holding it shared).
// The kernel drops it when the process dies, so a killed run never leaves a
// stale lock behind.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "taskgeo/core/error.h"

namespace taskgeo::asac {

class DirectoryLock {
 public:
  // Locks <dir>/<name>, exclusively or shared (other shared holders
  // allowed, an exclusive one not); throws Error naming `what` and dir if
  // another process holds a conflicting lock.
  DirectoryLock(const std::string& dir, const std::string& name, const std::string& what, bool shared = false) {
    const std::string path = dir + "/" + name;
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error("cannot open '" + path + "': " + std::strerror(errno));
    if (::flock(fd_, (shared ? LOCK_SH : LOCK_EX) | LOCK_NB) != 0) {
      ::close(fd_);
      throw Error(what + " '" + dir + "' is in use by another process (lock " + path + ")");
    }
  }
  ~DirectoryLock() { ::close(fd_); }
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_;
};

}  // namespace taskgeo::asac
