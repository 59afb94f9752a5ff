// SPEC §9, docs/format.md "Version 2": the chunked, indexed native format. The layout is checked
// against the document with a parser of this file's own (zstd and XXH64 called directly); round
// trips v1 <-> v2 and in memory; the same bytes for any thread count and from the streaming
// writer; read_region against a cell-by-cell crop of the whole image for random boxes, and the
// bytes it reads against the entries of the chunks it touches; every truncation and every
// flipped byte of a file rejected; crafted indexes (overlapping, out of range, moved entries,
// wrong totals) rejected with the field named; huge claims in tiny files allocate little.

#include <gtest/gtest.h>
#include <xxhash.h>
#include <zstd.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "cedar/io/native.hpp"
#include "io/native_fixtures.hpp"
#include "support/allocation_probe.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

constexpr std::size_t kHeader = 168, kEntry = 32;
// Header offsets (docs/format.md, "Version 2").
constexpr std::size_t kVersion = 10, kSize = 56, kTiledChunks = 104, kUniformTileValues = 112,
                      kDenseTiles = 120, kDenseCells = 128, kPayloadBytes = 136, kDataBytes = 144,
                      kIndexHash = 152, kHeaderHash = 160;
const NativeWriteOptions kV1{1, {}};

std::uint64_t get(const Bytes& b, std::size_t at, int bytes) {
  std::uint64_t x = 0;
  for (int k = bytes - 1; k >= 0; --k)
    x = (x << 8) | std::to_integer<std::uint64_t>(b[at + static_cast<std::size_t>(k)]);
  return x;
}
void put(Bytes& b, std::size_t at, std::uint64_t x, int bytes) {
  for (int k = 0; k < bytes; ++k)
    b[at + static_cast<std::size_t>(k)] = static_cast<std::byte>((x >> (8 * k)) & 0xFF);
}

// ---- an independent reading of the layout -----------------------------------------------------
struct Entry {
  std::uint64_t offset, frame_bytes, word, frame_xxh64, entry_xxh64;
};
std::uint64_t chunks_of(const Bytes& file) {
  const int n = static_cast<int>(get(file, 13, 1));
  std::uint64_t chunks = 1;
  for (int i = 0; i < n; ++i)
    chunks *= (get(file, kSize + 8 * static_cast<std::size_t>(i), 8) + 63) / 64;
  return chunks;
}
Entry entry_of(const Bytes& file, std::uint64_t k) {
  const std::size_t at = kHeader + static_cast<std::size_t>(k) * kEntry;
  return {get(file, at, 8), get(file, at + 8, 4), get(file, at + 12, 4), get(file, at + 16, 8),
          get(file, at + 24, 8)};
}
/// Rewrites entry k and recomputes its checksum, the index's and the header's.
void set_entry(Bytes& file, std::uint64_t k, const Entry& e, bool reseal_index = true) {
  const std::size_t at = kHeader + static_cast<std::size_t>(k) * kEntry;
  put(file, at, e.offset, 8);
  put(file, at + 8, e.frame_bytes, 4);
  put(file, at + 12, e.word, 4);
  put(file, at + 16, e.frame_xxh64, 8);
  put(file, at + 24, XXH64(file.data() + at, 24, k), 8);
  if (reseal_index) {
    put(file, kIndexHash, XXH64(file.data() + kHeader, chunks_of(file) * kEntry, 0), 8);
  }
  put(file, kHeaderHash, XXH64(file.data(), kHeaderHash, 0), 8);
}
void reseal_header(Bytes& file) {
  put(file, kHeaderHash, XXH64(file.data(), kHeaderHash, 0), 8);
}

void expect_rejected(const Bytes& bytes, const std::vector<std::string>& parts) {
  try {
    (void)decode_native(bytes, "k.cedar");
    ADD_FAILURE() << "accepted; expected an error with: " << ::testing::PrintToString(parts);
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("k.cedar: ", 0), 0u) << what;
    for (const std::string& part : parts)
      EXPECT_NE(what.find(part), std::string::npos) << "missing \"" << part << "\" in: " << what;
  }
}

