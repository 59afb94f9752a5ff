#pragma once
// SPEC §9, DESIGN "Reliability": the native file format (.cedar) for BIR, TIR and CDR images.
// docs/format.md specifies it byte by byte: a fixed 168-byte little-endian header (magic,
// version, kind, n, b, σ, origin, N, surround, γ, m, counts, sizes, XXH64 of the payload and of
// the header), then one zstd frame holding the payload: chunk map, uniform chunks' values, tile
// map, uniform tiles' values, dense tiles' in-grid cells, all bit-packed at b bits a value.
//
// Readers check every header field against the limits of frame.hpp and against the file size
// before they allocate anything, and throw cedar::Error naming the source, the field and the
// problem ("k.cedar: header.sigma: must be a finite number > 0, got nan"). Writers write a
// temporary file next to the target, fsync it and rename it over the target: a failed write never
// leaves a partial file under the target's name. The same image always gives the same bytes
// (fixed zstd level, one thread) with a given libzstd version.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/exec.hpp"
#include "cedar/image.hpp"

namespace cedar {

/// The version this library writes by default (and the newest it reads): version 2, chunked
/// and indexed (docs/format.md). Version 1 (one zstd frame) is still read, and written on request.
inline constexpr int kNativeVersion = 2;
/// The oldest version this library reads and writes.
inline constexpr int kNativeOldestVersion = 1;
/// Bytes of the header (both versions); version 1's zstd frame, version 2's index follows it.
inline constexpr std::size_t kNativeHeaderBytes = 168;
/// Version 2: bytes of one index entry (one per chunk of 64^n cells, in chunk order).
inline constexpr std::size_t kNativeIndexEntryBytes = 32;

/// How a native file is written.
struct NativeWriteOptions {
  int version = kNativeVersion;  ///< 1 or 2
  Exec exec;                     ///< version 2: chunks are compressed in parallel (same bytes)
};

/// What the header of a native file says (validated), without decoding the payload.
struct NativeInfo {
  int version = kNativeVersion;
  ImageKind kind = ImageKind::bir;
  int dimension = 0;                   ///< n
  double sigma = 0.0;                  ///< cell size σ
  std::vector<double> origin;          ///< o, n values
  std::vector<std::int64_t> size;      ///< N, n values
  std::int32_t surround = 0;           ///< v
  double gamma = 0.0;                  ///< CDR: quantum γ (0 for BIR and TIR)
  std::int32_t m = 0;                  ///< CDR: largest magnitude (0 for BIR and TIR)
  int bits = 0;                        ///< bits per stored value: BIR 1, TIR 2, CDR quant.bits
  std::int64_t cells = 0;              ///< ∏ N
  std::int64_t chunks = 0;             ///< chunks of 64ⁿ cells covering the grid
  std::int64_t uniform_chunks = 0;     ///< chunks stored as one value
  std::int64_t tiled_chunks = 0;       ///< chunks stored tile by tile
  std::int64_t tiles = 0;              ///< tiles of 8ⁿ cells covering the grid
  std::int64_t uniform_tiles = 0;      ///< tiles - dense_tiles (as Grid::uniform_tiles counts them)
  std::int64_t dense_tiles = 0;        ///< tiles stored cell by cell
  std::int64_t dense_cells = 0;        ///< in-grid cells of the dense tiles
  std::uint64_t file_bytes = 0;        ///< header + compressed payload
  std::uint64_t compressed_bytes = 0;  ///< v1: the zstd frame; v2: all chunks' zstd frames
  std::uint64_t payload_bytes = 0;     ///< the payload, uncompressed (v2: all chunks' payloads)
  std::uint64_t payload_xxh64 = 0;     ///< v1: XXH64 (seed 0) of the uncompressed payload
  std::uint64_t index_bytes = 0;       ///< v2: the index, 32 bytes per chunk (v1: 0)
  std::uint64_t index_xxh64 = 0;       ///< v2: XXH64 (seed 0) of the index
  std::uint64_t bytes_read = 0;        ///< bytes of the file read to answer (the header)
};

/// A box of cells, lo ≤ p < hi on every axis (n values each), in the file's cell indices. It
/// may reach beyond the image's domain: cells there hold the surround (SPEC §3).
struct CellBox {
  std::vector<std::int64_t> lo, hi;
};

/// What read_region returns: the image of exactly `box` (frame: origin o + σ·lo, size hi − lo)
/// and what reading it cost.
struct RegionRead {
  AnyImage image;
  std::uint64_t bytes_read = 0;  ///< bytes of the file read (header, index entries, chunks)
  std::int64_t chunks_read = 0;  ///< chunks whose data was read and decoded (v2)
  std::uint64_t file_bytes = 0;  ///< the file's size
};

// ---- in memory ----------------------------------------------------------------------------
/// The native encoding of an image. Throws cedar::Error ("<name>: image...: ...") when the image
/// is not valid (bad frame or quantisation, a value or the surround out of range), so that a
/// writer never produces a file the reader rejects.
template <int n>
std::vector<std::byte> encode_native(const Bir<n>& image, const std::string& name = "image",
                                     const NativeWriteOptions& options = {});
template <int n>
std::vector<std::byte> encode_native(const Tir<n>& image, const std::string& name = "image",
                                     const NativeWriteOptions& options = {});
template <int n>
std::vector<std::byte> encode_native(const Cdr<n>& image, const std::string& name = "image",
                                     const NativeWriteOptions& options = {});

/// Decodes a whole native file held in memory; messages start with `source_name`.
AnyImage decode_native(std::span<const std::byte> bytes, const std::string& source_name,
                       const Exec& exec = {});
/// The validated header of a native file held in memory (the payload is not decompressed).
NativeInfo decode_native_info(std::span<const std::byte> bytes, const std::string& source_name);

// ---- files --------------------------------------------------------------------------------
/// Writes atomically: a unique temporary file in the target's directory, write, fsync, rename
/// over `path`. On any failure the temporary file is removed and cedar::Error names `path`.
template <int n>
void write_native(const std::string& path, const Bir<n>& image,
                  const NativeWriteOptions& options = {});
template <int n>
void write_native(const std::string& path, const Tir<n>& image,
                  const NativeWriteOptions& options = {});
template <int n>
void write_native(const std::string& path, const Cdr<n>& image,
                  const NativeWriteOptions& options = {});

/// Reads a native file. The header is read and validated first, against the file's real size;
/// only then is the rest read (version 2: the index, then the chunks, decoded in parallel).
AnyImage read_native(const std::string& path, const Exec& exec = {});
/// Reads and validates only the header (168 bytes) and the file's size.
NativeInfo read_native_info(const std::string& path);
/// The cells of `box` (CellBox: n values lo and hi, lo < hi on every axis; cells beyond the
/// domain hold the surround). Version 2 reads the header, the index entries of the chunks the
/// box touches (and of each run's predecessor, to check that entries neither overlap nor leave
/// gaps) and those chunks only; version 1 reads and decodes the whole file. Equal, cell for
/// cell, to cropping read_native(path).
/// With `crop` false the image keeps the file's frame: the chunks the box touches hold their
/// values, the others the surround (for a tool that then reads the box's cells itself, e.g.
/// `cedar render` of one slice, with the file's own coordinates).
RegionRead read_region(const std::string& path, const CellBox& box, const Exec& exec = {},
                       bool crop = true);
/// read_region of a native file held in memory; messages start with `source_name`.
RegionRead decode_region(std::span<const std::byte> bytes, const std::string& source_name,
                         const CellBox& box, const Exec& exec = {}, bool crop = true);

/// Writes a version-2 file chunk by chunk in bounded memory (streaming `cedar make`): chunks
/// are appended in chunk order as they are given, the index and the header are written last,
/// then the temporary file is renamed over `path` (atomic, as write_native). The bytes are those
/// of write_native with version 2. Image is Bir<n>, Tir<n> or Cdr<n>.
template <class Image>
class NativeStreamWriter {
 public:
  /// `model` gives the frame, the quantisation and the surround (its grid is not looked at).
  NativeStreamWriter(const std::string& path, const Image& model, const Exec& exec = {});
  ~NativeStreamWriter();  ///< without finish(): removes the temporary file
  NativeStreamWriter(const NativeStreamWriter&) = delete;
  NativeStreamWriter& operator=(const NativeStreamWriter&) = delete;
  /// Encodes chunks [first, last) of `image` (the model's frame; its other chunks are not
  /// looked at) in parallel and appends them. first must be where the previous call stopped.
  void append(const Image& image, std::int64_t first, std::int64_t last);
  /// After the last chunk: index, header, fsync, rename.
  void finish();
  /// Chunks appended so far; bytes of chunk data written so far.
  std::int64_t chunks_written() const noexcept;
  std::uint64_t bytes_written() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Reads a native file that must hold exactly an `Image` (e.g. Cdr<3>); otherwise throws
/// "<path>: header.kind: holds a tir of dimension 2, expected a cdr of dimension 3".
template <class Image>
Image read_native_as(const std::string& path);

namespace detail {
/// Test and fuzz support. The uncompressed payload of a native file, checking nothing but that
/// the bytes after the header form one zstd frame of at most `max_bytes` declared bytes.
std::optional<std::vector<std::byte>> native_payload(std::span<const std::byte> file,
                                                     std::size_t max_bytes);
/// Test and fuzz support: `file` (at least a header's bytes) with its payload replaced by
/// `payload` when given (compressed; header.payload_bytes and compressed_bytes updated) and both
/// checksums recomputed. No other field is looked at, so malformed headers stay malformed.
/// Version 2 (no payload given): every checksum recomputed — each entry's frame checksum (when
/// the entry lies inside the file), each entry's own, the index's and the header's.
std::vector<std::byte> native_reseal(std::span<const std::byte> file,
                                     const std::vector<std::byte>* payload);
}  // namespace detail

template <class Image>
Image read_native_as(const std::string& path) {
  AnyImage any = read_native(path);
  if (Image* image = std::get_if<Image>(&any)) return std::move(*image);
  throw Error(path + ": header.kind: holds " + describe(any) + ", expected " +
              describe_kind(Image::kind, image_dimension<Image>));
}

#define CEDAR_NATIVE_EXTERN(n)                                                               \
  extern template std::vector<std::byte> encode_native<n>(const Bir<n>&, const std::string&, \
                                                          const NativeWriteOptions&);        \
  extern template std::vector<std::byte> encode_native<n>(const Tir<n>&, const std::string&, \
                                                          const NativeWriteOptions&);        \
  extern template std::vector<std::byte> encode_native<n>(const Cdr<n>&, const std::string&, \
                                                          const NativeWriteOptions&);        \
  extern template void write_native<n>(const std::string&, const Bir<n>&,                    \
                                       const NativeWriteOptions&);                           \
  extern template void write_native<n>(const std::string&, const Tir<n>&,                    \
                                       const NativeWriteOptions&);                           \
  extern template void write_native<n>(const std::string&, const Cdr<n>&,                    \
                                       const NativeWriteOptions&);                           \
  extern template class NativeStreamWriter<Bir<n>>;                                          \
  extern template class NativeStreamWriter<Tir<n>>;                                          \
  extern template class NativeStreamWriter<Cdr<n>>;
CEDAR_NATIVE_EXTERN(1)
CEDAR_NATIVE_EXTERN(2)
CEDAR_NATIVE_EXTERN(3)
CEDAR_NATIVE_EXTERN(4)
#undef CEDAR_NATIVE_EXTERN

}  // namespace cedar
