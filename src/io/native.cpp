// SPEC §9, DESIGN "Reliability": the native file format. docs/format.md is the specification of
// every byte; the offsets below are its table. Decoding validates in the order the document
// gives, so that a malformed file is described by the first field that is wrong, and nothing is
// allocated from a header's claims before they have been checked against the limits of
// frame.hpp and against the real size of the file.

#include "cedar/io/native.hpp"

#include <unistd.h>
#include <xxhash.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <random>
#include <system_error>

#include "cedar/detail/format.hpp"
#include "core/atomic_file.hpp"
#include "core/bytes.hpp"
#include "core/errors.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/value_range.hpp"
#include "io/native_chunks.hpp"

namespace cedar {
namespace {

using detail::fail;
using detail::format_number;
using detail::load_f64;
using detail::load_le;
using detail::range_of;
using detail::store_f64;
using detail::store_le;
using detail::ValueRange;

// ---- the layout (docs/format.md, "Header") -----------------------------------------------------
constexpr std::array<std::uint8_t, 10> kMagic = {0x89, 'C',  'E',  'D',  'A',
                                                 'R',  '\r', '\n', 0x1A, '\n'};
constexpr std::size_t kOffVersion = 10;             // u16
constexpr std::size_t kOffKind = 12;                // u8
constexpr std::size_t kOffDimension = 13;           // u8
constexpr std::size_t kOffBits = 14;                // u8
constexpr std::size_t kOffReserved = 15;            // u8
constexpr std::size_t kOffSigma = 16;               // f64
constexpr std::size_t kOffOrigin = 24;              // f64[4]
constexpr std::size_t kOffSize = 56;                // u64[4]
constexpr std::size_t kOffSurround = 88;            // i32
constexpr std::size_t kOffM = 92;                   // i32
constexpr std::size_t kOffGamma = 96;               // f64
constexpr std::size_t kOffTiledChunks = 104;        // u64
constexpr std::size_t kOffUniformTileValues = 112;  // u64
constexpr std::size_t kOffDenseTiles = 120;         // u64
constexpr std::size_t kOffDenseCells = 128;         // u64
constexpr std::size_t kOffPayloadBytes = 136;       // u64
constexpr std::size_t kOffCompressedBytes = 144;    // u64
constexpr std::size_t kOffPayloadHash = 152;        // u64
constexpr std::size_t kOffHeaderHash = 160;         // u64
static_assert(kOffHeaderHash + 8 == kNativeHeaderBytes);
// Version 2 (docs/format.md, "Version 2"): bytes 144 and 152 change meaning.
constexpr std::size_t kOffDataBytes = 144;  // u64: all chunks' zstd frames
constexpr std::size_t kOffIndexHash = 152;  // u64: XXH64 of the index
constexpr std::size_t kEntryBytes = kNativeIndexEntryBytes;

constexpr int kTileSide = 8;
constexpr int kChunkSide = 64;
/// No zstd frame decompresses to more than 32768 times its size: a block regenerates at most
/// 128 KiB and costs at least 4 bytes (a 3-byte block header and an RLE byte).
constexpr std::uint64_t kZstdMaxExpansion = 32768;
/// Fixed, so that the same image always gives the same bytes (docs/format.md, "Compression").
constexpr int kZstdLevel = 9;

std::uint64_t xxh64(const void* data, std::size_t bytes) noexcept {
  return XXH64(data, bytes, 0);
}

std::string hex(std::uint64_t x) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(x));
  return buf;
}
std::string num(std::uint64_t x) {
  return std::to_string(x);
}

// ---- bit streams (LSB first) ----------------------------------------------------------------
class BitWriter {
 public:
  void put(std::uint32_t value, int bits) {
    acc_ |= static_cast<std::uint64_t>(value) << filled_;
    filled_ += bits;
    while (filled_ >= 8) {
      bytes_.push_back(static_cast<std::byte>(acc_ & 0xFF));
      acc_ >>= 8;
      filled_ -= 8;
    }
  }
  /// Pads the last byte with zero bits and returns the bytes.
  std::vector<std::byte>& finish() {
    if (filled_ > 0) bytes_.push_back(static_cast<std::byte>(acc_ & 0xFF));
    acc_ = 0;
    filled_ = 0;
    return bytes_;
  }

 private:
  std::vector<std::byte> bytes_;
  std::uint64_t acc_ = 0;
  int filled_ = 0;
};

/// Reads `count` values of `bits` bits from a section. The buffer has 8 readable bytes beyond
/// every section, so a read never needs a bounds check beyond the count.
class BitReader {
 public:
  BitReader() = default;
  BitReader(const std::byte* section, std::uint64_t section_bytes, std::uint64_t count, int bits)
      : at_(section),
        bytes_(section_bytes),
        left_(count),
        bits_(bits),
        mask_(bits == 32 ? 0xFFFFFFFFu : (std::uint64_t{1} << bits) - 1) {}
  std::uint64_t left() const noexcept { return left_; }
  std::uint32_t get() noexcept {
    std::uint64_t word;
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(&word, at_ + (pos_ >> 3), 8);
    } else {
      word = load_le(at_ + (pos_ >> 3), 8);
    }
    const std::uint32_t v = static_cast<std::uint32_t>((word >> (pos_ & 7)) & mask_);
    pos_ += static_cast<std::uint64_t>(bits_);
    --left_;
    return v;
  }
  /// After the last value: the bits that pad the section's last byte must be zero.
  bool padding_is_zero() const noexcept {
    if ((pos_ & 7) == 0) return true;
    const auto last = std::to_integer<std::uint32_t>(at_[bytes_ - 1]);
    return (last >> (pos_ & 7)) == 0;
  }

 private:
  const std::byte* at_ = nullptr;
  std::uint64_t bytes_ = 0;
  std::uint64_t left_ = 0;
  std::uint64_t pos_ = 0;
  int bits_ = 1;
  std::uint64_t mask_ = 1;
};

std::uint64_t packed_bytes(std::uint64_t count, int bits) noexcept {
  return (count * static_cast<std::uint64_t>(bits) + 7) / 8;
}

// ---- kinds ----------------------------------------------------------------------------------
// Values of a kind are stored as value − lo of range_of(kind, m) (core/value_range.hpp): BIR
// 0..1, TIR −1..1 as 0..2, CDR −m..m as 0..2m.

bool surround_valid(ImageKind kind, std::int32_t m, std::int64_t v) noexcept {
  switch (kind) {
    case ImageKind::bir:
      return v == 0 || v == 1;
    case ImageKind::tir:
      return v == -1 || v == 1;
    case ImageKind::cdr:
      return v == m || v == -static_cast<std::int64_t>(m);
  }
  return false;
}

std::string surround_rule(ImageKind kind, std::int32_t m) {
  switch (kind) {
    case ImageKind::bir:
      return "0 or 1 for a bir";
    case ImageKind::tir:
      return "-1 or +1 for a tir";
    case ImageKind::cdr:
      return "-m or +m for a cdr (" + std::to_string(-static_cast<std::int64_t>(m)) + " or " +
             std::to_string(m) + ")";
  }
  return "?";
}

// ---- grid geometry --------------------------------------------------------------------------
template <int n>
Index<n> div_up(const Index<n>& a, std::int64_t d) noexcept {
  Index<n> r;
  for (int i = 0; i < n; ++i) r[i] = (a[i] + d - 1) / d;
  return r;
}

template <int n>
std::int64_t product(const Index<n>& a) noexcept {
  std::int64_t p = 1;
  for (int i = 0; i < n; ++i) p *= a[i];
  return p;
}

/// Steps p through 0 ≤ p < extent, axis 0 fastest; false after the last.
template <int n>
bool next_index(Index<n>& p, const Index<n>& extent) noexcept {
  for (int i = 0; i < n; ++i) {
    if (++p[i] < extent[i]) return true;
    p[i] = 0;
  }
  return false;
}

template <int n>
std::string index_text(const Index<n>& p) {
  std::string s = "(";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + std::to_string(p[i]);
  return s + ")";
}

/// The tile of chunk c with local index l (axis 0 fastest, 3 bits per axis); false if it lies
/// beyond the grid.
template <int n>
bool tile_of(const Index<n>& c, int l, const Index<n>& tiles, Index<n>& t) noexcept {
  for (int i = 0; i < n; ++i) {
    t[i] = c[i] * (kChunkSide / kTileSide) + ((l >> (3 * i)) & 7);
    if (t[i] >= tiles[i]) return false;
  }
  return true;
}

/// Which of a tile's 8ⁿ cells (axis 0 fastest) lie inside a grid of size N; returns their count.
template <int n>
int tile_mask(const Index<n>& t, const Index<n>& size, std::span<std::uint8_t> mask) noexcept {
  std::array<int, 4> extent{};
  bool full = true;
  for (int i = 0; i < n; ++i) {
    extent[static_cast<std::size_t>(i)] =
        static_cast<int>(std::min<std::int64_t>(kTileSide, size[i] - t[i] * kTileSide));
    full = full && extent[static_cast<std::size_t>(i)] == kTileSide;
  }
  constexpr int cells = 1 << (3 * n);
  if (full) {
    std::fill(mask.begin(), mask.end(), std::uint8_t{1});
    return cells;
  }
  int count = 0;
  for (int k = 0; k < cells; ++k) {
    bool inside = true;
    for (int i = 0; i < n; ++i)
      inside = inside && ((k >> (3 * i)) & 7) < extent[static_cast<std::size_t>(i)];
    mask[static_cast<std::size_t>(k)] = inside ? 1 : 0;
    count += inside;
  }
  return count;
}

// ---- the header -----------------------------------------------------------------------------
struct Header {
  ImageKind kind = ImageKind::bir;
  int n = 1;
  int bits = 1;
  double sigma = 1.0;
  std::array<double, 4> origin{};
  std::array<std::int64_t, 4> size{};
  std::int32_t surround = 0;
  std::int32_t m = 0;
  double gamma = 0.0;
  std::int64_t cells = 0, chunks = 0, tiles = 0;
  std::uint64_t tiled_chunks = 0, uniform_tile_values = 0, dense_tiles = 0, dense_cells = 0;
  std::uint64_t payload_bytes = 0, compressed_bytes = 0, payload_xxh64 = 0;
  std::array<std::uint64_t, 5>
      section_bytes{};  // chunk map, chunk values, tile map, tile values, cells
  int version = 1;
  // Version 2: compressed_bytes is header.data_bytes; the index follows the header.
  std::uint64_t index_xxh64 = 0;
  std::uint64_t index_bytes() const noexcept {
    return version == 2 ? static_cast<std::uint64_t>(chunks) * kEntryBytes : 0;
  }
  std::uint64_t data_start() const noexcept { return kNativeHeaderBytes + index_bytes(); }
};

template <int n>
void check_frame(const Header& h, const std::string& source) {
  Vec<n> origin;
  Index<n> size;
  for (int i = 0; i < n; ++i) {
    origin[i] = h.origin[static_cast<std::size_t>(i)];
    size[i] = h.size[static_cast<std::size_t>(i)];
  }
  try {
    (void)Frame<n>::make(h.sigma, origin, size);
  } catch (const Error& e) {
    fail(source, std::string("header.") + e.what());
  }
}

void check_frame_any(const Header& h, const std::string& source) {
  switch (h.n) {
    case 1:
      check_frame<1>(h, source);
      break;
    case 2:
      check_frame<2>(h, source);
      break;
    case 3:
      check_frame<3>(h, source);
      break;
    default:
      check_frame<4>(h, source);
      break;
  }
}

/// Validates the header (docs/format.md, "Validation", steps 1–7). `head` holds the file's first
/// bytes (all of them if fewer than a header), `file_bytes` the whole file's size.
/// Steps 1–2: the magic (a prefix of it is a truncated file, anything else is not ours), the
/// version, and a whole header's bytes.
void check_magic_and_version(std::span<const std::byte> head, std::uint64_t file_bytes,
                             const std::string& source) {
  const std::size_t have = head.size();
  for (std::size_t k = 0; k < std::min(have, kMagic.size()); ++k) {
    if (std::to_integer<std::uint8_t>(head[k]) != kMagic[k]) {
      fail(source,
           "header.magic: not a cedar native file (it must start with the 10 bytes "
           "89 43 45 44 41 52 0D 0A 1A 0A, \"\\x89CEDAR\\r\\n\\x1a\\n\")");
    }
  }
  std::uint64_t version = 0;  // not known before bytes 10-11
  const auto truncated = [&] {
    fail(source, "header: truncated: the file has " + num(file_bytes) + " bytes, a " +
                     (version ? "version-" + num(version) + " header" : std::string("header")) +
                     " has " + num(kNativeHeaderBytes));
  };
  if (have < kOffVersion + 2) truncated();
  // 2. Version.
  version = load_le(head.data() + kOffVersion, 2);
  if (version < static_cast<std::uint64_t>(kNativeOldestVersion) ||
      version > static_cast<std::uint64_t>(kNativeVersion)) {
    fail(source, "header.version: unsupported version " + num(version) +
                     " (this reader reads versions " + std::to_string(kNativeOldestVersion) +
                     " to " + std::to_string(kNativeVersion) + ")");
  }
  if (have < kNativeHeaderBytes) truncated();
}