/// A 3-D CDR of 3 x 2 x 1 chunks, most of them tiled, one uniform at a value, one at the surround.
Cdr<3> several_chunks(std::mt19937_64& rng) {
  Cdr<3> cdr;
  cdr.frame = Frame<3>::make(0.125, Vec<3>{{-1.0, 0.5, 2.0}}, Index<3>{{150, 70, 9}});
  cdr.quant = Quant::make(1.0 / 64, 127, 8);
  cdr.surround = 127;
  fill_random<3>(cdr, 1, {-127, 127}, rng);
  cdr.grid.set_chunk(Index<3>{{1, 0, 0}}, cdr.grid.chunk_builder(-127));
  cdr.grid.set_chunk(Index<3>{{2, 1, 0}}, cdr.grid.chunk_builder(127));
  for (const Index<3>& p : {Index<3>{{3, 4, 5}}, Index<3>{{130, 2, 1}}, Index<3>{{10, 68, 8}}}) {
    cdr.grid.set(p, -3);
    cdr.grid.set(Index<3>{{p[0] + 1, p[1], p[2]}}, 4);
  }
  return cdr;
}

TEST(NativeV2Layout, HeaderIndexAndChunksAreWhatTheDocumentSays) {
  auto rng = rng_for(1700);
  SCOPED_TRACE(seed_note());
  const Cdr<3> cdr = several_chunks(rng);
  const Bytes file = encode_native<3>(cdr);
  ASSERT_GT(file.size(), kHeader);
  EXPECT_EQ(get(file, kVersion, 2), 2u);
  const std::uint64_t chunks = chunks_of(file);
  ASSERT_EQ(chunks, 6u);
  const std::uint64_t data_start = kHeader + chunks * kEntry;
  EXPECT_EQ(get(file, kDataBytes, 8), file.size() - data_start);
  EXPECT_EQ(get(file, kIndexHash, 8), XXH64(file.data() + kHeader, chunks * kEntry, 0));
  EXPECT_EQ(get(file, kHeaderHash, 8), XXH64(file.data(), kHeaderHash, 0));
  std::uint64_t at = data_start, tiled = 0, payload = 0;
  for (std::uint64_t k = 0; k < chunks; ++k) {
    SCOPED_TRACE(k);
    const Entry e = entry_of(file, k);
    EXPECT_EQ(e.entry_xxh64, XXH64(file.data() + kHeader + k * kEntry, 24, k));
    EXPECT_EQ(e.offset, at) << "entries follow each other in chunk order";
    at += e.frame_bytes;
    if (e.frame_bytes == 0) {  // uniform: the stored value u + m
      EXPECT_EQ(e.frame_xxh64, 0u);
      EXPECT_TRUE(e.word == 0u || e.word == 254u) << e.word;
      continue;
    }
    ++tiled;
    payload += e.word;
    // A standard zstd frame declaring the payload's size, hashing to the entry's checksum.
    const std::byte* frame = file.data() + e.offset;
    EXPECT_EQ(ZSTD_getFrameContentSize(frame, e.frame_bytes), e.word);
    EXPECT_EQ(ZSTD_findFrameCompressedSize(frame, e.frame_bytes), e.frame_bytes);
    EXPECT_EQ(XXH64(frame, e.frame_bytes, 0), e.frame_xxh64);
    Bytes out(e.word);
    ASSERT_EQ(ZSTD_decompress(out.data(), out.size(), frame, e.frame_bytes), e.word);
  }
  EXPECT_EQ(at, file.size());
  EXPECT_EQ(get(file, kTiledChunks, 8), tiled);
  EXPECT_EQ(get(file, kPayloadBytes, 8), payload);
  EXPECT_EQ(get(file, kDenseTiles, 8), static_cast<std::uint64_t>(cdr.grid.dense_tiles()));
  EXPECT_EQ(entry_of(file, 1).frame_bytes, 0u);
  EXPECT_EQ(entry_of(file, 1).word, 0u);    // -127 + m
  EXPECT_EQ(entry_of(file, 5).word, 254u);  // 127 + m
}

