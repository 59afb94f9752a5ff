#pragma once
// Streaming `cedar make` (issue 17, docs/cli.md "cedar make"): when to stream and how many chunks
// a window holds (plan_stream), and the window-by-window write of a version-2 .cedar in this
// process (write_windows). Scenes (make_hook.cpp) and meshes (make_mesh.cpp) both stream
// through these; cedar-mpi splits the windows of a scene across ranks instead (docs/mpi.md).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "cedar/convert.hpp"
#include "cedar/io/image_io.hpp"
#include "cedar/io/native.hpp"

namespace cedar::cli {

/// The most memory one chunk of 64^n cells can take in a grid of `width`-byte values (all its
/// tiles dense, with the chunk's tile table).
template <int n>
std::uint64_t worst_chunk_bytes(int width) {
  return (std::uint64_t{1} << (6 * n)) * static_cast<std::uint64_t>(width) +
         (std::uint64_t{1} << (3 * n)) * 16 + 256;
}

/// Whether to stream, and how many chunks a window holds: the windows' worst case (every chunk
/// dense), twice (the window's image and its compressed frames), plus the bookkeeping that grows
/// with the whole grid (16 bytes a chunk in each window's grid, 32 in the index), stays within
/// the budget. Without a memory limit, --stream uses 1 GiB.
struct StreamPlan {
  bool stream = false;
  std::int64_t chunks = 0, window = 0;
};

/// `stream`: --stream was given; `memory_bytes`: --memory-limit (0: none), which streams a .cedar
/// `output` by itself when the image may not fit.
template <int n>
StreamPlan plan_stream(bool stream, std::uint64_t memory_bytes, const std::string& output,
                       const Frame<n>& frame, int width, int threads) {
  StreamPlan p;
  p.chunks = 1;
  for (int i = 0; i < n; ++i) p.chunks *= (frame.size[i] + kChunkSide - 1) / kChunkSide;
  const bool native = image_format_of(output).value_or(ImageFormat::native) == ImageFormat::native;
  const std::uint64_t worst = worst_chunk_bytes<n>(width);
  const std::uint64_t budget = memory_bytes ? memory_bytes : std::uint64_t{1} << 30;
  const std::uint64_t fixed = static_cast<std::uint64_t>(p.chunks) * 64 + (std::uint64_t{64} << 20);
  p.stream = stream || (native && memory_bytes &&
                        static_cast<std::uint64_t>(p.chunks) * worst * 2 + fixed > budget);
  const std::uint64_t room = budget > fixed ? budget - fixed : 0;
  const std::int64_t least = 2 * std::max(threads, 1);
  p.window = std::clamp<std::int64_t>(static_cast<std::int64_t>(room / (2 * worst)), least,
                                      std::max<std::int64_t>(p.chunks, 1));
  return p;
}

/// What write_windows made: the image's frame, quantisation and surround (`model`, its grid
/// empty), and what the windows held.
template <class Image>
struct StreamedWindows {
  Image model;
  std::int64_t dense_tiles = 0, windows = 0;
  std::size_t largest_window_bytes = 0;  ///< Grid::memory_bytes of the largest window's image
};

/// Writes `output`, a version-2 .cedar of `frame`, window by window of `window` chunks (the last
/// may be shorter): `convert(o)` returns the image computed for o.chunk_filter (the window's
/// chunks, within options.chunk_filter if it has one), whose window is compressed and appended
/// at once, the index and header last — the bytes write_native writes of the whole image.
/// options.exec.progress is called after each window, not inside it.
template <class Image, int n, class Convert>
StreamedWindows<Image> write_windows(const Frame<n>& frame, const ConvertOptions& options,
                                     const std::string& output, std::int64_t window,
                                     Convert&& convert) {
  std::int64_t chunks = 1;
  for (int i = 0; i < n; ++i) chunks *= (frame.size[i] + kChunkSide - 1) / kChunkSide;
  window = std::max<std::int64_t>(window, 1);
  StreamedWindows<Image> r;
  std::unique_ptr<NativeStreamWriter<Image>> writer;
  ConvertOptions o = options;
  o.exec.progress = nullptr;  // progress counts windows
  for (std::int64_t first = 0; first < chunks; first += window) {
    const std::int64_t end = std::min(chunks, first + window);
    o.chunk_filter = [first, end, all = options.chunk_filter](std::int64_t k) {
      return k >= first && k < end && (!all || all(k));
    };
    const Image made = convert(static_cast<const ConvertOptions&>(o));
    if (!writer) {
      writer = std::make_unique<NativeStreamWriter<Image>>(output, made, o.exec);
      r.model.frame = made.frame;
      r.model.surround = made.surround;
      if constexpr (Image::kind == ImageKind::cdr) r.model.quant = made.quant;
    }
    writer->append(made, first, end);
    r.dense_tiles += made.grid.dense_tiles();
    r.largest_window_bytes = std::max(r.largest_window_bytes, made.grid.memory_bytes());
    ++r.windows;
    if (options.exec.progress)
      options.exec.progress(static_cast<double>(end) / static_cast<double>(chunks));
  }
  writer->finish();
  return r;
}

}  // namespace cedar::cli
