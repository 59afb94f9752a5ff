#pragma once
// DESIGN "Reliability", SPEC §9: the file primitives every reader and writer of src/io shares.
// Writers write a unique temporary file next to the target, fsync it and rename it over the
// target, so that a failed write never leaves a partial file under the target's name; readers
// open regular files only and name the path in every message. Internal to the library (not
// installed); moved here from native.cpp so that the mesh formats use the same code.

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <random>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include "cedar/error.hpp"

namespace cedar::io_detail {

inline std::string errno_text(int e) {
  return std::error_code(e, std::generic_category()).message();
}

[[noreturn]] inline void fail_file(const std::string& path, const std::string& what) {
  throw Error(path + ": " + what);
}

/// A file descriptor that closes itself.
class Fd {
 public:
  explicit Fd(int fd) noexcept : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const noexcept { return fd_; }
  /// Closes now; returns 0 or the errno of close.
  int close() noexcept {
    const int r = ::close(fd_);
    fd_ = -1;
    return r == 0 ? 0 : errno;
  }
  /// Gives the descriptor up without closing it.
  int release() noexcept {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

/// ".tmp-<pid>-<counter>-<random>": unique across threads and processes.
inline std::string unique_suffix() {
  static std::atomic<std::uint64_t> counter{0};
  thread_local std::mt19937_64 rng{std::random_device{}()};
  char buf[64];
  std::snprintf(buf, sizeof buf, ".tmp-%ld-%llu-%08llx", static_cast<long>(::getpid()),
                static_cast<unsigned long long>(counter.fetch_add(1)),
                static_cast<unsigned long long>(rng() & 0xFFFFFFFFu));
  return buf;
}

/// One entry of the table of temporary files being written (TemporaryFiles).
struct TemporarySlot {
  std::atomic<bool> busy{false}, live{false};
  char path[4096]{};
};
/// The table itself, initialised at compile time (constinit): a function-local static would be
/// guarded, and a signal arriving while the first writer runs that guard deadlocked the handler
/// in __cxa_guard_acquire (seen in Hardening.RuleTerminationSignalsLeaveNoTemporaries).
inline constinit TemporarySlot temporary_slots[64]{};

/// The temporary files being written right now, for a signal handler to remove (issue 11): a
/// fixed table of fixed buffers, so that the handler reads it without locks or allocation.
class TemporaryFiles {
 public:
  static constexpr int kSlots = static_cast<int>(std::size(temporary_slots));
  static constexpr std::size_t kPathMax = sizeof(TemporarySlot::path);

  /// Claims a slot for `path` (a full table only means that file is not removed on a signal).
  static int add(const std::string& path) noexcept {
    if (path.size() >= kPathMax) return -1;
    for (int i = 0; i < kSlots; ++i) {
      bool expected = false;
      if (slot(i).busy.compare_exchange_strong(expected, true)) {
        std::memcpy(slot(i).path, path.c_str(), path.size() + 1);
        slot(i).live.store(true);
        return i;
      }
    }
    return -1;
  }
  static void remove(int i) noexcept {
    if (i < 0) return;
    slot(i).live.store(false);
    slot(i).busy.store(false);
  }
  /// Unlinks every registered file; async-signal-safe.
  static void unlink_all() noexcept {
    for (int i = 0; i < kSlots; ++i) {
      if (slot(i).live.load()) ::unlink(slot(i).path);
    }
  }

 private:
  static TemporarySlot& slot(int i) noexcept { return temporary_slots[i]; }
};

/// Removes the temporary files a killed writer (SIGKILL, a power cut) left next to `target`:
/// ".<name>.tmp-<pid>-…" whose process no longer exists.
inline void remove_stale_temporaries(const std::filesystem::path& dir,
                                     const std::string& name) noexcept {
  namespace fs = std::filesystem;
  const std::string prefix = "." + name + ".tmp-";
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string file = it->path().filename().string();
    if (file.compare(0, prefix.size(), prefix) != 0) continue;
    char* stop = nullptr;
    const long pid = std::strtol(file.c_str() + prefix.size(), &stop, 10);
    if (pid <= 0 || stop == nullptr || *stop != '-') continue;
    if (pid == static_cast<long>(::getpid())) continue;  // another thread's write in progress
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // still alive
    std::error_code ignored;
    fs::remove(it->path(), ignored);
  }
}

/// Writes all of `bytes` to an open descriptor.
inline int write_all(int fd, std::span<const std::byte> bytes) noexcept {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    done += static_cast<std::size_t>(w);
  }
  return 0;
}

/// An output path that exists and is not a regular file once symbolic links are followed (a
/// FIFO, a character device such as /dev/null, a terminal, /dev/stdout on a pipe): written
/// directly, never replaced (issue 11, bug 4). A directory is not: the rename over it fails and
/// names it.
inline bool is_special_output(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;
  return !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode);
}