TEST(NativeV2Layout, WorkedExampleChunkPayloadIsVersionOnesSectionsThreeToFive) {
  // docs/format.md: the 1-D worked example in version 2 holds one tiled chunk whose payload is
  // v1's tile map, tile values and dense cells: 01 0A 20 54 86 AA.
  Cdr<1> cdr;
  cdr.frame = Frame<1>::make(0.5, Vec<1>{{-1.0}}, Index<1>{{10}});
  cdr.quant = Quant::make(0.25, 5, 4);
  cdr.surround = 5;
  cdr.grid = Grid<1>(cdr.frame.size, 1, 5);
  const std::array<std::int32_t, 10> v = {-5, -3, -1, 0, 1, 3, 5, 5, 5, 5};
  for (std::int64_t i = 0; i < 10; ++i) cdr.grid.set(Index<1>{{i}}, v[static_cast<std::size_t>(i)]);
  const Bytes file = encode_native<1>(cdr);
  const Entry e = entry_of(file, 0);
  EXPECT_EQ(e.offset, kHeader + kEntry);
  ASSERT_EQ(e.word, 6u);
  Bytes out(6);
  ASSERT_EQ(ZSTD_decompress(out.data(), 6, file.data() + e.offset, e.frame_bytes), 6u);
  const std::vector<int> expected = {0x01, 0x0A, 0x20, 0x54, 0x86, 0xAA};
  for (std::size_t k = 0; k < 6; ++k) EXPECT_EQ(std::to_integer<int>(out[k]), expected[k]) << k;
  EXPECT_EQ(get(file, kUniformTileValues, 8), 1u);
  EXPECT_EQ(get(file, kDenseCells, 8), 8u);
  EXPECT_EQ(get(file, kPayloadBytes, 8), 6u);
}

// ---- versions and threads -----------------------------------------------------------------------
template <class Image>
void check_versions_and_threads(const Image& image, const std::string& what) {
  SCOPED_TRACE(what);
  constexpr int n = image_dimension<Image>;
  const Bytes v2 = encode_native<n>(image);
  const Bytes v1 = encode_native<n>(image, "image", kV1);
  for (const int threads : {1, 2, 3}) {
    NativeWriteOptions o;
    o.exec.threads = threads;
    EXPECT_EQ(encode_native<n>(image, "image", o), v2) << threads << " threads";
    Exec exec;
    exec.threads = threads;
    EXPECT_TRUE(std::get<Image>(decode_native(v2, "v2", exec)) == image) << threads;
  }
  // v1 -> image -> v2 and back give the same bytes as from the image itself.
  const Image from_v1 = std::get<Image>(decode_native(v1, "v1"));
  const Image from_v2 = std::get<Image>(decode_native(v2, "v2"));
  EXPECT_TRUE(from_v1 == image);
  EXPECT_TRUE(from_v2 == image);
  EXPECT_EQ(encode_native<n>(from_v1), v2);
  EXPECT_EQ(encode_native<n>(from_v2, "image", kV1), v1);
}

template <class T>
class NativeV2 : public ::testing::Test {};
using Dimensions = ::testing::Types<std::integral_constant<int, 1>, std::integral_constant<int, 2>,
                                    std::integral_constant<int, 3>, std::integral_constant<int, 4>>;
TYPED_TEST_SUITE(NativeV2, Dimensions);

TYPED_TEST(NativeV2, VersionsAgreeAndBytesDoNotDependOnThreads) {
  constexpr int n = TypeParam::value;
  auto rng = rng_for(1710 + n);
  SCOPED_TRACE(seed_note());
  for (std::size_t k = 0; k < cases(3, 20); ++k) {
    check_versions_and_threads(random_bir<n>(rng), "bir #" + std::to_string(k));
    check_versions_and_threads(random_tir<n>(rng), "tir #" + std::to_string(k));
    for (const int bits : {2, 8, 17, 32})
      check_versions_and_threads(random_cdr<n>(bits, rng),
                                 "cdr b=" + std::to_string(bits) + " #" + std::to_string(k));
  }
}

