#pragma once
// DESIGN "Reliability": whole files in and out, the way every cedar writer does it — a unique
// temporary file next to the target, written, fsynced and renamed over it, so that a failed
// write never leaves a partial file under the target's name. For tools built on the library
// (the accuracy study writes its tables with it).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cedar {

/// Writes `bytes` to `path` atomically; cedar::Error names `path` on failure.
void write_file(const std::string& path, std::span<const std::byte> bytes);
/// Writes `text` to `path` atomically.
void write_text_file(const std::string& path, std::string_view text);
/// The whole content of a regular file; cedar::Error names `path` on failure.
std::vector<std::byte> read_file(const std::string& path);

/// Installs handlers for SIGINT, SIGTERM, SIGHUP and SIGXFSZ that remove the temporary files of
/// the writes in progress, then die of the same signal (issue 11). For programs (the cedar
/// command line calls it first thing); a library never installs signal handlers by itself.
/// Temporaries a SIGKILL left are removed by the next write to the same path.
void remove_temporary_files_on_signals();

}  // namespace cedar
