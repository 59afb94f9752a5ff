#pragma once
// Internal (src/io/native.cpp): version 2's chunks as separate pieces, for writers that compress
// chunks in one place and write them in another — cedar-mpi's ranks compress their own chunks
// and rank 0 writes them in chunk order (docs/mpi.md). A chunk's encoding is a pure function of
// its cells, so a file assembled from chunks encoded anywhere is the one write_native writes.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cedar/exec.hpp"
#include "cedar/image.hpp"

namespace cedar::native_detail {

/// One chunk as version 2 stores it (docs/format.md "Version 2", the index entry and the frame):
/// uniform (its stored value, no frame) or a zstd frame of its payload, with what the payload
/// holds (for the header's totals).
struct EncodedChunk {
  bool uniform = true;
  std::uint32_t stored = 0;         ///< uniform: the stored value (v − lo)
  std::uint32_t payload_bytes = 0;  ///< tiled: the uncompressed payload's size
  std::uint64_t frame_xxh64 = 0;    ///< tiled: XXH64 (seed 0) of `frame`
  std::uint64_t uniform_tiles = 0, dense_tiles = 0, dense_cells = 0;  ///< tiled: its tiles
  std::vector<std::byte> frame;                                       ///< tiled: the zstd frame
};

/// Bytes of the header that name the image (0..103: magic, version 2, kind, n, b, σ, origin, N,
/// surround, m, γ): two images with the same identity have files that differ only in their cells.
inline constexpr std::size_t kIdentityBytes = 104;

/// `model`'s identity (its cells are not looked at; its grid has the frame's size). Throws
/// cedar::Error ("<name>: image…: …") for a model write_native would refuse (frame, quantisation,
/// surround).
template <class Image>
std::array<std::byte, kIdentityBytes> identity_of(const Image& model, const std::string& name);

/// Encodes chunks `chunks` (Grid's linear chunk numbers) of `image` in parallel, each on its own:
/// what write_native stores for them, for any thread count. The image's other chunks are not
/// looked at. Throws cedar::Error as write_native does (a value out of range, a bad frame).
template <class Image>
std::vector<EncodedChunk> encode_chunks(const Image& image, std::span<const std::int64_t> chunks,
                                        const Exec& exec, const std::string& name);

/// Throws cedar::Error ("chunk k: …") when `c` cannot be chunk k of an image of dimension n, b
/// bits a value and `levels` stored values (0..levels−1): a stored value out of range, a frame
/// whose checksum, size or declared content size disagrees with its fields, tile counts no chunk
/// has. The payload is not decompressed: a frame that passes is one an encoder made for a chunk
/// of this shape (the checksum catches corruption in transit), not proven canonical.
void check_encoded(const EncodedChunk& c, std::int64_t k, int n, int bits, std::uint64_t levels);

/// Writes a version-2 file from encoded chunks given in chunk order, streamed (the index and the
/// header last) and atomic (a temporary file renamed over `path` by finish(); destroyed before,
/// it removes the temporary file). Each chunk is checked by check_encoded. Image is Bir<n>,
/// Tir<n> or Cdr<n>.
template <class Image>
class ChunkFileWriter {
 public:
  /// `model` gives the identity (frame, quantisation, surround); its grid is not looked at.
  ChunkFileWriter(const std::string& path, const Image& model);
  ~ChunkFileWriter();
  ChunkFileWriter(const ChunkFileWriter&) = delete;
  ChunkFileWriter& operator=(const ChunkFileWriter&) = delete;
  std::int64_t chunks() const noexcept;  ///< of the whole grid
  std::int64_t added() const noexcept;   ///< the next chunk to add
  std::uint64_t data_bytes() const noexcept;
  /// Appends chunk added() (checked first; "<path>: cannot write: chunk k: …" if it is wrong).
  void add(const EncodedChunk& chunk);
  /// After the last chunk: index, header, fsync, rename.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace cedar::native_detail