// ---- streaming ----------------------------------------------------------------------------------
template <class Image>
void check_stream(const Image& image, std::mt19937_64& rng, const TempDir& dir, int threads) {
  constexpr int n = image_dimension<Image>;
  const std::string path = dir.file("s.cedar");
  Exec exec;
  exec.threads = threads;
  {
    NativeStreamWriter<Image> w(path, image, exec);
    const std::int64_t chunks = image.grid.chunk_count();
    for (std::int64_t first = 0; first < chunks;) {
      const std::int64_t last =
          std::min<std::int64_t>(chunks, first + 1 + static_cast<std::int64_t>(rng() % 4));
      // Each window from an image that holds only its chunks: the writer looks at no other.
      Image window = image;
      window.grid = Grid<n>(image.grid.size(), image.grid.value_bytes(), image.surround);
      for (std::int64_t k = first; k < last; ++k) {
        Index<n> c;
        std::int64_t rest = k;
        for (int i = 0; i < n; ++i) {
          c[i] = rest % image.grid.chunk_counts()[i];
          rest /= image.grid.chunk_counts()[i];
        }
        auto b = window.grid.chunk_builder(image.surround);
        std::array<std::int32_t, Grid<n>::kTileCells> values;
        std::array<std::uint8_t, Grid<n>::kTileCells> mask;
        for (int l = 0; l < Grid<n>::kTilesPerChunk; ++l) {
          bool beyond = false;
          for (int i = 0; i < n; ++i)
            beyond = beyond || c[i] * 64 + ((l >> (3 * i)) & 7) * 8 >= image.frame.size[i];
          if (beyond) continue;
          window.grid.in_grid_mask(c, l, mask);
          if (std::find(mask.begin(), mask.end(), 1) == mask.end()) continue;
          for (int cell = 0; cell < Grid<n>::kTileCells; ++cell) {
            Index<n> p;
            for (int i = 0; i < n; ++i)
              p[i] = c[i] * 64 + ((l >> (3 * i)) & 7) * 8 + ((cell >> (3 * i)) & 7);
            values[static_cast<std::size_t>(cell)] =
                mask[static_cast<std::size_t>(cell)] ? image.grid.get(p) : 0;
          }
          b.set_values(l, values, mask);
        }
        window.grid.set_chunk(c, std::move(b));
      }
      w.append(window, first, last);
      first = last;
    }
    w.finish();
  }
  EXPECT_EQ(read_bytes(path), encode_native<n>(image)) << threads << " threads";
  EXPECT_EQ(dir.listing(), (std::set<std::string>{"s.cedar"}));
}

TYPED_TEST(NativeV2, StreamWriterGivesTheSameBytes) {
  constexpr int n = TypeParam::value;
  auto rng = rng_for(1720 + n);
  SCOPED_TRACE(seed_note());
  const TempDir dir;
  for (std::size_t k = 0; k < cases(3, 15); ++k) {
    for (const int threads : {1, 2}) {
      check_stream(random_bir<n>(rng), rng, dir, threads);
      check_stream(random_cdr<n>(9, rng), rng, dir, threads);
    }
  }
}

TEST(NativeV2Stream, UnfinishedWriterLeavesNoFile) {
  auto rng = rng_for(1730);
  const TempDir dir;
  const Cdr<3> cdr = several_chunks(rng);
  {
    NativeStreamWriter<Cdr<3>> w(dir.file("x.cedar"), cdr);
    w.append(cdr, 0, 2);
    EXPECT_EQ(dir.listing().size(), 1u) << "the temporary file exists while writing";
  }
  EXPECT_TRUE(dir.listing().empty()) << "destroyed without finish(): nothing remains";
  NativeStreamWriter<Cdr<3>> w(dir.file("y.cedar"), cdr);
  w.append(cdr, 0, 3);
  EXPECT_THROW(w.append(cdr, 4, 6), Error) << "chunks out of order";
  EXPECT_THROW(w.finish(), Error) << "chunks missing";
}