/// Step 3: kind, dimension, bits, reserved.
void read_kind(const std::byte* b, Header& h, const std::string& source) {
  const auto kind = load_le(b + kOffKind, 1);
  if (kind < 1 || kind > 3)
    fail(source, "header.kind: must be 1 (bir), 2 (tir) or 3 (cdr), got " + num(kind));
  h.kind = static_cast<ImageKind>(kind);
  const auto dimension = load_le(b + kOffDimension, 1);
  if (dimension < 1 || dimension > 4)
    fail(source, "header.dimension: must be from 1 to 4, got " + num(dimension));
  h.n = static_cast<int>(dimension);
  const auto reserved = load_le(b + kOffReserved, 1);
  if (reserved != 0) fail(source, "header.reserved: must be 0, got " + num(reserved));
  const auto bits = load_le(b + kOffBits, 1);
  if (h.kind == ImageKind::bir && bits != 1)
    fail(source, "header.bits: must be 1 for a bir, got " + num(bits));
  if (h.kind == ImageKind::tir && bits != 2)
    fail(source, "header.bits: must be 2 for a tir, got " + num(bits));
  if (h.kind == ImageKind::cdr && (bits < 2 || bits > 32)) {
    fail(source, "header.bits: must be from 2 to 32 for a cdr, got " + num(bits));
  }
  h.bits = static_cast<int>(bits);
}

/// Step 4: the frame — unused slots zero, then the same rules as Frame::make.
void read_frame(const std::byte* b, Header& h, const std::string& source) {
  h.sigma = load_f64(b + kOffSigma);
  for (int i = 0; i < 4; ++i) {
    const std::string at = "[" + std::to_string(i) + "]";
    const auto o = load_le(b + kOffOrigin + 8 * static_cast<std::size_t>(i), 8);
    const auto s = load_le(b + kOffSize + 8 * static_cast<std::size_t>(i), 8);
    if (i >= h.n) {
      if (o != 0)
        fail(source, "header.origin" + at + ": must be 0 (all bits) beyond the dimension " +
                         std::to_string(h.n));
      if (s != 0)
        fail(source, "header.size" + at + ": must be 0 beyond the dimension " +
                         std::to_string(h.n) + ", got " + num(s));
      continue;
    }
    if (s < 1 || s > static_cast<std::uint64_t>(kMaxCellsPerAxis)) {
      fail(source, "header.size" + at + ": must be from 1 to " + std::to_string(kMaxCellsPerAxis) +
                       ", got " + num(s));
    }
    h.origin[static_cast<std::size_t>(i)] = std::bit_cast<double>(o);
    h.size[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(s);
  }
  check_frame_any(h, source);
}

/// Step 5: quantisation and surround.
void read_quant(const std::byte* b, Header& h, const std::string& source) {
  const std::string kind_name = image_kind_name(h.kind);
  const auto m_raw = static_cast<std::int32_t>(static_cast<std::uint32_t>(load_le(b + kOffM, 4)));
  const auto gamma_raw = load_le(b + kOffGamma, 8);
  h.gamma = std::bit_cast<double>(gamma_raw);
  if (h.kind == ImageKind::cdr) {
    try {
      const Quant q = Quant::make(h.gamma, m_raw, h.bits);
      h.m = q.m;
    } catch (const Error& e) {
      fail(source, std::string("header.") + e.what());
    }
  } else {
    if (m_raw != 0)
      fail(source, "header.m: must be 0 for a " + kind_name + ", got " + std::to_string(m_raw));
    if (gamma_raw != 0)
      fail(source,
           "header.gamma: must be 0 for a " + kind_name + ", got " + format_number(h.gamma));
  }
  h.surround = static_cast<std::int32_t>(static_cast<std::uint32_t>(load_le(b + kOffSurround, 4)));
  if (!surround_valid(h.kind, h.m, h.surround)) {
    fail(source, "header.surround: must be " + surround_rule(h.kind, h.m) + ", got " +
                     std::to_string(h.surround));
  }
}

/// Step 6: the counts, against what the frame allows, and the payload size they imply.
void read_counts(const std::byte* b, Header& h, const std::string& source) {
  h.cells = 1;
  h.chunks = 1;
  h.tiles = 1;
  for (int i = 0; i < h.n; ++i) {
    const std::int64_t s = h.size[static_cast<std::size_t>(i)];
    h.cells *= s;  // ≤ kMaxCells (checked by Frame::make)
    h.chunks *= (s + kChunkSide - 1) / kChunkSide;
    h.tiles *= (s + kTileSide - 1) / kTileSide;
  }
  const auto tiles_per_chunk = std::uint64_t{1} << (3 * h.n);
  const auto cells_per_tile = std::uint64_t{1} << (3 * h.n);
  h.tiled_chunks = load_le(b + kOffTiledChunks, 8);
  h.uniform_tile_values = load_le(b + kOffUniformTileValues, 8);
  h.dense_tiles = load_le(b + kOffDenseTiles, 8);
  h.dense_cells = load_le(b + kOffDenseCells, 8);
  const auto chunks = static_cast<std::uint64_t>(h.chunks);
  const auto tiles = static_cast<std::uint64_t>(h.tiles);
  const auto cells = static_cast<std::uint64_t>(h.cells);
  if (h.tiled_chunks > chunks) {
    fail(source, "header.tiled_chunks: must be at most " + num(chunks) +
                     " (the chunks of the grid), got " + num(h.tiled_chunks));
  }
  if (h.uniform_tile_values > tiles) {
    fail(source, "header.uniform_tile_values: must be at most " + num(tiles) +
                     " (the tiles of the grid), got " + num(h.uniform_tile_values));
  }
  if (h.dense_tiles > tiles) {
    fail(source, "header.dense_tiles: must be at most " + num(tiles) +
                     " (the tiles of the grid), got " + num(h.dense_tiles));
  }
  const std::uint64_t listed = h.uniform_tile_values + h.dense_tiles;  // ≤ 2^41: no overflow
  const std::uint64_t listed_max = std::min(tiles, h.tiled_chunks * tiles_per_chunk);
  if (listed < h.tiled_chunks || listed > listed_max) {
    fail(source, "header.uniform_tile_values: with header.dense_tiles = " + num(h.dense_tiles) +
                     ", the " + num(h.tiled_chunks) + " tiled chunks would list " + num(listed) +
                     " tiles; they list from " + num(h.tiled_chunks) + " to " + num(listed_max));
  }
  const std::uint64_t cells_max = std::min(cells, h.dense_tiles * cells_per_tile);
  if (h.dense_cells < 2 * h.dense_tiles || h.dense_cells > cells_max) {
    fail(source, "header.dense_cells: " + num(h.dense_tiles) + " dense tiles hold from " +
                     num(2 * h.dense_tiles) + " to " + num(cells_max) + " in-grid cells, got " +
                     num(h.dense_cells));
  }
  h.section_bytes = {packed_bytes(chunks, 1), packed_bytes(chunks - h.tiled_chunks, h.bits),
                     packed_bytes(listed, 1), packed_bytes(h.uniform_tile_values, h.bits),
                     packed_bytes(h.dense_cells, h.bits)};
  std::uint64_t expected = 0;
  for (const std::uint64_t s : h.section_bytes) expected += s;
  h.payload_bytes = load_le(b + kOffPayloadBytes, 8);
  if (h.version == 2) {
    // Each tiled chunk stores its tile map, tile values and dense cells as sections of its own,
    // each padded to a whole byte: the sum lies between the unpadded total and 3 bytes more a
    // chunk. (Version 2 has no chunk map or chunk values in the payload: the index holds them.)
    const std::uint64_t k = h.tiled_chunks;
    const std::uint64_t bits = static_cast<std::uint64_t>(h.bits);
    const std::uint64_t low = packed_bytes(listed, 1) +
                              packed_bytes(h.uniform_tile_values, h.bits) +
                              packed_bytes(h.dense_cells, h.bits);
    const std::uint64_t high = (listed + 7 * k) / 8 + (h.uniform_tile_values * bits + 7 * k) / 8 +
                               (h.dense_cells * bits + 7 * k) / 8;
    if (h.payload_bytes < low || h.payload_bytes > high) {
      fail(source, "header.payload_bytes: the counts take from " + num(low) + " to " + num(high) +
                       " bytes, got " + num(h.payload_bytes));
    }
    return;
  }
  if (h.payload_bytes != expected) {
    fail(source, "header.payload_bytes: must be " + num(expected) +
                     " (what the counts take), got " + num(h.payload_bytes));
  }
}

/// Step 7: the header's checksum, then the sizes against the file.
void check_sizes(const std::byte* b, Header& h, std::uint64_t file_bytes,
                 const std::string& source) {
  const std::uint64_t stored = load_le(b + kOffHeaderHash, 8);
  const std::uint64_t computed = xxh64(b, kOffHeaderHash);
  if (stored != computed) {
    fail(source, "header.header_xxh64: checksum mismatch (stored " + hex(stored) +
                     ", the header hashes to " + hex(computed) + "): the header is corrupt");
  }
  if (h.version == 2) {
    h.compressed_bytes = load_le(b + kOffDataBytes, 8);
    h.index_xxh64 = load_le(b + kOffIndexHash, 8);
    const std::uint64_t after = file_bytes - kNativeHeaderBytes;
    if (h.index_bytes() > after) {
      fail(source, "index: truncated: the " + num(static_cast<std::uint64_t>(h.chunks)) +
                       " chunks take " + num(h.index_bytes()) + " index bytes, the file has " +
                       num(after) + " after the header");
    }
    const std::uint64_t data = after - h.index_bytes();
    if (h.compressed_bytes > data) {
      fail(source, "payload: truncated: header.data_bytes says " + num(h.compressed_bytes) +
                       " bytes, the file has " + num(data) + " after the index");
    }
    if (h.compressed_bytes < data) {
      fail(source, "payload: " + num(data - h.compressed_bytes) + " trailing bytes after the " +
                       num(h.compressed_bytes) + " of header.data_bytes");
    }
    if ((h.tiled_chunks == 0) != (h.compressed_bytes == 0)) {
      fail(source, "header.data_bytes: must be 0 exactly when header.tiled_chunks is 0, got " +
                       num(h.compressed_bytes) + " with " + num(h.tiled_chunks) + " tiled chunks");
    }
    if ((h.payload_bytes + kZstdMaxExpansion - 1) / kZstdMaxExpansion > h.compressed_bytes) {
      fail(source, "header.payload_bytes: " + num(h.payload_bytes) +
                       " bytes cannot come from zstd frames of " + num(h.compressed_bytes) +
                       " bytes (they expand at most " + num(kZstdMaxExpansion) + " times)");
    }
    return;
  }
  h.compressed_bytes = load_le(b + kOffCompressedBytes, 8);
  const std::uint64_t after = file_bytes - kNativeHeaderBytes;
  if (h.compressed_bytes > after) {
    fail(source, "payload: truncated: header.compressed_bytes says " + num(h.compressed_bytes) +
                     " bytes, the file has " + num(after) + " after the header");
  }
  if (h.compressed_bytes < after) {
    fail(source, "payload: " + num(after - h.compressed_bytes) + " trailing bytes after the " +
                     num(h.compressed_bytes) + " of header.compressed_bytes");
  }
  // payload_bytes ≤ 32768 · compressed_bytes, divided rather than multiplied: no overflow.
  if ((h.payload_bytes + kZstdMaxExpansion - 1) / kZstdMaxExpansion > h.compressed_bytes) {
    fail(source, "header.payload_bytes: " + num(h.payload_bytes) +
                     " bytes cannot come from a zstd frame of " + num(h.compressed_bytes) +
                     " bytes (it expands at most " + num(kZstdMaxExpansion) + " times)");
  }
  h.payload_xxh64 = load_le(b + kOffPayloadHash, 8);
}

Header parse_header(std::span<const std::byte> head, std::uint64_t file_bytes,
                    const std::string& source) {
  check_magic_and_version(head, file_bytes, source);
  const std::byte* b = head.data();
  Header h;
  h.version = static_cast<int>(load_le(b + kOffVersion, 2));
  read_kind(b, h, source);
  read_frame(b, h, source);
  read_quant(b, h, source);
  read_counts(b, h, source);
  check_sizes(b, h, file_bytes, source);
  return h;
}

NativeInfo info_of(const Header& h, std::uint64_t file_bytes) {
  NativeInfo info;
  info.version = h.version;
  info.kind = h.kind;
  info.dimension = h.n;
  info.sigma = h.sigma;
  info.origin.assign(h.origin.begin(), h.origin.begin() + h.n);
  info.size.assign(h.size.begin(), h.size.begin() + h.n);
  info.surround = h.surround;
  info.gamma = h.gamma;
  info.m = h.m;
  info.bits = h.bits;
  info.cells = h.cells;
  info.chunks = h.chunks;
  info.tiled_chunks = static_cast<std::int64_t>(h.tiled_chunks);
  info.uniform_chunks = h.chunks - info.tiled_chunks;
  info.tiles = h.tiles;
  info.dense_tiles = static_cast<std::int64_t>(h.dense_tiles);
  info.uniform_tiles = h.tiles - info.dense_tiles;
  info.dense_cells = static_cast<std::int64_t>(h.dense_cells);
  info.file_bytes = file_bytes;
  info.compressed_bytes = h.compressed_bytes;
  info.payload_bytes = h.payload_bytes;
  info.payload_xxh64 = h.payload_xxh64;
  info.index_bytes = h.index_bytes();
  info.index_xxh64 = h.index_xxh64;
  info.bytes_read = kNativeHeaderBytes;
  return info;
}

// ---- the payload ----------------------------------------------------------------------------
/// Decompresses and verifies the payload (docs/format.md, "Validation", step 8). The result has 8
/// zero bytes beyond the payload for the bit readers.
std::vector<std::byte> decompress_payload(const Header& h, std::span<const std::byte> frame,
                                          const std::string& source) {
  const unsigned long long declared = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR) fail(source, "payload: not a zstd frame");
  if (declared == ZSTD_CONTENTSIZE_UNKNOWN)
    fail(source, "payload: the zstd frame does not declare its content size");
  if (declared != h.payload_bytes) {
    fail(source, "payload: the zstd frame declares " + num(declared) +
                     " bytes, header.payload_bytes says " + num(h.payload_bytes));
  }
  const std::size_t frame_bytes = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
  if (ZSTD_isError(frame_bytes))
    fail(source, std::string("payload: zstd: ") + ZSTD_getErrorName(frame_bytes));
  if (frame_bytes != frame.size()) {
    fail(source,
         "payload: " + num(frame.size() - frame_bytes) + " bytes after the end of the zstd frame");
  }
  // Checked above: payload_bytes ≤ 32768 × the file's real size.
  std::vector<std::byte> payload(static_cast<std::size_t>(h.payload_bytes) + 8);
  const std::size_t got = ZSTD_decompress(payload.data(), static_cast<std::size_t>(h.payload_bytes),
                                          frame.data(), frame.size());
  if (ZSTD_isError(got)) fail(source, std::string("payload: zstd: ") + ZSTD_getErrorName(got));
  if (got != h.payload_bytes) {
    fail(source, "payload: the zstd frame holds " + num(got) +
                     " bytes, header.payload_bytes says " + num(h.payload_bytes));
  }
  const std::uint64_t computed = xxh64(payload.data(), got);
  if (computed != h.payload_xxh64) {
    fail(source, "payload: checksum mismatch (header.payload_xxh64 is " + hex(h.payload_xxh64) +
                     ", the payload hashes to " + hex(computed) + "): the file is corrupt");
  }
  return payload;
}

