#pragma once
// The one seam between `cedar make` and how its conversion runs. make_command.cpp calls these;
// `cedar` links make_hook.cpp (the conversion in this process), `cedar-mpi` links
// apps/cedar-mpi/mpi_make.cpp instead (the chunks split across MPI ranks, docs/mpi.md).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "cedar/convert.hpp"

namespace cedar::cli {

/// The image `cedar make` writes: Image is Bir<n>, Tir<n> or Cdr<n> (`quant` is used for a CDR
/// only). Empty on the processes that do not write it (cedar-mpi's ranks other than 0), which
/// then print nothing and return.
template <class Image, int n>
std::optional<Converted<Image>> convert_for_make(const Shape<n>& shape, const Frame<n>& frame,
                                                 const Quant& quant, const ConvertOptions& options);

/// The conversion of `make` in this process (Image is Bir<n>, Tir<n> or Cdr<n>).
template <class Image, int n>
Converted<Image> convert_image(const Shape<n>& shape, const Frame<n>& frame, const Quant& quant,
                               const ConvertOptions& options) {
  if constexpr (Image::kind == ImageKind::cdr) {
    return to_cdr_with_stats<n>(shape, frame, quant, options);
  } else if constexpr (Image::kind == ImageKind::tir) {
    return to_tir_with_stats<n>(shape, frame, options);
  } else {
    return to_bir_with_stats<n>(shape, frame, options);
  }
}

/// What `make` reports of a .cedar it made chunk by chunk (make_chunked).
template <class Image>
struct ChunkedMake {
  Image model;  ///< the image's frame, quantisation and surround (its grid is empty)
  ConvertStats stats;
  std::int64_t dense_tiles = 0, windows = 0;
  std::size_t largest_window_bytes = 0;  ///< Grid::memory_bytes of the largest window's image
};

/// Makes `output`, a version-2 .cedar, window by window of `window` chunks (the last may be
/// shorter): each window rasterised (ConvertOptions::chunk_filter), its chunks compressed and
/// appended, the index and header last — the bytes write_native writes. options.exec.progress is
/// called after each window. cedar: in this process (NativeStreamWriter); cedar-mpi: every rank
/// rasterises and compresses its own chunks of each window, rank 0 writes them (docs/mpi.md).
/// Empty on the processes that do not write.
template <class Image, int n>
std::optional<ChunkedMake<Image>> make_chunked(const Shape<n>& shape, const Frame<n>& frame,
                                               const Quant& quant, const ConvertOptions& options,
                                               const std::string& output, std::int64_t window);

/// Whether `make` writes an unstreamed version-2 .cedar with make_chunked in one window (cedar-mpi:
/// the ranks compress their own chunks) rather than with convert_for_make and write_image (cedar).
bool makes_native_by_chunks();

/// Whether this process runs the work `make` does not split (mesh inputs) and writes its output:
/// true in `cedar`; in `cedar-mpi`, true on rank 0 only.
bool runs_unsplit_work();

}  // namespace cedar::cli

/// The explicit instantiations every definition of convert_for_make provides (make_hook.cpp,
/// apps/cedar-mpi/mpi_make.cpp), used inside namespace cedar::cli.
#define CEDAR_MAKE_HOOK_FOR(n)                                                                   \
  template std::optional<Converted<Bir<n>>> convert_for_make<Bir<n>, n>(                         \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&);                    \
  template std::optional<Converted<Tir<n>>> convert_for_make<Tir<n>, n>(                         \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&);                    \
  template std::optional<Converted<Cdr<n>>> convert_for_make<Cdr<n>, n>(                         \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&);                    \
  template std::optional<ChunkedMake<Bir<n>>> make_chunked<Bir<n>, n>(                           \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&, const std::string&, \
      std::int64_t);                                                                             \
  template std::optional<ChunkedMake<Tir<n>>> make_chunked<Tir<n>, n>(                           \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&, const std::string&, \
      std::int64_t);                                                                             \
  template std::optional<ChunkedMake<Cdr<n>>> make_chunked<Cdr<n>, n>(                           \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&, const std::string&, \
      std::int64_t);
#define CEDAR_MAKE_HOOK_INSTANTIATIONS() \
  CEDAR_MAKE_HOOK_FOR(1)                 \
  CEDAR_MAKE_HOOK_FOR(2)                 \
  CEDAR_MAKE_HOOK_FOR(3)                 \
  CEDAR_MAKE_HOOK_FOR(4)