// ---- regions ------------------------------------------------------------------------------------
/// The oracle: cell by cell, the value of the whole image at the box's cells (surround beyond).
template <class Image>
void expect_crop(const Image& full, const AnyImage& got_any,
                 const Index<image_dimension<Image>>& lo, const Index<image_dimension<Image>>& hi) {
  constexpr int n = image_dimension<Image>;
  const Image* got = std::get_if<Image>(&got_any);
  ASSERT_NE(got, nullptr);
  EXPECT_EQ(got->surround, full.surround);
  EXPECT_EQ(got->frame.sigma, full.frame.sigma);
  if constexpr (Image::kind == ImageKind::cdr) {
    EXPECT_TRUE(got->quant == full.quant);
  }
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(got->frame.size[i], hi[i] - lo[i]);
    EXPECT_NEAR(got->frame.origin[i],
                full.frame.origin[i] + full.frame.sigma * static_cast<double>(lo[i]),
                1e-12 * (1 + std::abs(got->frame.origin[i])));
  }
  Index<n> q{};
  do {
    Index<n> p;
    bool inside = true;
    for (int i = 0; i < n; ++i) {
      p[i] = lo[i] + q[i];
      inside = inside && p[i] >= 0 && p[i] < full.frame.size[i];
    }
    const std::int32_t expected = inside ? full.grid.get(p) : full.surround;
    if (got->grid.get(q) != expected) {
      ADD_FAILURE() << "cell " << ::testing::PrintToString(p.c) << ": " << got->grid.get(q)
                    << ", the whole image holds " << expected;
      return;
    }
  } while ([&] {
    for (int i = 0; i < n; ++i) {
      if (++q[i] < hi[i] - lo[i]) return true;
      q[i] = 0;
    }
    return false;
  }());
}

/// What read_region may read at most: the header, two entries per touched chunk (its own and
/// its run's predecessor), and the frames of the touched chunks; at least the header and them.
template <int n>
std::pair<std::uint64_t, std::uint64_t> read_bounds(const Bytes& file, const Index<n>& size,
                                                    const Index<n>& lo, const Index<n>& hi) {
  Index<n> counts;
  for (int i = 0; i < n; ++i) counts[i] = (size[i] + 63) / 64;
  std::uint64_t frames = 0, touched = 0, k = 0;
  Index<n> c{};
  do {
    bool t = true;
    for (int i = 0; i < n; ++i)
      t = t &&
          std::max<std::int64_t>(lo[i], c[i] * 64) < std::min({hi[i], (c[i] + 1) * 64, size[i]});
    if (t) {
      ++touched;
      frames += entry_of(file, k).frame_bytes;
    }
    ++k;
  } while ([&] {
    for (int i = 0; i < n; ++i) {
      if (++c[i] < counts[i]) return true;
      c[i] = 0;
    }
    return false;
  }());
  return {kHeader + frames, kHeader + 2 * kEntry * touched + frames};
}

template <class Image>
void check_regions(const Image& image, std::mt19937_64& rng, const TempDir& dir) {
  constexpr int n = image_dimension<Image>;
  const std::string v2 = dir.file("r2.cedar"), v1 = dir.file("r1.cedar");
  write_native<n>(v2, image);
  write_native<n>(v1, image, kV1);
  const Bytes file = read_bytes(v2);
  const Index<n>& N = image.frame.size;
  std::vector<std::pair<Index<n>, Index<n>>> boxes;
  Index<n> zero{}, one_cell, far_lo, far_hi;
  for (int i = 0; i < n; ++i) {
    one_cell[i] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(N[i]));
    far_lo[i] = N[i] + 5;
    far_hi[i] = N[i] + (n == 4 ? 9 : 70);  // 4-D boxes stay small: the oracle walks every cell
  }
  Index<n> one_hi = one_cell;
  for (int i = 0; i < n; ++i) one_hi[i] += 1;
  boxes.push_back({zero, N});           // the whole domain
  boxes.push_back({one_cell, one_hi});  // one cell
  boxes.push_back({far_lo, far_hi});    // wholly out of the domain
  for (int k = 0; k < 6; ++k) {
    Index<n> lo, hi;
    for (int i = 0; i < n; ++i) {
      const std::int64_t margin = n == 4 ? 3 : 20;
      lo[i] =
          static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(N[i] + 2 * margin)) - margin;
      hi[i] =
          lo[i] + 1 + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(N[i] + margin));
    }
    boxes.push_back({lo, hi});
  }
  for (const auto& [lo, hi] : boxes) {
    SCOPED_TRACE("box " + ::testing::PrintToString(lo.c) + " .. " + ::testing::PrintToString(hi.c));
    const CellBox box{std::vector<std::int64_t>(lo.c.begin(), lo.c.end()),
                      std::vector<std::int64_t>(hi.c.begin(), hi.c.end())};
    const RegionRead r2 = read_region(v2, box);
    expect_crop(image, r2.image, lo, hi);
    const auto [least, most] = read_bounds<n>(file, N, lo, hi);
    EXPECT_GE(r2.bytes_read, least);
    EXPECT_LE(r2.bytes_read, most) << "read beyond the chunks the box touches";
    EXPECT_EQ(r2.file_bytes, file.size());
    const RegionRead r1 = read_region(v1, box);
    expect_crop(image, r1.image, lo, hi);
  }
  // An empty box is refused, naming the axis.
  CellBox empty{std::vector<std::int64_t>(n, 0), std::vector<std::int64_t>(n, 1)};
  empty.hi[static_cast<std::size_t>(n - 1)] = 0;
  try {
    (void)read_region(v2, empty);
    ADD_FAILURE() << "an empty box was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(v2 + ": region: empty on axis " + std::to_string(n - 1)),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)read_region(v2, CellBox{{0}, {1, 2, 3, 4, 5}}), Error);
}