/// Reads one stored value and turns it into a cell value, refusing one outside the kind's range;
/// `what()` names the chunk, tile or cell for the message. Versions 1 and 2 alike.
struct StoredValue {
  const std::string& source;
  const Header& h;
  ValueRange range;
  StoredValue(const std::string& file, const Header& header)
      : source(file), h(header), range(range_of(header.kind, header.m)) {}
  template <class What>
  std::int32_t operator()(BitReader& r, const What& what) const {
    const std::int64_t v = static_cast<std::int64_t>(r.get()) + range.lo;
    if (!range.contains(v)) {
      fail(source, "payload: " + what() + " holds the stored value " +
                       std::to_string(v - range.lo) + ", which is " + std::to_string(v) +
                       ", outside the " + image_kind_name(h.kind) + " range " + range.text());
    }
    return static_cast<std::int32_t>(v);
  }
};

/// The in-grid cells of dense tile t (padding 0 in `values`), refused when they all hold one value
/// (such a tile must be stored as one value). Versions 1 and 2 alike.
template <int n, std::size_t cells_per_tile>
void read_dense_tile(const StoredValue& value, BitReader& cells, const Index<n>& t,
                     const std::array<std::uint8_t, cells_per_tile>& mask,
                     std::array<std::int32_t, cells_per_tile>& values) {
  bool varied = false, have_v0 = false;
  std::int32_t v0 = 0;
  for (std::size_t k = 0; k < cells_per_tile; ++k) {
    if (!mask[k]) {
      values[k] = 0;
      continue;
    }
    const std::int32_t v = value(cells, [&] {
      Index<n> p;
      for (int i = 0; i < n; ++i)
        p[i] = t[i] * kTileSide + ((static_cast<std::int64_t>(k) >> (3 * i)) & 7);
      return "cell " + index_text<n>(p);
    });
    values[k] = v;
    varied = varied || (have_v0 && v != v0);
    if (!have_v0) v0 = v;
    have_v0 = true;
  }
  if (!varied) {
    fail(value.source, "payload: tile " + index_text<n>(t) +
                           " is stored dense but all its cells hold " + std::to_string(v0) +
                           " (it must be stored as one value)");
  }
}

template <int n>
void decode_grid(const Header& h, const std::vector<std::byte>& payload, ImageBase<n>& out,
                 const std::string& source) {
  constexpr int cells_per_tile = 1 << (3 * n);
  constexpr int tiles_per_chunk = 1 << (3 * n);
  Index<n> size;
  Vec<n> origin;
  for (int i = 0; i < n; ++i) {
    size[i] = h.size[static_cast<std::size_t>(i)];
    origin[i] = h.origin[static_cast<std::size_t>(i)];
  }
  out.frame = Frame<n>::make(h.sigma, origin, size);
  out.surround = h.surround;
  const int width = h.kind == ImageKind::cdr ? Grid<n>::width_for(h.m) : 1;
  out.grid = Grid<n>(size, width, h.surround);
  Grid<n>& grid = out.grid;

  std::array<BitReader, 5> section;
  const std::array<std::uint64_t, 5> counts = {
      static_cast<std::uint64_t>(h.chunks), static_cast<std::uint64_t>(h.chunks) - h.tiled_chunks,
      h.uniform_tile_values + h.dense_tiles, h.uniform_tile_values, h.dense_cells};
  std::uint64_t at = 0;
  for (std::size_t k = 0; k < 5; ++k) {
    section[k] = BitReader(payload.data() + at, h.section_bytes[k], counts[k],
                           k == 0 || k == 2 ? 1 : h.bits);
    at += h.section_bytes[k];
  }
  BitReader& chunk_map = section[0];
  BitReader& chunk_values = section[1];
  BitReader& tile_map = section[2];
  BitReader& tile_values = section[3];
  BitReader& dense_cells = section[4];
  std::uint64_t tiled_seen = 0;

  const StoredValue value(source, h);

  const Index<n> chunk_counts = grid.chunk_counts();
  const Index<n> tile_counts = grid.tile_counts();
  std::array<std::int32_t, cells_per_tile> values;
  std::array<std::uint8_t, cells_per_tile> mask;
  Index<n> c{};
  do {
    const std::uint32_t tiled = chunk_map.get();
    if (tiled == 0) {
      if (chunk_values.left() == 0) {
        fail(source, "payload: more uniform chunks than the " + num(counts[1]) +
                         " that header.tiled_chunks leaves");
      }
      const std::int32_t v = value(chunk_values, [&] { return "chunk " + index_text<n>(c); });
      if (v != h.surround) grid.set_chunk(c, grid.chunk_builder(v));
      continue;
    }
    if (++tiled_seen > h.tiled_chunks) {
      fail(source, "payload: more tiled chunks than header.tiled_chunks = " + num(h.tiled_chunks));
    }
    auto builder = grid.chunk_builder(h.surround);
    bool any_dense = false, first = true;
    std::int32_t common = 0;
    bool all_same = true;
    Index<n> t;
    for (int l = 0; l < tiles_per_chunk; ++l) {
      if (!tile_of<n>(c, l, tile_counts, t)) continue;
      if (tile_map.left() == 0) {
        fail(source,
             "payload: the tiled chunks list more tiles than header.uniform_tile_values + "
             "header.dense_tiles = " +
                 num(counts[2]));
      }
      if (tile_map.get() == 0) {
        if (tile_values.left() == 0) {
          fail(source, "payload: more uniform tiles than header.uniform_tile_values = " +
                           num(h.uniform_tile_values));
        }
        const std::int32_t v = value(tile_values, [&] { return "tile " + index_text<n>(t); });
        builder.set_uniform(l, v);
        all_same = all_same && (first || v == common);
        common = first ? v : common;
        first = false;
        continue;
      }
      any_dense = true;
      const int inside = tile_mask<n>(t, size, mask);
      if (dense_cells.left() < static_cast<std::uint64_t>(inside)) {
        fail(source, "payload: the dense tiles hold more cells than header.dense_cells = " +
                         num(h.dense_cells));
      }
      read_dense_tile<n>(value, dense_cells, t, mask, values);
      builder.set_values(l, values, mask);
    }
    if (!any_dense && all_same) {
      fail(source, "payload: chunk " + index_text<n>(c) +
                       " is stored tile by tile but all its tiles hold " + std::to_string(common) +
                       " (it must be stored as one value)");
    }
    grid.set_chunk(c, std::move(builder));
  } while (next_index<n>(c, chunk_counts));

  if (tiled_seen != h.tiled_chunks) {
    fail(source, "payload: " + num(tiled_seen) + " tiled chunks, header.tiled_chunks says " +
                     num(h.tiled_chunks));
  }
  static constexpr std::array<const char*, 5> names = {
      "the chunk map", "the chunk values", "the tile map", "the tile values", "the dense cells"};
  static constexpr std::array<const char*, 5> fields = {
      "tiled_chunks", "tiled_chunks", "dense_tiles", "uniform_tile_values", "dense_cells"};
  for (std::size_t k = 0; k < 5; ++k) {
    if (section[k].left() != 0) {
      fail(source, std::string("payload: ") + num(section[k].left()) + " of the " + num(counts[k]) +
                       " values of " + names[k] + " that header." + fields[k] +
                       " announces were not used");
    }
    if (!section[k].padding_is_zero()) {
      fail(source,
           std::string("payload: the bits that pad ") + names[k] + " to a whole byte must be 0");
    }
  }
}

template <int n>
AnyImage decode_as(const Header& h, const std::vector<std::byte>& payload,
                   const std::string& source) {
  switch (h.kind) {
    case ImageKind::bir: {
      Bir<n> out;
      decode_grid<n>(h, payload, out, source);
      return out;
    }
    case ImageKind::tir: {
      Tir<n> out;
      decode_grid<n>(h, payload, out, source);
      return out;
    }
    default: {
      Cdr<n> out;
      out.quant = Quant::make(h.gamma, h.m, h.bits);
      decode_grid<n>(h, payload, out, source);
      return out;
    }
  }
}

AnyImage decode_payload(const Header& h, std::span<const std::byte> frame,
                        const std::string& source) {
  const std::vector<std::byte> payload = decompress_payload(h, frame, source);
  switch (h.n) {
    case 1:
      return decode_as<1>(h, payload, source);
    case 2:
      return decode_as<2>(h, payload, source);
    case 3:
      return decode_as<3>(h, payload, source);
    default:
      return decode_as<4>(h, payload, source);
  }
}

// ---- version 2: chunks and the index (docs/format.md, "Version 2") ---------------------------

/// One index entry as the file stores it (32 bytes; the fifth field, its checksum, is computed).
struct IndexEntry {
  std::uint64_t offset = 0;       // where the chunk's zstd frame starts
  std::uint32_t frame_bytes = 0;  // 0: a uniform chunk
  std::uint32_t word = 0;         // uniform: the stored value; tiled: the chunk's payload bytes
  std::uint64_t frame_xxh64 = 0;  // tiled: XXH64 of the chunk's zstd frame; uniform: 0
};

void store_entry(std::byte* p, std::uint64_t k, const IndexEntry& e) noexcept {
  store_le(p, e.offset, 8);
  store_le(p + 8, e.frame_bytes, 4);
  store_le(p + 12, e.word, 4);
  store_le(p + 16, e.frame_xxh64, 8);
  store_le(p + 24, XXH64(p, 24, k), 8);
}

std::string entry_name(std::uint64_t k) {
  return "index[" + num(k) + "]";
}

/// The largest payload one chunk of n dimensions can have: every tile listed, every cell dense.
std::uint64_t max_chunk_payload(int n, int bits) noexcept {
  const std::uint64_t tiles = std::uint64_t{1} << (3 * n), cells = std::uint64_t{1} << (6 * n);
  return packed_bytes(tiles, 1) + packed_bytes(tiles, bits) + packed_bytes(cells, bits);
}

/// Entry k on its own: its checksum (seeded with k, so that an entry copied to another place
/// fails), its fields, and that it lies inside the chunk data.
IndexEntry parse_entry(const std::byte* p, std::uint64_t k, const Header& h,
                       const std::string& source) {
  const std::uint64_t stored = load_le(p + 24, 8);
  const std::uint64_t computed = XXH64(p, 24, k);
  if (stored != computed) {
    fail(source, entry_name(k) + ": checksum mismatch (stored " + hex(stored) +
                     ", the entry hashes to " + hex(computed) + "): the index is corrupt");
  }
  IndexEntry e;
  e.offset = load_le(p, 8);
  e.frame_bytes = static_cast<std::uint32_t>(load_le(p + 8, 4));
  e.word = static_cast<std::uint32_t>(load_le(p + 12, 4));
  e.frame_xxh64 = load_le(p + 16, 8);
  const std::uint64_t start = h.data_start(), end = start + h.compressed_bytes;
  if (e.offset < start || e.offset > end || e.frame_bytes > end - e.offset) {
    fail(source, entry_name(k) + ": bytes " + num(e.offset) + " to " +
                     num(e.offset + e.frame_bytes) + " lie outside the chunk data (bytes " +
                     num(start) + " to " + num(end) + " of the file)");
  }
  if (e.frame_bytes == 0) {
    const ValueRange range = range_of(h.kind, h.m);
    const std::int64_t v = static_cast<std::int64_t>(e.word) + range.lo;
    if (!range.contains(v)) {
      fail(source, entry_name(k) + ": the uniform chunk holds the stored value " + num(e.word) +
                       ", which is " + std::to_string(v) + ", outside the " +
                       image_kind_name(h.kind) + " range " + range.text());
    }
    if (e.frame_xxh64 != 0)
      fail(source, entry_name(k) + ": frame_xxh64 must be 0 for a uniform chunk");
    return e;
  }
  const std::uint64_t most = max_chunk_payload(h.n, h.bits);
  if (e.word == 0 || e.word > most) {
    fail(source, entry_name(k) + ": payload_bytes must be from 1 to " + num(most) +
                     " for a tiled chunk, got " + num(e.word));
  }
  if ((e.word + kZstdMaxExpansion - 1) / kZstdMaxExpansion > e.frame_bytes) {
    fail(source, entry_name(k) + ": payload_bytes: " + num(e.word) +
                     " bytes cannot come from a zstd frame of " + num(e.frame_bytes) + " bytes");
  }
  return e;
}

