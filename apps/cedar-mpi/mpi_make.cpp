// make_hook.hpp across MPI ranks (linked into `cedar-mpi`; docs/mpi.md). Every rank rasterises
// the chunks k with k mod P = rank (ConvertOptions::chunk_filter); the ranks other than 0 send
// rank 0 each chunk that differs from the surround (wire.hpp), then their statistics; rank 0
// installs them into its own image (Grid::set_chunk) and writes it with the normal writer. A
// chunk's content depends only on its own cells, so the image — and the file — is the one
// `cedar make` writes, for every P.

#include <string>
#include <vector>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/error.hpp"
#include "cedar/tir.hpp"
#include "core/index.hpp"
#include "core/value_range.hpp"
#include "make_hook.hpp"
#include "session.hpp"
#include "wire.hpp"

namespace cedar::cli {
namespace {

template <class Image, int n>
Converted<Image> convert(const Shape<n>& shape, const Frame<n>& frame, const Quant& quant,
                         const ConvertOptions& options) {
  if constexpr (Image::kind == ImageKind::cdr) {
    return to_cdr_with_stats<n>(shape, frame, quant, options);
  } else if constexpr (Image::kind == ImageKind::tir) {
    return to_tir_with_stats<n>(shape, frame, options);
  } else {
    return to_bir_with_stats<n>(shape, frame, options);
  }
}

template <int n>
std::array<std::int64_t, 4> size_of(const Grid<n>& grid) {
  std::array<std::int64_t, 4> s{};
  for (int i = 0; i < n; ++i) s[static_cast<std::size_t>(i)] = grid.size()[i];
  return s;
}

std::string size_text(const std::array<std::int64_t, 4>& s) {
  std::string t;
  for (const std::int64_t x : s) {
    if (x) t += (t.empty() ? "" : " x ") + std::to_string(x);
  }
  return t;
}

}  // namespace

template <class Image, int n>
std::optional<Converted<Image>> convert_for_make(const Shape<n>& shape, const Frame<n>& frame,
                                                 const Quant& quant,
                                                 const ConvertOptions& options) {
  const int me = mpi::rank(), count = mpi::ranks();
  ConvertOptions mine = options;
  mine.chunk_filter = [me, count, all = options.chunk_filter](std::int64_t k) {
    return k % count == me && (!all || all(k));
  };
  Converted<Image> made = convert<Image, n>(shape, frame, quant, mine);
  Grid<n>& grid = made.image.grid;
  const std::int32_t fill = made.image.surround;

  if (me != 0) {
    mpi::ChunksDone done{0, made.stats, size_of<n>(grid), fill};
    const Index<n> chunks = grid.chunk_counts();
    for (std::int64_t k = me; k < grid.chunk_count(); k += count) {
      std::int32_t v;
      if (grid.chunk_uniform(detail::unlinear<n>(k, chunks), v) && v == fill) continue;
      mpi::post(0, mpi::kTagChunk, mpi::encode_chunk<n>(grid, k));
      ++done.chunks_sent;
    }
    mpi::post(0, mpi::kTagChunksDone, mpi::encode_chunks_done(done));
    mpi::flush();
    return std::nullopt;
  }

  std::int32_t m = 0;
  if constexpr (Image::kind == ImageKind::cdr) m = made.image.quant.m;
  const detail::ValueRange range = detail::range_of(Image::kind, m);
  const Index<n> chunks = grid.chunk_counts();
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(grid.chunk_count()), 0);
  std::string failure;  // the first problem; the other ranks' messages are still all received
  std::vector<std::byte> buffer;
  for (int source = 1; source < count; ++source) {
    const std::string from = "rank " + std::to_string(source) + ": ";
    std::int64_t received = 0;
    for (bool more = true; more;) {
      int tag = 0;
      const std::span<const std::byte> message = mpi::receive(source, tag, buffer);
      try {
        if (tag == mpi::kTagChunk) {
          if (!failure.empty()) continue;
          mpi::DecodedChunk<n> chunk = mpi::decode_chunk<n>(message, grid, fill, range);
          if (chunk.index % count != source) {
            throw Error("chunk message: chunk " + std::to_string(chunk.index) + " is rank " +
                        std::to_string(chunk.index % count) + "'s");
          }
          if (seen[static_cast<std::size_t>(chunk.index)]++) {
            throw Error("chunk message: chunk " + std::to_string(chunk.index) + " sent twice");
          }
          grid.set_chunk(detail::unlinear<n>(chunk.index, chunks), std::move(chunk.chunk));
          ++received;
        } else if (tag == mpi::kTagChunksDone) {
          more = false;
          const mpi::ChunksDone done = mpi::decode_chunks_done(message);
          if (done.size != size_of<n>(grid) || done.surround != fill) {
            throw Error("rasterised a " + size_text(done.size) + " image with surround " +
                        std::to_string(done.surround) + ", rank 0 a " +
                        size_text(size_of<n>(grid)) + " one with surround " + std::to_string(fill) +
                        " (do all ranks read the same scene?)");
          }
          if (failure.empty() && done.chunks_sent != received) {
            throw Error("chunks-done message: says " + std::to_string(done.chunks_sent) +
                        " chunks were sent, " + std::to_string(received) + " arrived");
          }
          made.stats.block_evaluations += done.stats.block_evaluations;
          made.stats.cell_evaluations += done.stats.cell_evaluations;
          made.stats.tape_prunings += done.stats.tape_prunings;
        } else if (tag == mpi::kTagEnd) {  // the rank's command ended before its chunks were sent
          more = false;
          cli::Outcome end;
          try {
            end = mpi::decode_end(message);
          } catch (const Error& e) {  // still the rank's last message: finish() must not wait
            end = {1, e.what(), ""};
          }
          mpi::end_received(source, end);
          if (end.status == 0) {
            throw Error(
                "ended its command without sending its chunks (do all ranks run the same "
                "command?)");
          }
          throw Error(end.error.empty() ? "failed (exit status " + std::to_string(end.status) + ")"
                                        : end.error);
        } else {
          throw Error("a message with the unknown tag " + std::to_string(tag));
        }
      } catch (const Error& e) {
        if (failure.empty()) failure = from + e.what();
      }
    }
  }
  if (!failure.empty()) throw mpi::RankFailed(failure);
  return made;
}

bool runs_unsplit_work() {
  return mpi::rank() == 0;
}

CEDAR_MAKE_HOOK_INSTANTIATIONS()

}  // namespace cedar::cli
