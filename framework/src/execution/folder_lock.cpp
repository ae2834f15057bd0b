#include "execution/folder_lock.h"

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "core/json_util.h"
#include "priorlab/files.h"
#include "records/records.h"

namespace priorlab {
namespace fs = std::filesystem;

std::unique_ptr<FolderLock> FolderLock::try_acquire(const std::string& dir, const std::string& name,
                                                    const std::string& what, std::string* holder) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  const std::string path = name.empty() ? dir : (fs::path(dir) / name).string();
  // O_CLOEXEC: the stage processes a runner starts must not inherit (and so keep) its lock.
  int fd = name.empty() ? ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)
                        : ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) files::fail(path, "cannot open the lock file", errno);  // exits 1: the system refused
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    if (error != EWOULDBLOCK) {
      ::close(fd);
      throw UserError(path + ": cannot lock: " + std::strerror(error));
    }
    if (holder != nullptr && name.empty()) {
      *holder = what + " in another process";
    } else if (holder != nullptr) {
      char text[512] = {0};
      ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
      *holder = n > 0 ? std::string(text, static_cast<std::size_t>(n)) : std::string("another process");
      while (!holder->empty() && (holder->back() == '\n' || holder->back() == ' ')) holder->pop_back();
    }
    ::close(fd);
    return nullptr;
  }
  if (name.empty()) return std::unique_ptr<FolderLock>(new FolderLock(fd));
  // Who holds it, for the message a second process prints.
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  const std::string who =
      what + ", pid " + std::to_string(::getpid()) + " on " + host + " since " + now_iso8601() + "\n";
  if (::ftruncate(fd, 0) == 0) {
    ssize_t written = ::pwrite(fd, who.data(), who.size(), 0);
    (void)written;  // the lock holds whether or not the note could be written (a full disk)
  }
  return std::unique_ptr<FolderLock>(new FolderLock(fd));
}

std::unique_ptr<FolderLock> FolderLock::acquire(const std::string& dir, const std::string& name,
                                                const std::string& what) {
  std::string holder;
  auto lock = try_acquire(dir, name, what, &holder);
  if (!lock)
    throw UserError(dir + ": already in use by " + holder + "; wait for it to finish or stop it, then rerun");
  return lock;
}

FolderLock::~FolderLock() { ::close(fd_); }

}  // namespace priorlab