/// Writes `bytes` to `path` atomically: a unique temporary file in the target's directory,
/// write, fsync, rename over `path`. On any failure the temporary file is removed and
/// cedar::Error names `path` ("<path>: cannot write: ..."). A path that is a symbolic link to a
/// regular file, or a dangling one, writes the file it links to (output_target; the link
/// stays); a path that exists and is not a
/// regular file (a FIFO, a device) is written directly, without a temporary file. Temporary
/// files that dead writers left for the same target are removed first.
/// The file an output path names: a symbolic link, or a chain of them, is followed to the file
/// it names — which need not exist yet (a dangling link gets its target created, as a shell's
/// redirection does) — so that the temporary is renamed over that file and the link is kept.
/// (weakly_canonical left a dangling link itself as the target, and the rename replaced it.)
/// Throws cedar::Error after 40 links (a loop), before anything is written.
inline std::filesystem::path output_target(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path target(path);
  for (int links = 0;; ++links) {
    std::error_code error;
    if (!fs::is_symlink(fs::symlink_status(target, error)) || error) return target;
    if (links == 40) fail_file(path, "cannot write: " + errno_text(ELOOP));
    const fs::path next = fs::read_symlink(target, error);
    if (error) fail_file(path, "cannot write: reading the link: " + error.message());
    target = (next.is_absolute() ? next : target.parent_path() / next).lexically_normal();
  }
}

inline void write_file_atomic(const std::string& path, std::span<const std::byte> bytes) {
  namespace fs = std::filesystem;
  if (path.empty()) fail_file("\"\"", "cannot write: not a file name");
  if (is_special_output(path)) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) fail_file(path, "cannot write: " + errno_text(errno));
    Fd file(fd);
    if (const int err = write_all(fd, bytes); err != 0)
      fail_file(path, "cannot write: " + errno_text(err));
    if (const int err = file.close(); err != 0)
      fail_file(path, "cannot write: closing: " + errno_text(err));
    return;
  }
  const fs::path target = output_target(path);
  if (!target.has_filename()) fail_file(path, "cannot write: not a file name");
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  remove_stale_temporaries(dir, target.filename().string());
  std::string temp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    temp = (dir / ("." + target.filename().string() + unique_suffix())).string();
    fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) {
    fail_file(path, "cannot write: cannot create a temporary file in " + dir.string() + ": " +
                        errno_text(errno));
  }
  Fd file(fd);
  const int slot = TemporaryFiles::add(temp);
  const auto abandon = [&](const std::string& what, int err) {
    if (file.get() >= 0) file.close();
    ::unlink(temp.c_str());
    TemporaryFiles::remove(slot);
    fail_file(path, "cannot write: " + what + ": " + errno_text(err));
  };
  if (const int err = write_all(fd, bytes); err != 0) abandon("writing " + temp, err);
  if (::fsync(fd) != 0) abandon("flushing " + temp, errno);
  if (const int err = file.close(); err != 0) abandon("closing " + temp, err);
  if (::rename(temp.c_str(), target.c_str()) != 0) abandon("renaming " + temp + " over it", errno);
  TemporaryFiles::remove(slot);
  // Make the rename itself durable; a failure here leaves a complete file, so it is not an error.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

