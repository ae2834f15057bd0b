// One writer per folder: an advisory lock (flock) on a file in the folder, held as long as the
// process lives. The kernel drops it when the process ends however it ends (a crash, kill -9),
// so a dead runner never leaves a folder locked; a stale lock file is just a file.
#pragma once

#include <memory>
#include <string>

namespace priorlab {

class FolderLock {
 public:
  // Takes DIR/NAME (created when missing) without waiting; an empty NAME locks DIR itself and
  // leaves no file there (for a folder tracked by git), but then names no holder. nullptr when another live
  // process holds it; `holder` then gets what that process wrote there ("pid 123 on host vm since ...").
  static std::unique_ptr<FolderLock> try_acquire(const std::string& dir, const std::string& name,
                                                 const std::string& what, std::string* holder = nullptr);
  // The same, but throws UserError "DIR: <what> already running (...)" when it is held.
  static std::unique_ptr<FolderLock> acquire(const std::string& dir, const std::string& name,
                                             const std::string& what);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  explicit FolderLock(int fd) : fd_(fd) {}
  int fd_;
};

}  // namespace priorlab
