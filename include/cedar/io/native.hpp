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
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/image.hpp"

namespace cedar {

/// The version this library writes (and the newest it reads).
inline constexpr int kNativeVersion = 1;
/// Bytes of the version-1 header; the zstd frame follows it.
inline constexpr std::size_t kNativeHeaderBytes = 168;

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
  std::uint64_t compressed_bytes = 0;  ///< the zstd frame
  std::uint64_t payload_bytes = 0;     ///< the payload, uncompressed
  std::uint64_t payload_xxh64 = 0;     ///< XXH64 (seed 0) of the uncompressed payload
};

// ---- in memory ----------------------------------------------------------------------------
/// The native encoding of an image. Throws cedar::Error ("<name>: image...: ...") when the image
/// is not valid (bad frame or quantisation, a value or the surround out of range), so that a
/// writer never produces a file the reader rejects.
template <int n>
std::vector<std::byte> encode_native(const Bir<n>& image, const std::string& name = "image");
template <int n>
std::vector<std::byte> encode_native(const Tir<n>& image, const std::string& name = "image");
template <int n>
std::vector<std::byte> encode_native(const Cdr<n>& image, const std::string& name = "image");

/// Decodes a whole native file held in memory; messages start with `source_name`.
AnyImage decode_native(std::span<const std::byte> bytes, const std::string& source_name);
/// The validated header of a native file held in memory (the payload is not decompressed).
NativeInfo decode_native_info(std::span<const std::byte> bytes, const std::string& source_name);

// ---- files --------------------------------------------------------------------------------
/// Writes atomically: a unique temporary file in the target's directory, write, fsync, rename
/// over `path`. On any failure the temporary file is removed and cedar::Error names `path`.
template <int n>
void write_native(const std::string& path, const Bir<n>& image);
template <int n>
void write_native(const std::string& path, const Tir<n>& image);
template <int n>
void write_native(const std::string& path, const Cdr<n>& image);

/// Reads a native file. The header is read and validated first, against the file's real size;
/// only then is the rest read.
AnyImage read_native(const std::string& path);
/// Reads and validates only the header (168 bytes) and the file's size.
NativeInfo read_native_info(const std::string& path);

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

#define CEDAR_NATIVE_EXTERN(n)                                                                \
  extern template std::vector<std::byte> encode_native<n>(const Bir<n>&, const std::string&); \
  extern template std::vector<std::byte> encode_native<n>(const Tir<n>&, const std::string&); \
  extern template std::vector<std::byte> encode_native<n>(const Cdr<n>&, const std::string&); \
  extern template void write_native<n>(const std::string&, const Bir<n>&);                    \
  extern template void write_native<n>(const std::string&, const Tir<n>&);                    \
  extern template void write_native<n>(const std::string&, const Cdr<n>&);
CEDAR_NATIVE_EXTERN(1)
CEDAR_NATIVE_EXTERN(2)
CEDAR_NATIVE_EXTERN(3)
CEDAR_NATIVE_EXTERN(4)
#undef CEDAR_NATIVE_EXTERN

}  // namespace cedar