/// A file written piece by piece and then published atomically (streaming writers, issue 17):
/// the same rules as write_file_atomic — a unique temporary file next to the target (a symbolic
/// link's target is written, the link stays), registered for removal on SIGINT / SIGTERM / …,
/// fsync, rename over the target on commit(), removed on any failure or when destroyed without
/// commit(). append() writes at the end, write_at() overwrites bytes already reserved (a header
/// or an index written last). A target that exists and is not a regular file (a FIFO, a device,
/// /dev/stdout on a pipe) cannot be seeked: the pieces are kept in memory and written in one go
/// by commit(), so such an output costs the file's size in memory.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(const std::string& path) : path_(path) {
    namespace fs = std::filesystem;
    if (path.empty()) fail_file("\"\"", "cannot write: not a file name");
    if (is_special_output(path)) {
      special_ = true;
      return;
    }
    const fs::path target = output_target(path);
    if (!target.has_filename()) fail_file(path, "cannot write: not a file name");
    dir_ = target.has_parent_path() ? target.parent_path() : fs::path(".");
    target_ = target;
    remove_stale_temporaries(dir_, target.filename().string());
    int fd = -1;
    for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
      temp_ = (dir_ / ("." + target.filename().string() + unique_suffix())).string();
      fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd < 0 && errno != EEXIST) break;
    }
    if (fd < 0) {
      fail_file(path, "cannot write: cannot create a temporary file in " + dir_.string() + ": " +
                          errno_text(errno));
    }
    fd_ = fd;
    slot_ = TemporaryFiles::add(temp_);
  }
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter() { discard(); }

  /// Bytes written (or reserved) so far.
  std::uint64_t size() const noexcept { return size_; }

  /// Appends bytes at the end.
  void append(std::span<const std::byte> bytes) {
    if (special_) {
      buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
    } else if (const int err = write_at_fd(size_, bytes); err != 0) {
      abandon("writing " + temp_, err);
    }
    size_ += bytes.size();
  }
  /// Overwrites bytes [offset, offset + bytes.size()) that were appended before.
  void write_at(std::uint64_t offset, std::span<const std::byte> bytes) {
    if (offset + bytes.size() > size_) fail_file(path_, "cannot write: beyond the end (internal)");
    if (special_) {
      std::copy(bytes.begin(), bytes.end(), buffer_.begin() + static_cast<std::ptrdiff_t>(offset));
    } else if (const int err = write_at_fd(offset, bytes); err != 0) {
      abandon("writing " + temp_, err);
    }
  }
  /// fsync, rename over the target, fsync of the directory.
  void commit() {
    if (special_) {
      write_file_atomic(path_, buffer_);  // written directly: a FIFO or a device
      buffer_.clear();
      committed_ = true;
      return;
    }
    close_unpublished();
    if (::rename(temp_.c_str(), target_.c_str()) != 0)
      abandon("renaming " + temp_ + " over it", errno);
    TemporaryFiles::remove(slot_);
    slot_ = -1;
    committed_ = true;
    const int dfd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      (void)::fsync(dfd);
      ::close(dfd);
    }
  }
  /// Flushes and closes the temporary file, which stays unpublished until commit() (or removed by
  /// discard()): many files published together (a directory of layer masks) without holding a
  /// descriptor each. Nothing may be appended after it.
  void close_unpublished() {
    if (special_ || fd_ < 0) return;
    if (::fsync(fd_) != 0) abandon("flushing " + temp_, errno);
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) abandon("closing " + temp_, errno);
  }
  /// Removes the temporary file (nothing was published).
  void discard() noexcept {
    if (committed_ || special_) return;
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    if (!temp_.empty()) ::unlink(temp_.c_str());
    temp_.clear();
    TemporaryFiles::remove(slot_);
    slot_ = -1;
  }

 private:
  int write_at_fd(std::uint64_t offset, std::span<const std::byte> bytes) noexcept {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t w = ::pwrite(fd_, bytes.data() + done, bytes.size() - done,
                                 static_cast<off_t>(offset + done));
      if (w < 0) {
        if (errno == EINTR) continue;
        return errno;
      }
      done += static_cast<std::size_t>(w);
    }
    return 0;
  }
  [[noreturn]] void abandon(const std::string& what, int err) {
    discard();
    fail_file(path_, "cannot write: " + what + ": " + errno_text(err));
  }

  std::string path_, temp_;
  std::filesystem::path dir_, target_;
  bool special_ = false, committed_ = false;
  int fd_ = -1, slot_ = -1;
  std::uint64_t size_ = 0;
  std::vector<std::byte> buffer_;  // special outputs only
};

/// Reads exactly `bytes` bytes at `offset`.
inline void read_exact(int fd, std::byte* into, std::size_t bytes, std::uint64_t offset,
                       const std::string& path) {
  std::size_t done = 0;
  while (done < bytes) {
    const ssize_t r = ::pread(fd, into + done, bytes - done, static_cast<off_t>(offset + done));
    if (r < 0) {
      if (errno == EINTR) continue;
      fail_file(path, "cannot read: " + errno_text(errno));
    }
    if (r == 0) fail_file(path, "cannot read: the file shrank while it was read");
    done += static_cast<std::size_t>(r);
  }
}

/// Opens the regular file `path` for reading and sets `size` to its real size; the caller owns
/// the descriptor. ("<path>: cannot open: ...", "<path>: cannot read: not a regular file": a
/// FIFO or a device is refused before any read could block on it.)
inline int open_regular_file(const std::string& path, std::uint64_t& size) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail_file(path, "cannot open: " + errno_text(errno));
  Fd file(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail_file(path, "cannot open: " + errno_text(errno));
  if (!S_ISREG(st.st_mode)) fail_file(path, "cannot read: not a regular file");
  size = static_cast<std::uint64_t>(st.st_size);
  return file.release();
}

/// The whole content of a regular file (the errors of open_regular_file). The allocation is the
/// file's real size, never a size the file claims.
inline std::vector<std::byte> read_whole_file(const std::string& path) {
  std::uint64_t size = 0;
  const Fd file(open_regular_file(path, size));
  std::vector<std::byte> bytes(static_cast<std::size_t>(size));
  read_exact(file.get(), bytes.data(), bytes.size(), 0, path);
  return bytes;
}

}  // namespace cedar::io_detail
