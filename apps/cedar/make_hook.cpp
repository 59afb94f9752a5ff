// make_hook.hpp in one process (linked into `cedar`): the conversion as the library does it.

#include "make_hook.hpp"
#include "stream_make.hpp"

#include <utility>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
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
  ChunkedMake<Image> r;
  StreamedWindows<Image> w =
      write_windows<Image, n>(frame, options, output, window, [&](const ConvertOptions& o) {
        Converted<Image> made = convert_image<Image, n>(shape, frame, quant, o);
        r.stats += made.stats;
        return std::move(made.image);
      });
  r.model = std::move(w.model);
  r.dense_tiles = w.dense_tiles;
  r.windows = w.windows;
  r.largest_window_bytes = w.largest_window_bytes;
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
