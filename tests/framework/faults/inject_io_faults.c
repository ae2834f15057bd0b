// I/O fault injection, the way SQLite tests its I/O errors: preloaded (LD_PRELOAD) into priorlab
// and every process it starts, this library counts the write-like calls on regular files —
// open/fopen for writing, write, pwrite, writev, fsync, fdatasync, ftruncate, rename, mkdir — and
// makes the Nth fail, so that every write point of the host, the plugins and the libraries they
// use (HDF5, LibTorch's serialiser, libstdc++'s streams) is made to fail in turn.
//
// It sits below everything priorlab writes with, so a write point nobody thought of is counted
// too; glibc's stdio writes from inside libc and is not seen (priorlab writes no data with it).
//
// Settings (environment):
//   PRIORLAB_FAULT_AT=N         fail the Nth counted call (1-based); 0 or unset: count only
//   PRIORLAB_FAULT_ERRNO=E      ENOSPC (default) or EIO
//   PRIORLAB_FAULT_PERSIST=1    every counted call from the Nth on fails (a disk that stays full);
//                               otherwise only the Nth (a transient error)
//   PRIORLAB_FAULT_COUNTER=F    a file of at least 8 bytes holding the count, shared by every
//                               process of a run (so N counts across the stages); else per process
//   PRIORLAB_FAULT_UNDER=DIR    count only files under DIR (the run's own folders)
//   PRIORLAB_FAULT_SKIP=a,b     basenames not counted: files written on a timer (progress.json),
//                               whose count would differ from run to run
//   PRIORLAB_FAULT_TRACE=F      append "N<TAB>call<TAB>path<TAB>failed|ok" for each counted call
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

static long long g_at = -1;  // -1: not read yet
static int g_errno = ENOSPC;
static int g_persist = 0;
static volatile long long* g_counter = NULL;
static long long g_local_counter = 0;
static char g_under[PATH_MAX];
static char g_skip[1024];
static char g_trace[PATH_MAX];

