// include/cedar/io/files.hpp: the library's atomic file primitives (src/core/atomic_file.hpp) for
// its users.

#include "cedar/io/files.hpp"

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

}  // namespace cedar