/// Entry k follows entry k − 1 without a gap or an overlap (k = 0: starts the chunk data).
void check_follows(const IndexEntry* previous, const IndexEntry& e, std::uint64_t k,
                   const Header& h, const std::string& source) {
  const std::uint64_t expected =
      previous ? previous->offset + previous->frame_bytes : h.data_start();
  if (e.offset != expected) {
    fail(source,
         entry_name(k) + ": starts at byte " + num(e.offset) + ", but " +
             (previous ? entry_name(k - 1) + " ends at byte " : "the chunk data starts at byte ") +
             num(expected) + " (entries must follow each other without gaps or overlaps)");
  }
}
void check_last(const IndexEntry& e, std::uint64_t k, const Header& h, const std::string& source) {
  const std::uint64_t end = h.data_start() + h.compressed_bytes;
  if (e.offset + e.frame_bytes != end) {
    fail(source, entry_name(k) + ": the last chunk ends at byte " + num(e.offset + e.frame_bytes) +
                     ", the chunk data at byte " + num(end));
  }
}

/// Where the bytes come from: a file held in memory, or an open file read with pread (so that
/// chunks are read in parallel). Counts what it reads.
struct ByteSource {
  std::span<const std::byte> memory;
  int fd = -1;
  std::string path;
  std::atomic<std::uint64_t> read{0};

  void read_at(std::uint64_t offset, std::byte* into, std::size_t bytes) {
    read += bytes;
    if (fd < 0) {
      std::memcpy(into, memory.data() + offset, bytes);  // offsets checked against the size
      return;
    }
    io_detail::read_exact(fd, into, bytes, offset, path);
  }
};

/// Decompresses chunk k's frame and checks it against its entry. The result has 8 zero bytes
/// beyond the payload for the bit readers.
std::vector<std::byte> chunk_payload(ByteSource& src, const IndexEntry& e, std::uint64_t k,
                                     const std::string& where, const std::string& source) {
  std::vector<std::byte> frame(e.frame_bytes);  // inside the file: parse_entry checked it
  src.read_at(e.offset, frame.data(), frame.size());
  // The frame's own checksum first: every flipped bit is caught, even one zstd would ignore.
  const std::uint64_t computed = xxh64(frame.data(), frame.size());
  if (computed != e.frame_xxh64) {
    fail(source, where + ": checksum mismatch (" + entry_name(k) + ".frame_xxh64 is " +
                     hex(e.frame_xxh64) + ", the zstd frame hashes to " + hex(computed) +
                     "): the file is corrupt");
  }
  const unsigned long long declared = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR) fail(source, where + ": not a zstd frame");
  if (declared == ZSTD_CONTENTSIZE_UNKNOWN)
    fail(source, where + ": the zstd frame does not declare its content size");
  if (declared != e.word) {
    fail(source, where + ": the zstd frame declares " + num(declared) + " bytes, " + entry_name(k) +
                     ".payload_bytes says " + num(e.word));
  }
  const std::size_t frame_bytes = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
  if (ZSTD_isError(frame_bytes)) fail(source, where + ": zstd: " + ZSTD_getErrorName(frame_bytes));
  if (frame_bytes != frame.size()) {
    fail(source,
         where + ": " + num(frame.size() - frame_bytes) + " bytes after the end of the zstd frame");
  }
  thread_local std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> dctx(ZSTD_createDCtx(),
                                                                         &ZSTD_freeDCtx);
  if (!dctx) fail(source, where + ": zstd: out of memory");
  std::vector<std::byte> payload(static_cast<std::size_t>(e.word) + 8);  // ≤ max_chunk_payload
  const std::size_t got =
      ZSTD_decompressDCtx(dctx.get(), payload.data(), e.word, frame.data(), frame.size());
  if (ZSTD_isError(got)) fail(source, where + ": zstd: " + ZSTD_getErrorName(got));
  if (got != e.word) {
    fail(source, where + ": the zstd frame holds " + num(got) + " bytes, " + entry_name(k) +
                     ".payload_bytes says " + num(e.word));
  }
  return payload;
}

/// What a tiled chunk held (for the totals the header announces).
struct ChunkCounts {
  std::uint64_t uniform_tiles = 0, dense_tiles = 0, dense_cells = 0, payload_bytes = 0;
};

/// Decodes the payload of tiled chunk c (tile map, tile values, dense cells; docs/format.md) into
/// a chunk of `grid`, insisting on the canonical encoding.
template <int n>
typename Grid<n>::ChunkBuilder decode_chunk(const Header& h, const Grid<n>& grid, const Index<n>& c,
                                            std::span<const std::byte> payload,
                                            std::uint64_t payload_bytes, ChunkCounts& counts,
                                            const std::string& where, const std::string& source) {
  constexpr int cells_per_tile = 1 << (3 * n);
  constexpr int tiles_per_chunk = 1 << (3 * n);
  const Index<n> tile_counts = grid.tile_counts();
  const Index<n>& size = grid.size();
  std::array<std::uint8_t, cells_per_tile> mask;
  // The tile map first: it says how long the other two sections are.
  std::uint64_t listed = 0;
  Index<n> t;
  for (int l = 0; l < tiles_per_chunk; ++l) listed += tile_of<n>(c, l, tile_counts, t) ? 1 : 0;
  const std::uint64_t map_bytes = packed_bytes(listed, 1);
  if (payload_bytes < map_bytes) {
    fail(source, where + ": payload: " + num(payload_bytes) +
                     " bytes cannot hold the tile map of " + num(listed) + " tiles");
  }
  BitReader map(payload.data(), map_bytes, listed, 1);
  std::uint64_t uniform = 0, dense_cells = 0;
  for (int l = 0; l < tiles_per_chunk; ++l) {
    if (!tile_of<n>(c, l, tile_counts, t)) continue;
    if (map.get() == 0) {
      ++uniform;
    } else {
      ++counts.dense_tiles;
      dense_cells += static_cast<std::uint64_t>(tile_mask<n>(t, size, mask));
    }
  }
  const std::uint64_t value_bytes = packed_bytes(uniform, h.bits);
  const std::uint64_t cell_bytes = packed_bytes(dense_cells, h.bits);
  if (map_bytes + value_bytes + cell_bytes != payload_bytes) {
    fail(source, where + ": payload: its tile map implies " +
                     num(map_bytes + value_bytes + cell_bytes) + " bytes, the chunk has " +
                     num(payload_bytes));
  }
  if (!map.padding_is_zero())
    fail(source, where + ": payload: the bits that pad the tile map to a whole byte must be 0");
  counts.uniform_tiles += uniform;
  counts.dense_cells += dense_cells;
  counts.payload_bytes += payload_bytes;
  map = BitReader(payload.data(), map_bytes, listed, 1);
  BitReader tile_values(payload.data() + map_bytes, value_bytes, uniform, h.bits);
  BitReader cells(payload.data() + map_bytes + value_bytes, cell_bytes, dense_cells, h.bits);

  const StoredValue value(source, h);
  auto builder = grid.chunk_builder(h.surround);
  std::array<std::int32_t, cells_per_tile> values;
  bool any_dense = false, first = true, all_same = true;
  std::int32_t common = 0;
  for (int l = 0; l < tiles_per_chunk; ++l) {
    if (!tile_of<n>(c, l, tile_counts, t)) continue;
    if (map.get() == 0) {
      const std::int32_t v = value(tile_values, [&] { return "tile " + index_text<n>(t); });
      builder.set_uniform(l, v);
      all_same = all_same && (first || v == common);
      common = first ? v : common;
      first = false;
      continue;
    }
    any_dense = true;
    tile_mask<n>(t, size, mask);
    read_dense_tile<n>(value, cells, t, mask, values);
    builder.set_values(l, values, mask);
  }
  if (!any_dense && all_same) {
    fail(source, "payload: chunk " + index_text<n>(c) +
                     " is stored tile by tile but all its tiles hold " + std::to_string(common) +
                     " (it must be stored as one value)");
  }
  if (!tile_values.padding_is_zero() || !cells.padding_is_zero()) {
    fail(source, where + ": payload: the bits that pad the " +
                     (tile_values.padding_is_zero() ? "dense cells" : "tile values") +
                     " to a whole byte must be 0");
  }
  return builder;
}

/// Runs body(j) for j in [0, count) in parallel; a cedar::Error thrown by a body is rethrown
/// after the loop, the one of the smallest j, so that the message does not depend on threads.
template <class Body>
void parallel_first_error(std::int64_t count, const Exec& exec, Body&& body) {
  std::mutex lock;
  std::int64_t failed_at = count;
  std::string message;
  detail::parallel_chunks(count, exec, [&](std::int64_t j) {
    {
      const std::lock_guard<std::mutex> guard(lock);
      if (failed_at < j) return;  // an earlier piece failed: its message wins anyway
    }
    try {
      body(j);
    } catch (const Error& e) {
      const std::lock_guard<std::mutex> guard(lock);
      if (j < failed_at) {
        failed_at = j;
        message = e.what();
      }
    } catch (const std::exception& e) {
      const std::lock_guard<std::mutex> guard(lock);
      if (j < failed_at) {
        failed_at = j;
        message = std::string("internal error: ") + e.what();
      }
    }
  });
  if (failed_at < count) throw Error(message);
}

template <int n>
Frame<n> frame_of(const Header& h) {
  Index<n> size;
  Vec<n> origin;
  for (int i = 0; i < n; ++i) {
    size[i] = h.size[static_cast<std::size_t>(i)];
    origin[i] = h.origin[static_cast<std::size_t>(i)];
  }
  return Frame<n>::make(h.sigma, origin, size);
}

template <int n>
void init_image(const Header& h, ImageBase<n>& out) {
  out.frame = frame_of<n>(h);
  out.surround = h.surround;
  const int width = h.kind == ImageKind::cdr ? Grid<n>::width_for(h.m) : 1;
  out.grid = Grid<n>(out.frame.size, width, h.surround);
}

/// Decodes the chunks `wanted` (chunk indices, ascending) whose entries are `entries[j]` into
/// `out`'s grid, in parallel. Returns what the tiled ones held.
template <int n>
ChunkCounts decode_chunks_v2(const Header& h, ByteSource& src,
                             const std::vector<std::int64_t>& wanted,
                             const std::vector<IndexEntry>& entries, ImageBase<n>& out,
                             const Exec& exec, const std::string& source) {
  const Index<n> counts = out.grid.chunk_counts();
  std::vector<ChunkCounts> per(wanted.size());
  parallel_first_error(static_cast<std::int64_t>(wanted.size()), exec, [&](std::int64_t j) {
    const std::size_t at = static_cast<std::size_t>(j);
    const std::uint64_t k = static_cast<std::uint64_t>(wanted[at]);
    const IndexEntry& e = entries[at];
    const Index<n> c = detail::unlinear<n>(wanted[at], counts);
    if (e.frame_bytes == 0) {
      const std::int32_t v =
          static_cast<std::int32_t>(static_cast<std::int64_t>(e.word) + range_of(h.kind, h.m).lo);
      if (v != h.surround) out.grid.set_chunk(c, out.grid.chunk_builder(v));
      return;
    }
    const std::string where = "chunk " + index_text<n>(c);
    const std::vector<std::byte> payload = chunk_payload(src, e, k, where, source);
    out.grid.set_chunk(c, decode_chunk<n>(h, out.grid, c, payload, e.word, per[at], where, source));
  });
  ChunkCounts total;
  for (const ChunkCounts& x : per) {
    total.uniform_tiles += x.uniform_tiles;
    total.dense_tiles += x.dense_tiles;
    total.dense_cells += x.dense_cells;
    total.payload_bytes += x.payload_bytes;
  }
  return total;
}

/// The whole index, checked: its checksum, every entry, and that they follow each other.
std::vector<IndexEntry> read_index(const Header& h, ByteSource& src, const std::string& source) {
  const std::uint64_t chunks = static_cast<std::uint64_t>(h.chunks);
  // Checked against the file's real size (check_sizes): the file holds these bytes.
  std::vector<std::byte> raw(static_cast<std::size_t>(h.index_bytes()));
  src.read_at(kNativeHeaderBytes, raw.data(), raw.size());
  const std::uint64_t computed = xxh64(raw.data(), raw.size());
  std::vector<IndexEntry> entries(static_cast<std::size_t>(chunks));
  for (std::uint64_t k = 0; k < chunks; ++k) {
    entries[k] = parse_entry(raw.data() + k * kEntryBytes, k, h, source);
    check_follows(k ? &entries[k - 1] : nullptr, entries[k], k, h, source);
  }
  check_last(entries.back(), chunks - 1, h, source);
  if (computed != h.index_xxh64) {
    fail(source, "index: checksum mismatch (header.index_xxh64 is " + hex(h.index_xxh64) +
                     ", the index hashes to " + hex(computed) + "): the file is corrupt");
  }
  return entries;
}