TYPED_TEST(NativeV2, ReadRegionEqualsTheCropOfTheWholeImage) {
  constexpr int n = TypeParam::value;
  auto rng = rng_for(1740 + n);
  SCOPED_TRACE(seed_note());
  const TempDir dir;
  for (std::size_t k = 0; k < cases(3, 15); ++k) {
    check_regions(random_bir<n>(rng), rng, dir);
    check_regions(random_tir<n>(rng), rng, dir);
    check_regions(random_cdr<n>(8, rng), rng, dir);
  }
}

TEST(NativeV2Region, ReadsOnlyTheTouchedChunksOfALargeImage) {
  // 16 x 16 chunks of 64^2 cells, every chunk tiled: a 64^2 box reads at most 4 of 256.
  auto rng = rng_for(1750);
  SCOPED_TRACE(seed_note());
  Cdr<2> cdr;
  cdr.frame = Frame<2>::make(0.5, Vec<2>{}, Index<2>{{1024, 1024}});
  cdr.quant = Quant::make(0.25, 127, 8);
  cdr.surround = 127;
  cdr.grid = Grid<2>(cdr.frame.size, 1, 127);
  for (std::int64_t y = 0; y < 1024; y += 16)
    for (std::int64_t x = 0; x < 1024; x += 16)
      cdr.grid.set(Index<2>{{x + static_cast<std::int64_t>(rng() % 16), y}},
                   static_cast<std::int32_t>(rng() % 255) - 127);
  const TempDir dir;
  const std::string path = dir.file("big.cedar");
  write_native<2>(path, cdr);
  const RegionRead r = read_region(path, CellBox{{100, 300}, {164, 364}});
  expect_crop(cdr, r.image, Index<2>{{100, 300}}, Index<2>{{164, 364}});
  EXPECT_EQ(r.chunks_read, 4);
  EXPECT_LT(r.bytes_read * 20, r.file_bytes) << r.bytes_read << " of " << r.file_bytes;
}

// ---- corrupt files ------------------------------------------------------------------------------
TEST(NativeV2Malformed, EveryTruncationAndEveryFlippedByteIsRejected) {
  auto rng = rng_for(1760);
  SCOPED_TRACE(seed_note());
  const Cdr<3> cdr = several_chunks(rng);
  const Bytes good = encode_native<3>(cdr);
  ASSERT_TRUE(std::get<Cdr<3>>(decode_native(good, "k.cedar")) == cdr);
  for (std::size_t k = 0; k < good.size(); ++k) {
    const Bytes cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(k));
    try {
      (void)decode_native(cut, "k.cedar");
      ADD_FAILURE() << "a file cut to " << k << " bytes was accepted";
    } catch (const Error& e) {
      ASSERT_EQ(std::string(e.what()).rfind("k.cedar: ", 0), 0u) << e.what();
    }
  }
  // Every byte is covered by a checksum (header, entry, payload) or the zstd frame itself.
  for (std::size_t k = 0; k < good.size(); ++k) {
    Bytes b = good;
    b[k] ^= static_cast<std::byte>(1u << (rng() % 8));
    try {
      (void)decode_native(b, "k.cedar");
      ADD_FAILURE() << "a flipped bit in byte " << k << " was accepted";
    } catch (const Error& e) {
      ASSERT_EQ(std::string(e.what()).rfind("k.cedar: ", 0), 0u) << e.what();
    }
  }
}

