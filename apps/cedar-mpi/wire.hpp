#pragma once
// cedar-mpi's messages (docs/mpi.md "Wire format"): what a rank sends rank 0 — the chunks it
// computed, then a summary of them, then how its command ended. Plain bytes, little-endian, so
// that the decoders can be tested without MPI (tests/mpi/wire_test.cpp); every field is checked,
// and a chunk's encoding is canonical (one chunk content, one message), as in the .cedar payload.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/grid.hpp"
#include "cedar/properties.hpp"
#include "command_line.hpp"
#include "core/value_range.hpp"
#include "io/native_chunks.hpp"

namespace cedar::mpi {

/// MPI tags of the three messages (one communicator, MPI_COMM_WORLD).
inline constexpr int kTagChunk = 1;       ///< encode_chunk: one chunk's content
inline constexpr int kTagChunksDone = 2;  ///< encode_chunks_done: the sender's chunks are all sent
inline constexpr int kTagEnd = 3;         ///< encode_end: the sender's command ended
// A version-2 .cedar is written from chunks the ranks compressed themselves (docs/mpi.md):
inline constexpr int kTagBegin = 4;       ///< encode_begin: the image the sender rasterises
inline constexpr int kTagFrames = 5;      ///< encode_frames: some of its chunks, compressed
inline constexpr int kTagWindowDone = 6;  ///< encode_window_done: one window's chunks are sent
inline constexpr int kTagAssign = 7;      ///< encode_assign: rank 0 → a rank: what to do next
// `check` split across the ranks (docs/mpi.md "check"):
inline constexpr int kTagCheckParts = 8;  ///< encode_check_parts: one scan's parts of a check

/// Chunk k of `grid` (0 ≤ k < chunk_count, Grid's linear order): uniform as one value, else each
/// of its in-grid tiles as one value or as its in-grid cells' values.
template <int n>
std::vector<std::byte> encode_chunk(const Grid<n>& grid, std::int64_t k);

template <int n>
struct DecodedChunk {
  std::int64_t index = 0;
  typename Grid<n>::ChunkBuilder chunk;  ///< ready for grid.set_chunk
};

/// The chunk a message holds, for a grid of grid's size and value width whose chunks are built
/// with `fill` (the surround), every value in `range`. Throws cedar::Error ("chunk message: …")
/// for a message that is truncated, too long, of another dimension or width, out of range, or not
/// canonical.
template <int n>
DecodedChunk<n> decode_chunk(std::span<const std::byte> message, const Grid<n>& grid,
                             std::int32_t fill, detail::ValueRange range);

/// What a rank says after its chunks: how many chunk messages it sent, its conversion's
/// statistics, and the image it rasterised (grid size and surround: rank 0 checks that every rank
/// made the same image, i.e. read the same scene).
struct ChunksDone {
  std::int64_t chunks_sent = 0;
  ConvertStats stats;
  std::array<std::int64_t, 4> size{};  ///< the grid's size, 0 beyond the dimension
  std::int32_t surround = 0;
};
std::vector<std::byte> encode_chunks_done(const ChunksDone& done);
ChunksDone decode_chunks_done(std::span<const std::byte> message);

/// The identity of the image a rank rasterises (bytes 0..103 of its .cedar header: kind, n, b,
/// σ, origin, N, surround, m, γ), sent before its first compressed chunk: rank 0 refuses a rank
/// that makes another image.
using Identity = std::array<std::byte, native_detail::kIdentityBytes>;
std::vector<std::byte> encode_begin(const Identity& identity);
Identity decode_begin(std::span<const std::byte> message);

/// Compressed chunks (native_detail::EncodedChunk), each with its chunk number. The decoder
/// checks the message's structure; rank 0 checks each chunk against its image
/// (native_detail::check_encoded) and its place in the order.
struct CompressedChunk {
  std::int64_t chunk = 0;
  native_detail::EncodedChunk encoded;
};
std::vector<std::byte> encode_frames(std::span<const CompressedChunk> frames);
std::vector<CompressedChunk> decode_frames(std::span<const std::byte> message);

/// After a window's compressed chunks: the window [first, end) and what the sender's grid of it
/// held (Grid::memory_bytes, Grid::dense_tiles), so that rank 0 reports what `cedar make` does.
struct WindowDone {
  std::int64_t first = 0, end = 0;
  std::int64_t grid_bytes = 0, dense_tiles = 0;
};
std::vector<std::byte> encode_window_done(const WindowDone& done);
WindowDone decode_window_done(std::span<const std::byte> message);

/// Rank 0's word to another rank in a chunked make (docs/mpi.md "Chunk order: handed out"):
/// compute the unit of chunks [first, end) of the current window; or the window [first, end) is
/// over (send its window-done message); or stop (rank 0 failed or refused a message: send the
/// chunks-done message and end).
struct Assign {
  enum class Kind : std::uint32_t { unit = 0, window_over = 1, stop = 2 };
  Kind kind = Kind::unit;
  std::int64_t first = 0, end = 0;
};
std::vector<std::byte> encode_assign(const Assign& assign);
Assign decode_assign(std::span<const std::byte> message);

/// A rank's parts of one scan of a check (CheckPart: its counts, then its chunks that found a
/// cell to list or a slack), sent to rank 0, which merges every rank's in chunk order. `check`
/// names the check and what it checks ("maximal of a.cedar", "correct of a.cedar against
/// s.json"; at most 16384 bytes), so that rank 0 refuses the parts of another.
struct CheckParts {
  std::string check;
  std::vector<CheckPart> parts;
};
std::vector<std::byte> encode_check_parts(const CheckParts& parts);
/// Throws cedar::Error ("check-parts message: …") for a truncated or too long message, a count,
/// chunk or length out of range.
CheckParts decode_check_parts(std::span<const std::byte> message);

/// How a rank's command ended (exit status, error and hint lines).
std::vector<std::byte> encode_end(const cli::Outcome& outcome);
cli::Outcome decode_end(std::span<const std::byte> message);

}  // namespace cedar::mpi