/// The totals of the header against what the chunks held (a whole read only).
void check_totals(const Header& h, const std::vector<IndexEntry>& entries, const ChunkCounts& total,
                  const std::string& source) {
  std::uint64_t tiled = 0;
  for (const IndexEntry& e : entries) tiled += e.frame_bytes ? 1 : 0;
  const auto check = [&](const char* field, std::uint64_t got, std::uint64_t says) {
    if (got != says) {
      fail(source, std::string("header.") + field + ": the chunks hold " + num(got) +
                       ", the header says " + num(says));
    }
  };
  check("tiled_chunks", tiled, h.tiled_chunks);
  check("uniform_tile_values", total.uniform_tiles, h.uniform_tile_values);
  check("dense_tiles", total.dense_tiles, h.dense_tiles);
  check("dense_cells", total.dense_cells, h.dense_cells);
  check("payload_bytes", total.payload_bytes, h.payload_bytes);
}

template <int n>
AnyImage decode_whole_v2(const Header& h, ByteSource& src, const Exec& exec,
                         const std::string& source) {
  const std::vector<IndexEntry> entries = read_index(h, src, source);
  std::vector<std::int64_t> wanted(entries.size());
  for (std::size_t k = 0; k < wanted.size(); ++k) wanted[k] = static_cast<std::int64_t>(k);
  const auto run = [&](auto& out) {
    init_image<n>(h, out);
    const ChunkCounts total = detail::in_arena(
        exec, [&] { return decode_chunks_v2<n>(h, src, wanted, entries, out, exec, source); });
    check_totals(h, entries, total, source);
  };
  switch (h.kind) {
    case ImageKind::bir: {
      Bir<n> out;
      run(out);
      return out;
    }
    case ImageKind::tir: {
      Tir<n> out;
      run(out);
      return out;
    }
    default: {
      Cdr<n> out;
      out.quant = Quant::make(h.gamma, h.m, h.bits);
      run(out);
      return out;
    }
  }
}

AnyImage decode_whole_v2_any(const Header& h, ByteSource& src, const Exec& exec,
                             const std::string& source) {
  switch (h.n) {
    case 1:
      return decode_whole_v2<1>(h, src, exec, source);
    case 2:
      return decode_whole_v2<2>(h, src, exec, source);
    case 3:
      return decode_whole_v2<3>(h, src, exec, source);
    default:
      return decode_whole_v2<4>(h, src, exec, source);
  }
}

// ---- regions ------------------------------------------------------------------------------
/// The image of exactly `lo ≤ p < hi` cut out of `full` (cells beyond its domain: the surround).
template <int n, class Image>
Image crop_to(const Image& full, const Index<n>& lo, const Index<n>& hi, const Exec& exec) {
  Image out;
  if constexpr (Image::kind == ImageKind::cdr) out.quant = full.quant;
  Vec<n> origin;
  Index<n> size;
  for (int i = 0; i < n; ++i) {
    origin[i] = full.frame.origin[i] + full.frame.sigma * static_cast<double>(lo[i]);
    size[i] = hi[i] - lo[i];
  }
  out.frame = Frame<n>::make(full.frame.sigma, origin, size);
  out.surround = full.surround;
  out.grid = Grid<n>(size, full.grid.value_bytes(), full.surround);
  constexpr int cells_per_tile = 1 << (3 * n);
  constexpr int tiles_per_chunk = 1 << (3 * n);
  const Index<n> counts = out.grid.chunk_counts();
  const Index<n>& full_size = full.grid.size();
  detail::in_arena(exec, [&] {
    detail::parallel_chunks(out.grid.chunk_count(), exec, [&](std::int64_t k) {
      const Index<n> c = detail::unlinear<n>(k, counts);
      auto builder = out.grid.chunk_builder(full.surround);
      std::array<std::int32_t, cells_per_tile> values;
      std::array<std::uint8_t, cells_per_tile> mask;
      const Index<n> tile_counts = out.grid.tile_counts();
      Index<n> t;
      for (int l = 0; l < tiles_per_chunk; ++l) {
        if (!tile_of<n>(c, l, tile_counts, t)) continue;
        out.grid.in_grid_mask(c, l, mask);
        bool any = false;
        for (int cell = 0; cell < cells_per_tile; ++cell) {
          values[static_cast<std::size_t>(cell)] = 0;
          if (!mask[static_cast<std::size_t>(cell)]) continue;
          any = true;
          Index<n> p;
          bool inside = true;
          for (int i = 0; i < n; ++i) {
            p[i] = lo[i] + c[i] * kChunkSide + ((l >> (3 * i)) & 7) * kTileSide +
                   ((cell >> (3 * i)) & 7);
            inside = inside && p[i] >= 0 && p[i] < full_size[i];
          }
          values[static_cast<std::size_t>(cell)] = inside ? full.grid.get(p) : full.surround;
        }
        if (any) builder.set_values(l, values, mask);
      }
      out.grid.set_chunk(c, std::move(builder));
    });
  });
  return out;
}

template <int n>
void region_bounds(const CellBox& box, Index<n>& lo, Index<n>& hi, const std::string& source) {
  if (box.lo.size() != static_cast<std::size_t>(n) ||
      box.hi.size() != static_cast<std::size_t>(n)) {
    fail(source, "region: the box has " + std::to_string(box.lo.size()) + " and " +
                     std::to_string(box.hi.size()) + " coordinates, the image " +
                     std::to_string(n) + " dimensions");
  }
  for (int i = 0; i < n; ++i) {
    lo[i] = box.lo[static_cast<std::size_t>(i)];
    hi[i] = box.hi[static_cast<std::size_t>(i)];
    if (!(lo[i] < hi[i])) {
      fail(source, "region: empty on axis " + std::to_string(i) + " (" + std::to_string(lo[i]) +
                       " to " + std::to_string(hi[i]) + "; lo < hi is needed)");
    }
    // Frame::make checks the box's size; keep the coordinates where doubles are exact.
    if (lo[i] < -kMaxCellsPerAxis || hi[i] > 2 * kMaxCellsPerAxis) {
      fail(source, "region: axis " + std::to_string(i) + " reaches beyond +-" +
                       std::to_string(kMaxCellsPerAxis) + " cells");
    }
  }
}

template <int n>
RegionRead read_region_v2(const Header& h, ByteSource& src, const Index<n>& lo, const Index<n>& hi,
                          const Exec& exec, bool crop, const std::string& source) {
  const Frame<n> frame = frame_of<n>(h);
  Index<n> counts, first, last;  // the chunks the box touches: first ≤ c < last
  bool touches = true;
  for (int i = 0; i < n; ++i) {
    counts[i] = (frame.size[i] + kChunkSide - 1) / kChunkSide;
    const std::int64_t a = std::max<std::int64_t>(lo[i], 0);
    const std::int64_t b = std::min<std::int64_t>(hi[i], frame.size[i]);
    touches = touches && a < b;
    first[i] = a / kChunkSide;
    last[i] = touches ? (b - 1) / kChunkSide + 1 : first[i];
  }
  std::vector<std::int64_t> wanted;
  std::vector<IndexEntry> entries;
  if (touches) {
    // Runs of consecutive chunks along axis 0; each run's entries are read in one piece, with
    // the entry before it, so that every entry read is checked to follow its predecessor.
    const std::int64_t run = last[0] - first[0];
    Index<n> outer_extent, o{};
    for (int i = 0; i < n; ++i) outer_extent[i] = i == 0 ? 1 : last[i] - first[i];
    std::vector<std::byte> raw;
    std::uint64_t previous_end = 0;
    do {
      Index<n> c = first;
      for (int i = 1; i < n; ++i) c[i] += o[i];
      std::int64_t k0 = 0;
      for (int i = n - 1; i >= 0; --i) k0 = k0 * counts[i] + c[i];
      const std::int64_t from = k0 > 0 ? k0 - 1 : 0;
      const std::size_t count = static_cast<std::size_t>(k0 + run - from);
      raw.resize(count * kEntryBytes);
      src.read_at(kNativeHeaderBytes + static_cast<std::uint64_t>(from) * kEntryBytes, raw.data(),
                  raw.size());
      IndexEntry before;
      for (std::size_t j = 0; j < count; ++j) {
        const std::uint64_t k = static_cast<std::uint64_t>(from) + j;
        const IndexEntry e = parse_entry(raw.data() + j * kEntryBytes, k, h, source);
        if (static_cast<std::int64_t>(k) < k0) {
          before = e;
          continue;
        }
        check_follows(k > 0 ? &before : nullptr, e, k, h, source);
        if (k + 1 == static_cast<std::uint64_t>(h.chunks)) check_last(e, k, h, source);
        if (e.offset < previous_end) {
          fail(source, entry_name(k) + ": starts at byte " + num(e.offset) +
                           ", inside the chunks before it (which reach byte " + num(previous_end) +
                           ")");
        }
        previous_end = e.offset + e.frame_bytes;
        before = e;
        wanted.push_back(static_cast<std::int64_t>(k));
        entries.push_back(e);
      }
    } while (next_index<n>(o, outer_extent));
  }
  const auto run = [&](auto& full) -> RegionRead {
    init_image<n>(h, full);
    detail::in_arena(
        exec, [&] { (void)decode_chunks_v2<n>(h, src, wanted, entries, full, exec, source); });
    RegionRead r;
    if (crop) {
      r.image = crop_to<n>(full, lo, hi, exec);
    } else {
      r.image = std::move(full);
    }
    r.chunks_read = static_cast<std::int64_t>(wanted.size());
    return r;
  };
  switch (h.kind) {
    case ImageKind::bir: {
      Bir<n> full;
      return run(full);
    }
    case ImageKind::tir: {
      Tir<n> full;
      return run(full);
    }
    default: {
      Cdr<n> full;
      full.quant = Quant::make(h.gamma, h.m, h.bits);
      return run(full);
    }
  }
}

template <int n>
RegionRead read_region_n(const Header& h, ByteSource& src, const CellBox& box, const Exec& exec,
                         bool crop, const std::string& source) {
  Index<n> lo, hi;
  region_bounds<n>(box, lo, hi, source);
  {  // the box's own frame must be a valid frame (size limits)
    Vec<n> origin;
    Index<n> size;
    for (int i = 0; i < n; ++i) {
      origin[i] = h.origin[static_cast<std::size_t>(i)] + h.sigma * static_cast<double>(lo[i]);
      size[i] = hi[i] - lo[i];
    }
    try {
      (void)Frame<n>::make(h.sigma, origin, size);
    } catch (const Error& e) {
      fail(source, std::string("region: ") + e.what());
    }
  }
  if (h.version == 2) return read_region_v2<n>(h, src, lo, hi, exec, crop, source);
  return {};  // version 1: the caller decodes the whole file
}

// ---- encoding -------------------------------------------------------------------------------
std::vector<std::byte> compress(std::span<const std::byte> payload, const std::string& name) {
  std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> cctx(ZSTD_createCCtx(), &ZSTD_freeCCtx);
  if (!cctx) fail(name, "cannot encode: zstd: out of memory");
  const auto set = [&](ZSTD_cParameter p, int v) {
    const std::size_t r = ZSTD_CCtx_setParameter(cctx.get(), p, v);
    if (ZSTD_isError(r)) fail(name, std::string("cannot encode: zstd: ") + ZSTD_getErrorName(r));
  };
  set(ZSTD_c_compressionLevel, kZstdLevel);
  set(ZSTD_c_nbWorkers, 0);        // one thread: the output does not depend on the machine
  set(ZSTD_c_checksumFlag, 0);     // the header's XXH64 covers the payload
  set(ZSTD_c_contentSizeFlag, 1);  // the reader checks the declared size against the header
  set(ZSTD_c_dictIDFlag, 0);
  std::vector<std::byte> out(ZSTD_compressBound(payload.size()));
  const std::size_t r =
      ZSTD_compress2(cctx.get(), out.data(), out.size(), payload.data(), payload.size());
  if (ZSTD_isError(r)) fail(name, std::string("cannot encode: zstd: ") + ZSTD_getErrorName(r));
  out.resize(r);
  return out;
}

struct Encoding {
  ImageKind kind;
  int bits;
  std::int32_t m;
  double gamma;
};

/// What the encoders store for a value: u − lo of the kind's range, refusing a value outside it;
/// `what()` names the chunk, tile or cell for the message. Versions 1 and 2 alike.
struct StoringValue {
  const std::string& name;
  const Encoding& e;
  ValueRange range;
  StoringValue(const std::string& file, const Encoding& encoding)
      : name(file), e(encoding), range(range_of(encoding.kind, encoding.m)) {}
  template <class What>
  std::uint32_t operator()(std::int32_t v, const What& what) const {
    if (!range.contains(v)) {
      fail(name, "image: " + what() + " holds " + std::to_string(v) + ", outside the " +
                     image_kind_name(e.kind) + " range " + range.text());
    }
    return static_cast<std::uint32_t>(static_cast<std::int64_t>(v) - range.lo);
  }
};

/// A tile of a chunk as the encoders store it, in canonical form: uniform (`value`; also a tile
/// stored dense in memory whose in-grid cells are equal) or dense (`count` in-grid cells from
/// `first` in the chunk's cell list).
struct StoredTile {
  bool dense;
  std::int32_t value;
  std::size_t first, count;
};