TEST(NativeV2Malformed, CraftedIndexes) {
  auto rng = rng_for(1770);
  const Cdr<3> cdr = several_chunks(rng);
  const Bytes good = encode_native<3>(cdr);
  const std::uint64_t chunks = chunks_of(good);
  const Entry e0 = entry_of(good, 0), e2 = entry_of(good, 2), e3 = entry_of(good, 3);
  ASSERT_GT(e0.frame_bytes, 0u);
  ASSERT_GT(e2.frame_bytes, 0u);
  {  // entry 2 pointing at entry 0's frame: an overlap (its own checksum and the index's fine)
    Bytes b = good;
    set_entry(b, 2, {e0.offset, e0.frame_bytes, e0.word, e0.frame_xxh64, 0});
    expect_rejected(
        b, {"index[2]: starts at byte " + std::to_string(e0.offset), "without gaps or overlaps"});
  }
  {  // beyond the end of the file
    Bytes b = good;
    set_entry(b, 3, {good.size() + 10, e3.frame_bytes, e3.word, e3.frame_xxh64, 0});
    expect_rejected(b, {"index[3]: bytes", "lie outside the chunk data"});
  }
  {  // an entry moved to another place: its checksum is seeded with its index
    Bytes b = good;
    std::copy(b.begin() + static_cast<std::ptrdiff_t>(kHeader + 2 * kEntry),
              b.begin() + static_cast<std::ptrdiff_t>(kHeader + 3 * kEntry),
              b.begin() + static_cast<std::ptrdiff_t>(kHeader + 4 * kEntry));
    put(b, kIndexHash, XXH64(b.data() + kHeader, chunks * kEntry, 0), 8);
    reseal_header(b);
    expect_rejected(b, {"index[4]: checksum mismatch", "the index is corrupt"});
  }
  {  // an entry resealed but not the index: the index checksum catches it on a whole read
    Bytes b = good;
    Entry e = entry_of(good, 1);
    ASSERT_EQ(e.frame_bytes, 0u);
    e.word = 7;
    set_entry(b, 1, e, false);
    expect_rejected(b, {"index: checksum mismatch (header.index_xxh64"});
  }
  {  // a uniform value out of range
    Bytes b = good;
    Entry e = entry_of(good, 1);
    e.word = 255;
    set_entry(b, 1, e);
    expect_rejected(b, {"index[1]: the uniform chunk holds the stored value 255", "-127..127"});
  }
  {  // a tiled chunk claiming a huge payload from a small frame
    Bytes b = good;
    Entry e = e0;
    e.word = 0xFFFFFFFFu;
    set_entry(b, 0, e);
    expect_rejected(b, {"index[0]: payload_bytes must be from 1 to 262720"});
  }
  {  // totals that disagree with the chunks
    Bytes b = good;
    put(b, kDenseTiles, get(good, kDenseTiles, 8) - 1, 8);  // within what payload_bytes allows
    reseal_header(b);
    expect_rejected(b, {"header.dense_tiles: the chunks hold"});
  }
  {  // data_bytes against the file
    Bytes b = good;
    b.push_back(std::byte{0});
    expect_rejected(b, {"payload: 1 trailing bytes after the", "header.data_bytes"});
  }
  {  // a frame checksum that differs from the frame
    Bytes b = good;
    Entry e = e2;
    e.frame_xxh64 ^= 1;
    set_entry(b, 2, e);
    expect_rejected(b, {"chunk (2, 0, 0): checksum mismatch (index[2].frame_xxh64"});
  }
  // A region read checks what it reads: the overlap of entry 2 is found by a box on chunk 2.
  {
    Bytes b = good;
    set_entry(b, 2, {e0.offset, e0.frame_bytes, e0.word, e0.frame_xxh64, 0});
    const TempDir dir;
    write_bytes(dir.file("o.cedar"), b);
    EXPECT_THROW((void)read_region(dir.file("o.cedar"), CellBox{{130, 0, 0}, {131, 1, 1}}), Error);
    // A box on chunk 0 alone does not read entry 2 and decodes what it reads correctly.
    const RegionRead r = read_region(dir.file("o.cedar"), CellBox{{0, 0, 0}, {5, 5, 5}});
    expect_crop(cdr, r.image, Index<3>{{0, 0, 0}}, Index<3>{{5, 5, 5}});
  }
}

