// make_hook.hpp in one process (linked into `cedar`): the conversion as the library does it.

#include "make_hook.hpp"

#include <algorithm>
#include <memory>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/io/native.hpp"
#include "cedar/tir.hpp"

namespace cedar::cli {

template <class Image, int n>
std::optional<Converted<Image>> convert_for_make(const Shape<n>& shape, const Frame<n>& frame,
                                                 const Quant& quant,
                                                 const ConvertOptions& options) {
  return convert_image<Image, n>(shape, frame, quant, options);
}

template <class Image, int n>
std::optional<ChunkedMake<Image>> make_chunked(const Shape<n>& shape, const Frame<n>& frame,
                                               const Quant& quant, const ConvertOptions& options,
                                               const std::string& output, std::int64_t window) {
  std::int64_t chunks = 1;
  for (int i = 0; i < n; ++i) chunks *= (frame.size[i] + kChunkSide - 1) / kChunkSide;
  window = std::max<std::int64_t>(window, 1);
  ChunkedMake<Image> r;
  std::unique_ptr<NativeStreamWriter<Image>> writer;
  ConvertOptions o = options;
  o.exec.progress = nullptr;  // progress counts windows
  for (std::int64_t first = 0; first < chunks; first += window) {
    const std::int64_t end = std::min(chunks, first + window);
    o.chunk_filter = [first, end, all = options.chunk_filter](std::int64_t k) {
      return k >= first && k < end && (!all || all(k));
    };
    Converted<Image> made = convert_image<Image, n>(shape, frame, quant, o);
    if (!writer) {
      writer = std::make_unique<NativeStreamWriter<Image>>(output, made.image, o.exec);
      r.model.frame = made.image.frame;
      r.model.surround = made.image.surround;
      if constexpr (Image::kind == ImageKind::cdr) r.model.quant = made.image.quant;
    }
    writer->append(made.image, first, end);
    r.stats.block_evaluations += made.stats.block_evaluations;
    r.stats.cell_evaluations += made.stats.cell_evaluations;
    r.stats.tape_prunings += made.stats.tape_prunings;
    r.dense_tiles += made.image.grid.dense_tiles();
    r.largest_window_bytes = std::max(r.largest_window_bytes, made.image.grid.memory_bytes());
    ++r.windows;
    if (options.exec.progress)
      options.exec.progress(static_cast<double>(end) / static_cast<double>(chunks));
  }
  writer->finish();
  return r;
}

bool makes_native_by_chunks() {
  return false;
}

bool runs_unsplit_work() {
  return true;
}

CEDAR_MAKE_HOOK_INSTANTIATIONS()

}  // namespace cedar::cli
