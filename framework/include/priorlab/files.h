// Files written whole or not at all, with every refused write reported as one line naming the
// file and the kernel's reason ("…/replay.bin: write failed: No space left on device").
//
// Why not std::ofstream: a stream that fails goes quiet (a full disk becomes a short file unless
// every caller checks), and LibTorch's file writer throws from its destructor, which terminates.
// Everything priorlab and its plugins read back is written through OutputFile: into PATH.tmpPID,
// synced, then renamed over PATH, so that a reader sees the old file or the new one, never a torn
// one. Header-only, so plugins need nothing but the SDK.
#pragma once

#include <cerrno>
#include <cstddef>
#include <cstring>
#include <string>
#include <string_view>

#include <fcntl.h>
#include <unistd.h>

#include "priorlab/user_error.h"

namespace priorlab::files {

// A write the system refused (a full disk, an I/O error): one line like a UserError, but not the
// user's mistake, so the command line exits 1 for it, not 2.
class __attribute__((visibility("default"))) IoError : public UserError {
 public:
  using UserError::UserError;
};

// "PATH: WHAT: the kernel's reason", from errno as the failing call left it.
[[noreturn]] inline void fail(const std::string& path, const char* what, int error) {
  throw IoError(path + ": " + what + ": " + std::strerror(error));
}

// Writes all n bytes to fd (a short write is continued), or throws "PATH: write failed: reason".
inline void write_all(int fd, const std::string& path, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) fail(path, "write failed", w < 0 ? errno : ENOSPC);
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

class OutputFile {
 public:
  explicit OutputFile(std::string path)
      : path_(std::move(path)), tmp_(path_ + ".tmp" + std::to_string(::getpid())) {
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) fail(path_, "cannot write", errno);
  }
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  // Not committed (an exception on the way): the partial file goes, the old one stays.
  ~OutputFile() {
    if (fd_ >= 0) ::close(fd_);
    if (!committed_) ::unlink(tmp_.c_str());
  }

  void write(const void* data, std::size_t n) { write_all(fd_, path_, data, n); }
  void write(std::string_view bytes) { write(bytes.data(), bytes.size()); }

  // Synced before the rename: after a power cut the new name never points at missing data.
  void commit() {
    if (::fsync(fd_) != 0) fail(path_, "write failed (fsync)", errno);
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail(path_, "write failed (close)", errno);
    if (::rename(tmp_.c_str(), path_.c_str()) != 0) fail(path_, "cannot rename into place", errno);
    committed_ = true;
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_, tmp_;
  int fd_ = -1;
  bool committed_ = false;
};

// PATH holds exactly `bytes`, or (on a failure, which throws) what it held before.
inline void write_file(const std::string& path, std::string_view bytes) {
  OutputFile out(path);
  out.write(bytes);
  out.commit();
}

}  // namespace priorlab::files