TEST(NativeV2Malformed, HugeClaimsInATinyFileAllocateLittle) {
  // A version-2 header claiming 2^22 chunks (the limit) in a file of the header alone.
  auto rng = rng_for(1780);
  const Cdr<3> cdr = several_chunks(rng);
  Bytes b = encode_native<3>(cdr);
  b.resize(kHeader);
  put(b, kSize, 64 * 256, 8);
  put(b, kSize + 8, 64 * 256, 8);
  put(b, kSize + 16, 64 * 64, 8);
  put(b, kTiledChunks, 0, 8);
  put(b, kUniformTileValues, 0, 8);
  put(b, kDenseTiles, 0, 8);
  put(b, kDenseCells, 0, 8);
  put(b, kPayloadBytes, 0, 8);
  put(b, kDataBytes, 0, 8);
  reseal_header(b);
  std::string message;
  const std::size_t largest = largest_allocation([&] {
    try {
      (void)decode_native(b, "k.cedar");
    } catch (const Error& e) {
      message = e.what();
    }
  });
  EXPECT_NE(message.find("k.cedar: index: truncated: the 4194304 chunks take 134217728 index "
                         "bytes, the file has 0 after the header"),
            std::string::npos)
      << message;
  EXPECT_LT(largest, std::size_t{1} << 16);
}

TEST(NativeV2Malformed, InfoReadsOnlyTheHeader) {
  auto rng = rng_for(1790);
  const Cdr<3> cdr = several_chunks(rng);
  Bytes b = encode_native<3>(cdr);
  // A corrupt index does not stop info (it reads the header alone), and it says so.
  b[kHeader + 3] ^= std::byte{1};
  const TempDir dir;
  write_bytes(dir.file("i.cedar"), b);
  const NativeInfo info = read_native_info(dir.file("i.cedar"));
  EXPECT_EQ(info.version, 2);
  EXPECT_EQ(info.bytes_read, kHeader);
  EXPECT_EQ(info.index_bytes, 6 * kEntry);
  EXPECT_EQ(info.dense_tiles, cdr.grid.dense_tiles());
  EXPECT_THROW((void)read_native(dir.file("i.cedar")), Error);
}

// Files written by earlier builds still read, and today's writer gives their bytes again: the
// version-2 seeds of the fuzz corpus (fuzz/corpus/native/v2_*.cedar, committed 2026-12-24) —
// every kind, n = 1..4, bits 1 to 17. A change of version 2's bytes fails here (and in the
// outputs manifest); a change of the reader that drops them fails the read.
TEST(NativeV2Compat, CommittedFilesReadAndReencodeToTheirBytes) {
  const fixtures_fs::path dir = fixtures_fs::path(CEDAR_SOURCE_DIR) / "fuzz" / "corpus" / "native";
  int files = 0;
  for (const auto& entry : fixtures_fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("v2_", 0) != 0) continue;
    SCOPED_TRACE(name);
    const Bytes file = read_bytes(entry.path().string());
    ASSERT_EQ(get(file, kVersion, 2), 2u);
    const AnyImage image = read_native(entry.path().string());
    std::visit(
        [&](const auto& im) {
          constexpr int n = image_dimension<std::decay_t<decltype(im)>>;
          EXPECT_TRUE(encode_native<n>(im) == file);
          CellBox all;
          for (int i = 0; i < n; ++i) {
            all.lo.push_back(0);
            all.hi.push_back(im.frame.size[i]);
          }
          EXPECT_TRUE(read_region(entry.path().string(), all).image == image);
        },
        image);
    ++files;
  }
  EXPECT_GE(files, 9);
}

}  // namespace
}  // namespace cedar::test
