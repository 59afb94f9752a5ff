#pragma once
// cedar-mpi's messages (docs/mpi.md "Wire format"): what a rank sends rank 0 — the chunks it
// computed, then a summary of them, then how its command ended. Plain bytes, little-endian, so
// that the decoders can be tested without MPI (tests/mpi/wire_test.cpp); every field is checked,
// and a chunk's encoding is canonical (one chunk content, one message), as in the .cedar payload.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/grid.hpp"
#include "command_line.hpp"
#include "core/value_range.hpp"

namespace cedar::mpi {

/// MPI tags of the three messages (one communicator, MPI_COMM_WORLD).
inline constexpr int kTagChunk = 1;       ///< encode_chunk: one chunk's content
inline constexpr int kTagChunksDone = 2;  ///< encode_chunks_done: the sender's chunks are all sent
inline constexpr int kTagEnd = 3;         ///< encode_end: the sender's command ended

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

/// How a rank's command ended (exit status, error and hint lines).
std::vector<std::byte> encode_end(const cli::Outcome& outcome);
cli::Outcome decode_end(std::span<const std::byte> message);

}  // namespace cedar::mpi