/// The in-grid tiles of chunk c in tile order, and the in-grid cells of its dense tiles.
template <int n>
void collect_tiles(const Grid<n>& grid, const Index<n>& size, const Index<n>& c,
                   const StoringValue& stored, std::vector<StoredTile>& tiles,
                   std::vector<std::int32_t>& cells) {
  constexpr int cells_per_tile = 1 << (3 * n);
  constexpr int tiles_per_chunk = 1 << (3 * n);
  std::array<std::int32_t, cells_per_tile> values;
  std::array<std::uint8_t, cells_per_tile> mask;
  const Index<n> tile_counts = grid.tile_counts();
  tiles.clear();
  cells.clear();
  Index<n> t;
  for (int l = 0; l < tiles_per_chunk; ++l) {
    if (!tile_of<n>(c, l, tile_counts, t)) continue;
    if (grid.tile_uniform(t)) {
      tiles.push_back({false, grid.tile_value(t), 0, 0});
      continue;
    }
    grid.read_tile(t, values);
    tile_mask<n>(t, size, mask);
    const std::size_t first = cells.size();
    for (int k = 0; k < cells_per_tile; ++k) {
      if (!mask[static_cast<std::size_t>(k)]) continue;
      const std::int32_t x = values[static_cast<std::size_t>(k)];
      (void)stored(x, [&] {
        Index<n> p;
        for (int i = 0; i < n; ++i) p[i] = t[i] * kTileSide + ((k >> (3 * i)) & 7);
        return "cell " + index_text<n>(p);
      });
      cells.push_back(x);
    }
    const bool same = std::all_of(cells.begin() + static_cast<std::ptrdiff_t>(first), cells.end(),
                                  [&](std::int32_t x) { return x == cells[first]; });
    if (same) {  // canonical: a tile whose in-grid cells are equal is stored as one value
      tiles.push_back({false, cells[first], 0, 0});
      cells.resize(first);
    } else {
      tiles.push_back({true, 0, first, cells.size() - first});
    }
  }
}

template <int n>
std::vector<std::byte> encode_image(const ImageBase<n>& image, const Encoding& e,
                                    const std::string& name) {
  constexpr int tiles_per_chunk = 1 << (3 * n);
  const Frame<n>& frame = image.frame;
  const Grid<n>& grid = image.grid;
  try {
    (void)Frame<n>::make(frame.sigma, frame.origin, frame.size);
  } catch (const Error& err) {
    fail(name, std::string("image.") + err.what());
  }
  if (grid.size() != frame.size) {
    fail(name, "image.grid: its size " + index_text<n>(grid.size()) + " differs from the frame's " +
                   index_text<n>(frame.size));
  }
  if (!surround_valid(e.kind, e.m, image.surround)) {
    fail(name, "image.surround: must be " + surround_rule(e.kind, e.m) + ", got " +
                   std::to_string(image.surround));
  }
  const StoringValue stored(name, e);

  BitWriter chunk_map, chunk_values, tile_map, tile_values, dense_cells;
  std::uint64_t tiled_chunks = 0, uniform_tile_values = 0, dense_tiles = 0, dense_cell_count = 0;
  using Entry = StoredTile;
  std::vector<Entry> entries;
  std::vector<std::int32_t> cells;
  const Index<n> chunk_counts = grid.chunk_counts();
  const Index<n> tile_counts = grid.tile_counts();
  Index<n> c{};
  do {
    std::int32_t v;
    bool uniform = grid.chunk_uniform(c, v);
    if (!uniform) {
      collect_tiles<n>(grid, frame.size, c, stored, entries, cells);
      uniform = std::all_of(entries.begin(), entries.end(), [&](const Entry& x) {
        return !x.dense && x.value == entries.front().value;
      });
      v = entries.front().value;
    }
    if (uniform) {
      chunk_map.put(0, 1);
      chunk_values.put(stored(v, [&] { return "chunk " + index_text<n>(c); }), e.bits);
      continue;
    }
    chunk_map.put(1, 1);
    ++tiled_chunks;
    std::size_t entry = 0;
    Index<n> t;
    for (int l = 0; l < tiles_per_chunk; ++l) {
      if (!tile_of<n>(c, l, tile_counts, t)) continue;
      const Entry& x = entries[entry++];
      tile_map.put(x.dense ? 1 : 0, 1);
      if (!x.dense) {
        tile_values.put(stored(x.value, [&] { return "tile " + index_text<n>(t); }), e.bits);
        ++uniform_tile_values;
        continue;
      }
      ++dense_tiles;
      dense_cell_count += x.count;
      for (std::size_t k = 0; k < x.count; ++k) {  // in range: checked when they were collected
        dense_cells.put(static_cast<std::uint32_t>(static_cast<std::int64_t>(cells[x.first + k]) -
                                                   stored.range.lo),
                        e.bits);
      }
    }
  } while (next_index<n>(c, chunk_counts));

  std::vector<std::byte> payload;
  for (BitWriter* w : {&chunk_map, &chunk_values, &tile_map, &tile_values, &dense_cells}) {
    const std::vector<std::byte>& bytes = w->finish();
    payload.insert(payload.end(), bytes.begin(), bytes.end());
  }
  const std::vector<std::byte> frame_bytes = compress(payload, name);

  std::vector<std::byte> out(kNativeHeaderBytes + frame_bytes.size());
  std::byte* b = out.data();
  for (std::size_t k = 0; k < kMagic.size(); ++k) b[k] = static_cast<std::byte>(kMagic[k]);
  store_le(b + kOffVersion, 1, 2);
  store_le(b + kOffKind, static_cast<std::uint64_t>(e.kind), 1);
  store_le(b + kOffDimension, n, 1);
  store_le(b + kOffBits, static_cast<std::uint64_t>(e.bits), 1);
  store_le(b + kOffReserved, 0, 1);
  store_f64(b + kOffSigma, frame.sigma);
  for (int i = 0; i < n; ++i) {
    store_f64(b + kOffOrigin + 8 * static_cast<std::size_t>(i), frame.origin[i]);
    store_le(b + kOffSize + 8 * static_cast<std::size_t>(i),
             static_cast<std::uint64_t>(frame.size[i]), 8);
  }
  store_le(b + kOffSurround, static_cast<std::uint32_t>(image.surround), 4);
  store_le(b + kOffM, static_cast<std::uint32_t>(e.m), 4);
  store_f64(b + kOffGamma, e.gamma);
  store_le(b + kOffTiledChunks, tiled_chunks, 8);
  store_le(b + kOffUniformTileValues, uniform_tile_values, 8);
  store_le(b + kOffDenseTiles, dense_tiles, 8);
  store_le(b + kOffDenseCells, dense_cell_count, 8);
  store_le(b + kOffPayloadBytes, payload.size(), 8);
  store_le(b + kOffCompressedBytes, frame_bytes.size(), 8);
  store_le(b + kOffPayloadHash, xxh64(payload.data(), payload.size()), 8);
  store_le(b + kOffHeaderHash, xxh64(b, kOffHeaderHash), 8);
  std::copy(frame_bytes.begin(), frame_bytes.end(),
            out.begin() + static_cast<std::ptrdiff_t>(kNativeHeaderBytes));
  return out;
}

// ---- version 2: encoding ----------------------------------------------------------------------
/// One chunk as version 2 stores it (io/native_chunks.hpp).
using native_detail::EncodedChunk;

std::vector<std::byte> compress_chunk(std::span<const std::byte> payload, const std::string& name) {
  thread_local std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> cctx(ZSTD_createCCtx(),
                                                                         &ZSTD_freeCCtx);
  if (!cctx) fail(name, "cannot encode: zstd: out of memory");
  ZSTD_CCtx_reset(cctx.get(), ZSTD_reset_session_and_parameters);
  const auto set = [&](ZSTD_cParameter p, int v) {
    const std::size_t r = ZSTD_CCtx_setParameter(cctx.get(), p, v);
    if (ZSTD_isError(r)) fail(name, std::string("cannot encode: zstd: ") + ZSTD_getErrorName(r));
  };
  set(ZSTD_c_compressionLevel, kZstdLevel);
  set(ZSTD_c_nbWorkers, 0);
  set(ZSTD_c_checksumFlag, 0);
  set(ZSTD_c_contentSizeFlag, 1);
  set(ZSTD_c_dictIDFlag, 0);
  std::vector<std::byte> out(ZSTD_compressBound(payload.size()));
  const std::size_t r =
      ZSTD_compress2(cctx.get(), out.data(), out.size(), payload.data(), payload.size());
  if (ZSTD_isError(r)) fail(name, std::string("cannot encode: zstd: ") + ZSTD_getErrorName(r));
  out.resize(r);
  out.shrink_to_fit();
  return out;
}

template <int n>
void validate_image(const ImageBase<n>& image, const Encoding& e, const std::string& name) {
  const Frame<n>& frame = image.frame;
  try {
    (void)Frame<n>::make(frame.sigma, frame.origin, frame.size);
  } catch (const Error& err) {
    fail(name, std::string("image.") + err.what());
  }
  if (image.grid.size() != frame.size) {
    fail(name, "image.grid: its size " + index_text<n>(image.grid.size()) +
                   " differs from the frame's " + index_text<n>(frame.size));
  }
  if (!surround_valid(e.kind, e.m, image.surround)) {
    fail(name, "image.surround: must be " + surround_rule(e.kind, e.m) + ", got " +
                   std::to_string(image.surround));
  }
}

/// Encodes chunk c of `image` (validated by validate_image) for version 2. Values out of range
/// are refused with the messages of version 1.
template <int n>
EncodedChunk encode_chunk(const ImageBase<n>& image, const Encoding& e, const Index<n>& c,
                          const std::string& name) {
  constexpr int tiles_per_chunk = 1 << (3 * n);
  const Grid<n>& grid = image.grid;
  const StoringValue stored(name, e);
  EncodedChunk out;
  std::int32_t v;
  if (grid.chunk_uniform(c, v)) {
    out.stored = stored(v, [&] { return "chunk " + index_text<n>(c); });
    return out;
  }
  using Tile = StoredTile;
  std::vector<Tile> tiles;
  std::vector<std::int32_t> cells;
  const Index<n> tile_counts = grid.tile_counts();
  collect_tiles<n>(grid, image.frame.size, c, stored, tiles, cells);
  const bool uniform = std::all_of(tiles.begin(), tiles.end(), [&](const Tile& x) {
    return !x.dense && x.value == tiles.front().value;
  });
  if (uniform) {
    out.stored = stored(tiles.front().value, [&] { return "chunk " + index_text<n>(c); });
    return out;
  }
  BitWriter tile_map, tile_values, dense_cells;
  std::size_t at = 0;
  Index<n> t;
  for (int l = 0; l < tiles_per_chunk; ++l) {
    if (!tile_of<n>(c, l, tile_counts, t)) continue;
    const Tile& x = tiles[at++];
    tile_map.put(x.dense ? 1 : 0, 1);
    if (!x.dense) {
      tile_values.put(stored(x.value, [&] { return "tile " + index_text<n>(t); }), e.bits);
      ++out.uniform_tiles;
      continue;
    }
    ++out.dense_tiles;
    out.dense_cells += x.count;
    for (std::size_t k = 0; k < x.count; ++k) {
      dense_cells.put(static_cast<std::uint32_t>(static_cast<std::int64_t>(cells[x.first + k]) -
                                                 stored.range.lo),
                      e.bits);
    }
  }
  std::vector<std::byte> payload;
  for (BitWriter* w : {&tile_map, &tile_values, &dense_cells}) {
    const std::vector<std::byte>& bytes = w->finish();
    payload.insert(payload.end(), bytes.begin(), bytes.end());
  }
  out.uniform = false;
  out.payload_bytes = static_cast<std::uint32_t>(payload.size());
  out.frame = compress_chunk(payload, name);
  out.frame_xxh64 = xxh64(out.frame.data(), out.frame.size());
  return out;
}

/// Bytes 0..103 of the header, the same in both versions.
template <int n>
void store_common_header(std::byte* b, int version, const ImageBase<n>& image, const Encoding& e) {
  for (std::size_t k = 0; k < kMagic.size(); ++k) b[k] = static_cast<std::byte>(kMagic[k]);
  store_le(b + kOffVersion, static_cast<std::uint64_t>(version), 2);
  store_le(b + kOffKind, static_cast<std::uint64_t>(e.kind), 1);
  store_le(b + kOffDimension, n, 1);
  store_le(b + kOffBits, static_cast<std::uint64_t>(e.bits), 1);
  store_le(b + kOffReserved, 0, 1);
  store_f64(b + kOffSigma, image.frame.sigma);
  for (int i = 0; i < n; ++i) {
    store_f64(b + kOffOrigin + 8 * static_cast<std::size_t>(i), image.frame.origin[i]);
    store_le(b + kOffSize + 8 * static_cast<std::size_t>(i),
             static_cast<std::uint64_t>(image.frame.size[i]), 8);
  }
  store_le(b + kOffSurround, static_cast<std::uint32_t>(image.surround), 4);
  store_le(b + kOffM, static_cast<std::uint32_t>(e.m), 4);
  store_f64(b + kOffGamma, e.gamma);
}