static void setup(void) {
  if (g_at >= 0) return;
  const char* at = getenv("PRIORLAB_FAULT_AT");
  const char* e = getenv("PRIORLAB_FAULT_ERRNO");
  const char* persist = getenv("PRIORLAB_FAULT_PERSIST");
  const char* counter = getenv("PRIORLAB_FAULT_COUNTER");
  const char* under = getenv("PRIORLAB_FAULT_UNDER");
  const char* skip = getenv("PRIORLAB_FAULT_SKIP");
  const char* trace = getenv("PRIORLAB_FAULT_TRACE");
  if (e && strcmp(e, "EIO") == 0) g_errno = EIO;
  g_persist = persist && strcmp(persist, "1") == 0;
  if (under) snprintf(g_under, sizeof g_under, "%s", under);
  if (skip) snprintf(g_skip, sizeof g_skip, ",%s,", skip);
  if (trace) snprintf(g_trace, sizeof g_trace, "%s", trace);
  if (counter) {
    // Raw syscalls: this file is the library's own, never counted.
    int fd = (int)syscall(SYS_openat, AT_FDCWD, counter, O_RDWR | O_CLOEXEC);
    if (fd >= 0) {
      void* p = mmap(NULL, sizeof(long long), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
      syscall(SYS_close, fd);
      if (p != MAP_FAILED) g_counter = (volatile long long*)p;
    }
  }
  g_at = at ? atoll(at) : 0;
}

static int under_and_counted(const char* path) {
  if (path[0] != '/') return 0;
  if (g_under[0] && strncmp(path, g_under, strlen(g_under)) != 0) return 0;
  if (g_trace[0] && strcmp(path, g_trace) == 0) return 0;
  if (g_skip[0]) {
    // A skipped name covers its temporary siblings too (progress.json.tmp123).
    const char* base = strrchr(path, '/');
    base = base ? base + 1 : path;
    for (const char* item = g_skip + 1; *item;) {
      const char* end = strchr(item, ',');
      size_t len = (size_t)(end - item);
      if (len > 0 && strncmp(base, item, len) == 0 && (base[len] == 0 || base[len] == '.')) return 0;
      item = end + 1;
    }
  }
  return 1;
}

// The absolute form of a path given to open/rename/mkdir (relative ones against the cwd).
static void absolute(const char* path, char* out, size_t n) {
  if (path[0] == '/') {
    snprintf(out, n, "%s", path);
    return;
  }
  char cwd[PATH_MAX];
  if (!getcwd(cwd, sizeof cwd)) cwd[0] = 0;
  snprintf(out, n, "%s/%s", cwd, path);
}

// The path of an open regular file ("" for a pipe, a socket, a terminal or the standard streams).
static void path_of_fd(int fd, char* out, size_t n) {
  out[0] = 0;
  struct stat st;
  if (fd < 3 || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return;
  char link[64];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  ssize_t len = readlink(link, out, n - 1);
  out[len > 0 ? len : 0] = 0;
}

static void trace(long long n, const char* call, const char* path, int failed) {
  if (!g_trace[0]) return;
  char line[PATH_MAX + 128];
  int len = snprintf(line, sizeof line, "%lld\t%s\t%s\t%s\n", n, call, path, failed ? "failed" : "ok");
  int fd = (int)syscall(SYS_openat, AT_FDCWD, g_trace, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return;
  syscall(SYS_write, fd, line, (size_t)len);
  syscall(SYS_close, fd);
}

// Counts one call on `path`; true when it is to fail (errno is then set).
static int fault(const char* call, const char* path) {
  setup();
  if (!path[0] || !under_and_counted(path)) return 0;
  long long n = g_counter ? __atomic_add_fetch(g_counter, 1, __ATOMIC_SEQ_CST) : ++g_local_counter;
  int failed = g_at > 0 && (n == g_at || (g_persist && n > g_at));
  trace(n, call, path, failed);
  if (failed) errno = g_errno;
  return failed;
}

static int fault_fd(const char* call, int fd) {
  char path[PATH_MAX];
  path_of_fd(fd, path, sizeof path);
  return fault(call, path);
}

static int fault_path(const char* call, const char* path) {
  char full[PATH_MAX];
  if (!path) return 0;
  absolute(path, full, sizeof full);
  return fault(call, full);
}

// The next definition of a function this library stands in for (libc's own, usually).
#define REAL(name)                             \
  static __typeof__(&name) real_##name = NULL; \
  if (!real_##name) real_##name = (__typeof__(&name))dlsym(RTLD_NEXT, #name)

static int writes(int flags) { return (flags & (O_WRONLY | O_RDWR | O_CREAT | O_TRUNC | O_APPEND)) != 0; }

static int mode_writes(const char* mode) { return strchr(mode, 'w') || strchr(mode, 'a') || strchr(mode, '+'); }

// The mode an open that creates is passed (only then: reading it otherwise is undefined).
#define MODE_OF(flags, mode)             \
  mode_t mode = 0;                       \
  if ((flags) & (O_CREAT | O_TMPFILE)) { \
    va_list ap;                          \
    va_start(ap, flags);                 \
    mode = va_arg(ap, mode_t);           \
    va_end(ap);                          \
  }

#define OPEN_LIKE(name)                                      \
  int name(const char* path, int flags, ...) {               \
    MODE_OF(flags, mode)                                     \
    if (writes(flags) && fault_path(#name, path)) return -1; \
    REAL(name);                                              \
    return real_##name(path, flags, mode);                   \
  }
OPEN_LIKE(open)
OPEN_LIKE(open64)

// Relative to a directory descriptor: counted when the path is absolute or relative to the cwd.
#define OPENAT_LIKE(name)                                                                             \
  int name(int dirfd, const char* path, int flags, ...) {                                             \
    MODE_OF(flags, mode)                                                                              \
    if (writes(flags) && (dirfd == AT_FDCWD || path[0] == '/') && fault_path(#name, path)) return -1; \
    REAL(name);                                                                                       \
    return real_##name(dirfd, path, flags, mode);                                                     \
  }
OPENAT_LIKE(openat)
OPENAT_LIKE(openat64)

int creat(const char* path, mode_t mode) {
  if (fault_path("creat", path)) return -1;
  REAL(creat);
  return real_creat(path, mode);
}

#define FOPEN_LIKE(name)                                        \
  FILE* name(const char* path, const char* mode) {              \
    if (mode_writes(mode) && fault_path(#name, path)) return NULL; \
    REAL(name);           \
    return real_##name(path, mode);                             \
  }
FOPEN_LIKE(fopen)
FOPEN_LIKE(fopen64)

ssize_t write(int fd, const void* buf, size_t n) {
  if (fault_fd("write", fd)) return -1;
  REAL(write);
  return real_write(fd, buf, n);
}

#define PWRITE_LIKE(name)                                                \
  ssize_t name(int fd, const void* buf, size_t n, off_t offset) {        \
    if (fault_fd(#name, fd)) return -1;                                  \
    REAL(name);            \
    return real_##name(fd, buf, n, offset);                              \
  }
PWRITE_LIKE(pwrite)
PWRITE_LIKE(pwrite64)

ssize_t writev(int fd, const struct iovec* iov, int count) {
  if (fault_fd("writev", fd)) return -1;
  REAL(writev);
  return real_writev(fd, iov, count);
}

int fsync(int fd) {
  if (fault_fd("fsync", fd)) return -1;
  REAL(fsync);
  return real_fsync(fd);
}

int fdatasync(int fd) {
  if (fault_fd("fdatasync", fd)) return -1;
  REAL(fdatasync);
  return real_fdatasync(fd);
}

#define FTRUNCATE_LIKE(name)                       \
  int name(int fd, off_t length) {                 \
    if (fault_fd(#name, fd)) return -1;            \
    REAL(name);               \
    return real_##name(fd, length);                \
  }
FTRUNCATE_LIKE(ftruncate)
FTRUNCATE_LIKE(ftruncate64)

int rename(const char* from, const char* to) {
  if (fault_path("rename", to)) return -1;
  REAL(rename);
  return real_rename(from, to);
}

int renameat(int fromfd, const char* from, int tofd, const char* to) {
  if ((tofd == AT_FDCWD || to[0] == '/') && fault_path("renameat", to)) return -1;
  REAL(renameat);
  return real_renameat(fromfd, from, tofd, to);
}

int mkdir(const char* path, mode_t mode) {
  if (fault_path("mkdir", path)) return -1;
  REAL(mkdir);
  return real_mkdir(path, mode);
}

// stdio writes from inside libc (no write(2) call this library sees): the stdio entry points
// themselves are counted, for the libraries that write with them (cairo's PNGs in gnuplot).
size_t fwrite(const void* data, size_t size, size_t n, FILE* file) {
  if (fault_fd("fwrite", fileno(file))) return 0;
  REAL(fwrite);
  return real_fwrite(data, size, n, file);
}

int fputs(const char* text, FILE* file) {
  if (fault_fd("fputs", fileno(file))) return EOF;
  REAL(fputs);
  return real_fputs(text, file);
}

int fflush(FILE* file) {
  if (file && fault_fd("fflush", fileno(file))) return EOF;
  REAL(fflush);
  return real_fflush(file);
}
