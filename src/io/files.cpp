// include/cedar/io/files.hpp: the library's atomic file primitives (src/core/atomic_file.hpp) for
// its users.

#include "cedar/io/files.hpp"

#include <signal.h>

#include "core/atomic_file.hpp"

namespace cedar {

void write_file(const std::string& path, std::span<const std::byte> bytes) {
  io_detail::write_file_atomic(path, bytes);
}

void write_text_file(const std::string& path, std::string_view text) {
  write_file(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

std::vector<std::byte> read_file(const std::string& path) {
  return io_detail::read_whole_file(path);
}

namespace {

void remove_temporaries_and_die(int sig) {
  io_detail::TemporaryFiles::unlink_all();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

void remove_temporary_files_on_signals() {
  struct sigaction action {};
  action.sa_handler = remove_temporaries_and_die;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGXFSZ}) {
    struct sigaction old {};
    // A signal the caller's parent ignores (nohup, a background job's SIGINT) stays ignored.
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    ::sigaction(sig, &action, nullptr);
  }
}

}  // namespace cedar