/// Builds the version-2 index and header from the chunks as they come, in chunk order; the
/// frames themselves go wherever the caller puts them (after the index).
template <int n>
class V2Assembler {
 public:
  V2Assembler(const ImageBase<n>& model, const Encoding& e)
      : model_frame_(model.frame), surround_(model.surround), e_(e) {
    chunks_ = 1;
    for (int i = 0; i < n; ++i) chunks_ *= (model.frame.size[i] + kChunkSide - 1) / kChunkSide;
    index_.resize(static_cast<std::size_t>(chunks_) * kEntryBytes);
    next_offset_ = kNativeHeaderBytes + index_.size();
  }
  std::int64_t chunks() const noexcept { return chunks_; }
  std::int64_t added() const noexcept { return added_; }
  std::uint64_t data_bytes() const noexcept { return data_bytes_; }
  std::uint64_t data_start() const noexcept { return kNativeHeaderBytes + index_.size(); }
  void add(const EncodedChunk& c) {
    IndexEntry e;
    e.offset = next_offset_;
    if (c.uniform) {
      e.word = c.stored;
    } else {
      e.frame_bytes = static_cast<std::uint32_t>(c.frame.size());
      e.word = c.payload_bytes;
      e.frame_xxh64 = c.frame_xxh64;
      ++tiled_;
      uniform_tiles_ += c.uniform_tiles;
      dense_tiles_ += c.dense_tiles;
      dense_cells_ += c.dense_cells;
      payload_bytes_ += c.payload_bytes;
    }
    store_entry(index_.data() + static_cast<std::size_t>(added_) * kEntryBytes,
                static_cast<std::uint64_t>(added_), e);
    next_offset_ += e.frame_bytes;
    data_bytes_ += e.frame_bytes;
    ++added_;
  }
  const std::vector<std::byte>& index() const noexcept { return index_; }
  std::array<std::byte, kNativeHeaderBytes> header() const {
    std::array<std::byte, kNativeHeaderBytes> h{};
    ImageBase<n> model;
    model.frame = model_frame_;
    model.surround = surround_;
    store_common_header<n>(h.data(), 2, model, e_);
    store_le(h.data() + kOffTiledChunks, tiled_, 8);
    store_le(h.data() + kOffUniformTileValues, uniform_tiles_, 8);
    store_le(h.data() + kOffDenseTiles, dense_tiles_, 8);
    store_le(h.data() + kOffDenseCells, dense_cells_, 8);
    store_le(h.data() + kOffPayloadBytes, payload_bytes_, 8);
    store_le(h.data() + kOffDataBytes, data_bytes_, 8);
    store_le(h.data() + kOffIndexHash, xxh64(index_.data(), index_.size()), 8);
    store_le(h.data() + kOffHeaderHash, xxh64(h.data(), kOffHeaderHash), 8);
    return h;
  }

 private:
  Frame<n> model_frame_;
  std::int32_t surround_;
  Encoding e_;
  std::int64_t chunks_ = 0, added_ = 0;
  std::uint64_t next_offset_ = 0, data_bytes_ = 0;
  std::uint64_t tiled_ = 0, uniform_tiles_ = 0, dense_tiles_ = 0, dense_cells_ = 0,
                payload_bytes_ = 0;
  std::vector<std::byte> index_;
};

/// Encodes `count` chunks, the j-th being chunk_at(j), in parallel (each on its own; same bytes
/// for any thread count).
template <int n, class ChunkAt>
std::vector<EncodedChunk> encode_chunks_at(const ImageBase<n>& image, const Encoding& e,
                                           std::int64_t count, const ChunkAt& chunk_at,
                                           const Exec& exec, const std::string& name) {
  std::vector<EncodedChunk> out(static_cast<std::size_t>(count));
  const Index<n> counts = image.grid.chunk_counts();
  detail::in_arena(exec, [&] {
    parallel_first_error(count, exec, [&](std::int64_t j) {
      out[static_cast<std::size_t>(j)] =
          encode_chunk<n>(image, e, detail::unlinear<n>(chunk_at(j), counts), name);
    });
  });
  return out;
}

/// Encodes chunks [first, last) in parallel.
template <int n>
std::vector<EncodedChunk> encode_chunks(const ImageBase<n>& image, const Encoding& e,
                                        std::int64_t first, std::int64_t last, const Exec& exec,
                                        const std::string& name) {
  return encode_chunks_at<n>(
      image, e, last - first, [first](std::int64_t j) { return first + j; }, exec, name);
}

template <int n>
std::vector<std::byte> encode_image_v2(const ImageBase<n>& image, const Encoding& e,
                                       const Exec& exec, const std::string& name) {
  validate_image<n>(image, e, name);
  V2Assembler<n> assembler(image, e);
  const std::vector<EncodedChunk> chunks =
      encode_chunks<n>(image, e, 0, assembler.chunks(), exec, name);
  for (const EncodedChunk& c : chunks) assembler.add(c);
  std::vector<std::byte> out;
  out.reserve(assembler.data_start() + assembler.data_bytes());
  const auto header = assembler.header();
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), assembler.index().begin(), assembler.index().end());
  for (const EncodedChunk& c : chunks) out.insert(out.end(), c.frame.begin(), c.frame.end());
  return out;
}

// ---- files (src/io/atomic_file.hpp) ---------------------------------------------------------
using io_detail::Fd;
using io_detail::open_regular_file;
using io_detail::read_exact;
using io_detail::write_file_atomic;

struct OpenFile {
  std::unique_ptr<Fd> fd;
  std::uint64_t bytes = 0;
  std::vector<std::byte> head;
  Header header;
};

OpenFile open_and_parse(const std::string& path) {
  OpenFile f;
  f.fd = std::make_unique<Fd>(open_regular_file(path, f.bytes));
  f.head.resize(static_cast<std::size_t>(std::min<std::uint64_t>(f.bytes, kNativeHeaderBytes)));
  read_exact(f.fd->get(), f.head.data(), f.head.size(), 0, path);
  f.header = parse_header(f.head, f.bytes, path);
  return f;
}

// ---- public ---------------------------------------------------------------------------------
template <int n>
std::vector<std::byte> encode_any(const ImageBase<n>& image, const Encoding& e,
                                  const std::string& name, const NativeWriteOptions& options) {
  if (options.version == 1) return encode_image<n>(image, e, name);
  if (options.version == 2) return encode_image_v2<n>(image, e, options.exec, name);
  fail(name, "cannot encode: there is no native format version " + std::to_string(options.version) +
                 " (versions 1 and 2 exist)");
}

Encoding encoding_of(const ImageKind kind, const std::string& name, const Quant* quant) {
  if (kind == ImageKind::bir) return {ImageKind::bir, 1, 0, 0.0};
  if (kind == ImageKind::tir) return {ImageKind::tir, 2, 0, 0.0};
  Quant q;
  try {
    q = Quant::make(quant->gamma, quant->m, quant->bits);
  } catch (const Error& err) {
    fail(name, std::string("image.quant.") + err.what());
  }
  return {ImageKind::cdr, q.bits, q.m, q.gamma};
}

template <class Image>
Encoding encoding_for(const Image& image, const std::string& name) {
  if constexpr (Image::kind == ImageKind::cdr) {
    return encoding_of(Image::kind, name, &image.quant);
  } else {
    return encoding_of(Image::kind, name, nullptr);
  }
}

struct OpenSource {
  OpenFile file;
  ByteSource src;
};

}  // namespace

template <int n>
std::vector<std::byte> encode_native(const Bir<n>& image, const std::string& name,
                                     const NativeWriteOptions& options) {
  return encode_any<n>(image, encoding_for(image, name), name, options);
}
template <int n>
std::vector<std::byte> encode_native(const Tir<n>& image, const std::string& name,
                                     const NativeWriteOptions& options) {
  return encode_any<n>(image, encoding_for(image, name), name, options);
}
template <int n>
std::vector<std::byte> encode_native(const Cdr<n>& image, const std::string& name,
                                     const NativeWriteOptions& options) {
  return encode_any<n>(image, encoding_for(image, name), name, options);
}

namespace {

/// Version 2 is written batch by batch of chunks through NativeStreamWriter (the same bytes as
/// encode_native): building the whole file in memory first held the compressed chunks and the
/// file's bytes at once, beside the image (issue 19: make's peak ≤ 1.5× the image). Version 1 is
/// one zstd frame, built in memory.
template <class Image>
void write_native_file(const std::string& path, const Image& image,
                       const NativeWriteOptions& options) {
  constexpr int n = image_dimension<Image>;
  if (options.version != 2) {
    write_file_atomic(path, encode_native<n>(image, path, options));
    return;
  }
  validate_image<n>(image, encoding_for(image, path), path);
  NativeStreamWriter<Image> writer(path, image, options.exec);
  const Index<n> counts = image.grid.chunk_counts();
  std::int64_t total = 1;
  for (int i = 0; i < n; ++i) total *= counts[i];
  // Enough chunks per batch to keep every thread busy, and at most 256 compressed frames held
  // at once (a band chunk's frame is a few KiB; a 64³ chunk holds at most 1 MiB of payload).
  constexpr std::int64_t kBatch = 256;
  for (std::int64_t first = 0; first < total; first += kBatch)
    writer.append(image, first, std::min(total, first + kBatch));
  writer.finish();
}

}  // namespace

template <int n>
void write_native(const std::string& path, const Bir<n>& image, const NativeWriteOptions& options) {
  write_native_file(path, image, options);
}
template <int n>
void write_native(const std::string& path, const Tir<n>& image, const NativeWriteOptions& options) {
  write_native_file(path, image, options);
}
template <int n>
void write_native(const std::string& path, const Cdr<n>& image, const NativeWriteOptions& options) {
  write_native_file(path, image, options);
}

AnyImage decode_native(std::span<const std::byte> bytes, const std::string& source_name,
                       const Exec& exec) {
  const Header h = parse_header(bytes.first(std::min(bytes.size(), kNativeHeaderBytes)),
                                bytes.size(), source_name);
  if (h.version == 2) {
    ByteSource src;
    src.memory = bytes;
    return decode_whole_v2_any(h, src, exec, source_name);
  }
  return decode_payload(h, bytes.subspan(kNativeHeaderBytes), source_name);
}

NativeInfo decode_native_info(std::span<const std::byte> bytes, const std::string& source_name) {
  const Header h = parse_header(bytes.first(std::min(bytes.size(), kNativeHeaderBytes)),
                                bytes.size(), source_name);
  return info_of(h, bytes.size());
}

AnyImage read_native(const std::string& path, const Exec& exec) {
  OpenFile f = open_and_parse(path);
  if (f.header.version == 2) {
    ByteSource src;
    src.fd = f.fd->get();
    src.path = path;
    return decode_whole_v2_any(f.header, src, exec, path);
  }
  // The header has been checked against the file's real size: this is what the file holds.
  std::vector<std::byte> frame(static_cast<std::size_t>(f.header.compressed_bytes));
  read_exact(f.fd->get(), frame.data(), frame.size(), kNativeHeaderBytes, path);
  return decode_payload(f.header, frame, path);
}

NativeInfo read_native_info(const std::string& path) {
  const OpenFile f = open_and_parse(path);
  return info_of(f.header, f.bytes);
}

namespace {
RegionRead region_from(const Header& h, ByteSource& src, const CellBox& box, const Exec& exec,
                       bool crop, const std::string& source) {
  RegionRead r;
  const auto go = [&]<int n>() {
    r = read_region_n<n>(h, src, box, exec, crop, source);
    if (h.version == 1) {
      std::vector<std::byte> frame(static_cast<std::size_t>(h.compressed_bytes));
      src.read_at(kNativeHeaderBytes, frame.data(), frame.size());
      AnyImage whole = decode_payload(h, frame, source);
      Index<n> lo, hi;
      region_bounds<n>(box, lo, hi, source);
      if (!crop) {
        r.image = std::move(whole);
        return;
      }
      r.image = std::visit(
          [&](const auto& im) -> AnyImage {
            using Image = std::decay_t<decltype(im)>;
            if constexpr (image_dimension<Image> == n) {
              return crop_to<n>(im, lo, hi, exec);
            } else {
              return im;  // not reached: the header said n
            }
          },
          whole);
    }
  };
  switch (h.n) {
    case 1:
      go.template operator()<1>();
      break;
    case 2:
      go.template operator()<2>();
      break;
    case 3:
      go.template operator()<3>();
      break;
    default:
      go.template operator()<4>();
      break;
  }
  r.bytes_read = kNativeHeaderBytes + src.read.load();
  return r;
}
}  // namespace

RegionRead read_region(const std::string& path, const CellBox& box, const Exec& exec, bool crop) {
  OpenFile f = open_and_parse(path);
  ByteSource src;
  src.fd = f.fd->get();
  src.path = path;
  RegionRead r = region_from(f.header, src, box, exec, crop, path);
  r.file_bytes = f.bytes;
  return r;
}

RegionRead decode_region(std::span<const std::byte> bytes, const std::string& source_name,
                         const CellBox& box, const Exec& exec, bool crop) {
  const Header h = parse_header(bytes.first(std::min(bytes.size(), kNativeHeaderBytes)),
                                bytes.size(), source_name);
  ByteSource src;
  src.memory = bytes;
  RegionRead r = region_from(h, src, box, exec, crop, source_name);
  r.file_bytes = bytes.size();
  return r;
}

