#pragma once
// DESIGN "Reliability", SPEC §9: the file primitives every reader and writer of src/io shares.
// Writers write a unique temporary file next to the target, fsync it and rename it over the
// target, so that a failed write never leaves a partial file under the target's name; readers
// open regular files only and name the path in every message. Internal to the library (not
// installed); moved here from native.cpp so that the mesh formats use the same code.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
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

/// Writes `bytes` to `path` atomically: a unique temporary file in the target's directory,
/// write, fsync, rename over `path`. On any failure the temporary file is removed and
/// cedar::Error names `path` ("<path>: cannot write: ...").
inline void write_file_atomic(const std::string& path, std::span<const std::byte> bytes) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (path.empty() || !target.has_filename())
    fail_file(path.empty() ? std::string("\"\"") : path, "cannot write: not a file name");
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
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
  const auto abandon = [&](const std::string& what, int err) {
    if (file.get() >= 0) file.close();
    ::unlink(temp.c_str());
    fail_file(path, "cannot write: " + what + ": " + errno_text(err));
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      abandon("writing " + temp, errno);
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) abandon("flushing " + temp, errno);
  if (const int err = file.close(); err != 0) abandon("closing " + temp, err);
  if (::rename(temp.c_str(), path.c_str()) != 0) abandon("renaming " + temp + " over it", errno);
  // Make the rename itself durable; a failure here leaves a complete file, so it is not an error.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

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

/// The whole content of a regular file. ("<path>: cannot open: ...", "<path>: cannot read: not
/// a regular file"). The allocation is the file's real size, never a size the file claims.
inline std::vector<std::byte> read_whole_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail_file(path, "cannot open: " + errno_text(errno));
  const Fd file(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail_file(path, "cannot open: " + errno_text(errno));
  if (!S_ISREG(st.st_mode)) fail_file(path, "cannot read: not a regular file");
  std::vector<std::byte> bytes(static_cast<std::size_t>(st.st_size));
  read_exact(fd, bytes.data(), bytes.size(), 0, path);
  return bytes;
}

}  // namespace cedar::io_detail