// ---- chunks encoded apart (io/native_chunks.hpp) --------------------------------------------
namespace native_detail {

template <class Image>
std::array<std::byte, kIdentityBytes> identity_of(const Image& model, const std::string& name) {
  constexpr int n = image_dimension<Image>;
  const Encoding e = encoding_for(model, name);
  validate_image<n>(model, e, name);
  std::array<std::byte, kNativeHeaderBytes> h{};
  store_common_header<n>(h.data(), 2, model, e);
  std::array<std::byte, kIdentityBytes> out{};
  std::copy(h.begin(), h.begin() + kIdentityBytes, out.begin());
  return out;
}

template <class Image>
std::vector<EncodedChunk> encode_chunks(const Image& image, std::span<const std::int64_t> chunks,
                                        const Exec& exec, const std::string& name) {
  constexpr int n = image_dimension<Image>;
  const Encoding e = encoding_for(image, name);
  validate_image<n>(image, e, name);
  for (const std::int64_t k : chunks) {
    if (k < 0 || k >= image.grid.chunk_count())
      fail(name, "cannot encode: chunk " + std::to_string(k) + " is not in the grid (internal)");
  }
  return encode_chunks_at<n>(
      image, e, static_cast<std::int64_t>(chunks.size()),
      [chunks](std::int64_t j) { return chunks[static_cast<std::size_t>(j)]; }, exec, name);
}

void check_encoded(const EncodedChunk& c, std::int64_t k, int n, int bits, std::uint64_t levels) {
  const std::string what = "chunk " + std::to_string(k) + ": ";
  const auto bad = [&](const std::string& problem) { throw Error(what + problem); };
  if (c.uniform) {
    if (c.stored >= levels)
      bad("the uniform chunk holds the stored value " + num(c.stored) + ", outside 0.." +
          num(levels - 1));
    if (!c.frame.empty() || c.payload_bytes || c.frame_xxh64 || c.uniform_tiles || c.dense_tiles ||
        c.dense_cells)
      bad("a uniform chunk has no frame, payload or tiles");
    return;
  }
  const std::uint64_t tiles = std::uint64_t{1} << (3 * n);
  if (c.frame.empty() || c.frame.size() > 0xffffffffu)
    bad("its frame has " + num(c.frame.size()) + " bytes (a tiled chunk has 1 to 4294967295)");
  if (c.payload_bytes < 1 || c.payload_bytes > max_chunk_payload(n, bits) ||
      c.payload_bytes > kZstdMaxExpansion * c.frame.size())
    bad("payload_bytes " + num(c.payload_bytes) + " is not the payload of a chunk in a frame of " +
        num(c.frame.size()) + " bytes");
  const std::uint64_t listed = c.uniform_tiles + c.dense_tiles;
  if (listed < 1 || listed > tiles || c.dense_cells > tiles * c.dense_tiles ||
      c.dense_cells < 2 * c.dense_tiles || (c.dense_tiles == 0 && c.uniform_tiles < 2))
    bad("no chunk has " + num(c.uniform_tiles) + " uniform and " + num(c.dense_tiles) +
        " dense tiles holding " + num(c.dense_cells) + " cells");
  const std::uint64_t hash = xxh64(c.frame.data(), c.frame.size());
  if (hash != c.frame_xxh64)
    bad("checksum mismatch (frame_xxh64 is " + hex(c.frame_xxh64) + ", the frame hashes to " +
        hex(hash) + ")");
  const unsigned long long declared = ZSTD_getFrameContentSize(c.frame.data(), c.frame.size());
  if (declared != c.payload_bytes)
    bad("the zstd frame does not declare the " + num(c.payload_bytes) + " bytes of payload_bytes");
}

template <class Image>
struct ChunkFileWriter<Image>::State {
  static constexpr int n = image_dimension<Image>;
  State(const std::string& p, const Image& model)
      : path(p),
        e(encoding_for(model, p)),
        assembler((identity_of(model, p), model), e),
        levels(static_cast<std::uint64_t>(range_of(e.kind, e.m).hi - range_of(e.kind, e.m).lo) + 1),
        file(p) {
    // Room for the header and the index, written last.
    std::vector<std::byte> zeros(assembler.data_start());
    file.append(zeros);
  }
  std::string path;
  Encoding e;
  V2Assembler<n> assembler;
  std::uint64_t levels;
  io_detail::AtomicFileWriter file;
  bool finished = false;
};

template <class Image>
ChunkFileWriter<Image>::ChunkFileWriter(const std::string& path, const Image& model)
    : state_(std::make_unique<State>(path, model)) {}
template <class Image>
ChunkFileWriter<Image>::~ChunkFileWriter() = default;
template <class Image>
std::int64_t ChunkFileWriter<Image>::chunks() const noexcept {
  return state_->assembler.chunks();
}
template <class Image>
std::int64_t ChunkFileWriter<Image>::added() const noexcept {
  return state_->assembler.added();
}
template <class Image>
std::uint64_t ChunkFileWriter<Image>::data_bytes() const noexcept {
  return state_->assembler.data_bytes();
}

template <class Image>
void ChunkFileWriter<Image>::add(const EncodedChunk& chunk) {
  State& s = *state_;
  if (s.finished || s.assembler.added() >= s.assembler.chunks())
    fail(s.path, "cannot write: more chunks than the grid's " +
                     std::to_string(s.assembler.chunks()) + " (internal)");
  try {
    check_encoded(chunk, s.assembler.added(), State::n, s.e.bits, s.levels);
  } catch (const Error& err) {
    fail(s.path, std::string("cannot write: ") + err.what());
  }
  s.assembler.add(chunk);
  if (!chunk.frame.empty()) s.file.append(chunk.frame);
}

template <class Image>
void ChunkFileWriter<Image>::finish() {
  State& s = *state_;
  if (s.assembler.added() != s.assembler.chunks())
    fail(s.path, "cannot write: " + std::to_string(s.assembler.chunks() - s.assembler.added()) +
                     " chunks were not given (internal)");
  const auto header = s.assembler.header();
  s.file.write_at(kNativeHeaderBytes, s.assembler.index());
  s.file.write_at(0, header);
  s.file.commit();
  s.finished = true;
}

}  // namespace native_detail

// ---- streaming writer ---------------------------------------------------------------------
template <class Image>
struct NativeStreamWriter<Image>::State {
  State(const std::string& p, const Image& model, const Exec& x)
      : path(p), writer(p, model), exec(x) {
    // One arena for every append: an arena made per batch of chunks (detail::in_arena) was left
    // to the calling thread, its worker joining too late (issue 19: `cedar make --threads 2`
    // encoded on one thread). exec.threads = 0 then runs the loops in this arena.
    if (x.effective_threads() > 0) {
      arena = std::make_unique<tbb::task_arena>(x.effective_threads());
      exec.threads = 0;
    }
  }
  std::string path;
  native_detail::ChunkFileWriter<Image> writer;
  Exec exec;
  std::unique_ptr<tbb::task_arena> arena;  // null: the caller's arena
  std::vector<std::int64_t> chunks;        // reused from one append to the next
};

template <class Image>
NativeStreamWriter<Image>::NativeStreamWriter(const std::string& path, const Image& model,
                                              const Exec& exec)
    : state_(std::make_unique<State>(path, model, exec)) {}

template <class Image>
NativeStreamWriter<Image>::~NativeStreamWriter() = default;

template <class Image>
void NativeStreamWriter<Image>::append(const Image& image, std::int64_t first, std::int64_t last) {
  State& s = *state_;
  if (first != s.writer.added() || last < first || last > s.writer.chunks())
    fail(s.path, "cannot write: chunks appended out of order (internal)");
  s.chunks.resize(static_cast<std::size_t>(last - first));
  for (std::int64_t k = first; k < last; ++k) s.chunks[static_cast<std::size_t>(k - first)] = k;
  const auto encode = [&] { return native_detail::encode_chunks(image, s.chunks, s.exec, s.path); };
  for (const EncodedChunk& c : s.arena ? s.arena->execute(encode) : encode()) s.writer.add(c);
}

template <class Image>
void NativeStreamWriter<Image>::finish() {
  state_->writer.finish();
}

template <class Image>
std::int64_t NativeStreamWriter<Image>::chunks_written() const noexcept {
  return state_->writer.added();
}
template <class Image>
std::uint64_t NativeStreamWriter<Image>::bytes_written() const noexcept {
  return state_->writer.data_bytes();
}

namespace detail {

std::optional<std::vector<std::byte>> native_payload(std::span<const std::byte> file,
                                                     std::size_t max_bytes) {
  if (file.size() < kNativeHeaderBytes) return std::nullopt;
  const std::span<const std::byte> frame = file.subspan(kNativeHeaderBytes);
  const unsigned long long declared = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR || declared == ZSTD_CONTENTSIZE_UNKNOWN ||
      declared > max_bytes) {
    return std::nullopt;
  }
  std::vector<std::byte> out(static_cast<std::size_t>(declared));
  const std::size_t got = ZSTD_decompress(out.data(), out.size(), frame.data(), frame.size());
  if (ZSTD_isError(got)) return std::nullopt;
  out.resize(got);
  return out;
}

std::vector<std::byte> native_reseal(std::span<const std::byte> file,
                                     const std::vector<std::byte>* payload) {
  std::vector<std::byte> out(file.begin(), file.end());
  if (out.size() < kNativeHeaderBytes) return out;
  if (load_le(out.data() + kOffVersion, 2) == 2 && !payload) {
    // Version 2: every entry's frame checksum (where the entry lies inside the file) and its own
    // checksum, the index's and the header's, over whatever index bytes the file holds.
    const std::uint64_t n = load_le(out.data() + kOffDimension, 1);
    std::uint64_t chunks = 1;
    for (std::uint64_t i = 0; i < std::min<std::uint64_t>(n, 4); ++i) {
      const std::uint64_t s = load_le(out.data() + kOffSize + 8 * i, 8);
      chunks *= std::min<std::uint64_t>((s + 63) / 64, std::uint64_t{1} << 22);
      chunks = std::min<std::uint64_t>(chunks, std::uint64_t{1} << 22);
    }
    const std::uint64_t room = (out.size() - kNativeHeaderBytes) / kEntryBytes;
    const std::uint64_t entries = std::min(chunks, room);
    for (std::uint64_t k = 0; k < entries; ++k) {
      std::byte* p = out.data() + kNativeHeaderBytes + k * kEntryBytes;
      const std::uint64_t offset = load_le(p, 8), bytes = load_le(p + 8, 4);
      if (bytes > 0 && offset <= out.size() && bytes <= out.size() - offset)
        store_le(p + 16, xxh64(out.data() + offset, bytes), 8);
      store_le(p + 24, XXH64(p, 24, k), 8);
    }
    store_le(out.data() + kOffIndexHash,
             xxh64(out.data() + kNativeHeaderBytes, entries * kEntryBytes), 8);
  }
  if (payload) {
    const std::vector<std::byte> frame = compress(*payload, "reseal");
    out.resize(kNativeHeaderBytes);
    out.insert(out.end(), frame.begin(), frame.end());
    store_le(out.data() + kOffPayloadBytes, payload->size(), 8);
    store_le(out.data() + kOffCompressedBytes, frame.size(), 8);
    store_le(out.data() + kOffPayloadHash, xxh64(payload->data(), payload->size()), 8);
  }
  store_le(out.data() + kOffHeaderHash, xxh64(out.data(), kOffHeaderHash), 8);
  return out;
}

}  // namespace detail

#define CEDAR_NATIVE_INSTANTIATE(n)                                                            \
  template std::vector<std::byte> encode_native<n>(const Bir<n>&, const std::string&,          \
                                                   const NativeWriteOptions&);                 \
  template std::vector<std::byte> encode_native<n>(const Tir<n>&, const std::string&,          \
                                                   const NativeWriteOptions&);                 \
  template std::vector<std::byte> encode_native<n>(const Cdr<n>&, const std::string&,          \
                                                   const NativeWriteOptions&);                 \
  template void write_native<n>(const std::string&, const Bir<n>&, const NativeWriteOptions&); \
  template void write_native<n>(const std::string&, const Tir<n>&, const NativeWriteOptions&); \
  template void write_native<n>(const std::string&, const Cdr<n>&, const NativeWriteOptions&); \
  template class NativeStreamWriter<Bir<n>>;                                                   \
  template class NativeStreamWriter<Tir<n>>;                                                   \
  template class NativeStreamWriter<Cdr<n>>;                                                   \
  template class native_detail::ChunkFileWriter<Bir<n>>;                                       \
  template class native_detail::ChunkFileWriter<Tir<n>>;                                       \
  template class native_detail::ChunkFileWriter<Cdr<n>>;                                       \
  template std::array<std::byte, native_detail::kIdentityBytes> native_detail::identity_of(    \
      const Bir<n>&, const std::string&);                                                      \
  template std::array<std::byte, native_detail::kIdentityBytes> native_detail::identity_of(    \
      const Tir<n>&, const std::string&);                                                      \
  template std::array<std::byte, native_detail::kIdentityBytes> native_detail::identity_of(    \
      const Cdr<n>&, const std::string&);                                                      \
  template std::vector<native_detail::EncodedChunk> native_detail::encode_chunks(              \
      const Bir<n>&, std::span<const std::int64_t>, const Exec&, const std::string&);          \
  template std::vector<native_detail::EncodedChunk> native_detail::encode_chunks(              \
      const Tir<n>&, std::span<const std::int64_t>, const Exec&, const std::string&);          \
  template std::vector<native_detail::EncodedChunk> native_detail::encode_chunks(              \
      const Cdr<n>&, std::span<const std::int64_t>, const Exec&, const std::string&);
CEDAR_NATIVE_INSTANTIATE(1)
CEDAR_NATIVE_INSTANTIATE(2)
CEDAR_NATIVE_INSTANTIATE(3)
CEDAR_NATIVE_INSTANTIATE(4)
#undef CEDAR_NATIVE_INSTANTIATE

}  // namespace cedar
