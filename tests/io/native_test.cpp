// SPEC §9, DESIGN "Reliability": the native file format (docs/format.md). Round trips for every
// kind, dimension and storage width; the layout checked byte by byte against the document on a
// hand-worked example; every malformed header field and payload rejected with a message naming
// the file and the field, without large allocations; atomic writes; the fuzz seed corpus.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <new>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "cedar/io/native.hpp"
#include "io/native_fixtures.hpp"
#include "support/test_support.hpp"

// ---- allocation probe -------------------------------------------------------------------------
// The global operator new of this test binary records the largest single request while a probe
// is active, so that a test can prove a reader did not allocate what a header merely claims.
// (Not inlined: GCC would otherwise see free() of a pointer from operator new and warn.)
#include "support/allocation_probe.hpp"

namespace cedar::test {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::byte>;

constexpr std::size_t kMiB = std::size_t{1} << 20;
/// This file checks version 1 byte by byte (native_v2_test.cpp checks version 2); the round
/// trips run both.
const NativeWriteOptions kV1{1, {}};

// ---- header offsets, as docs/format.md gives them ----------------------------------------------
constexpr std::size_t kVersion = 10, kKind = 12, kDimension = 13, kBits = 14, kReserved = 15,
                      kSigma = 16, kOrigin = 24, kSize = 56, kSurround = 88, kM = 92, kGamma = 96,
                      kTiledChunks = 104, kUniformTileValues = 112, kDenseTiles = 120,
                      kDenseCells = 128, kPayloadBytes = 136, kCompressedBytes = 144,
                      kPayloadHash = 152, kHeaderHash = 160, kHeader = 168;

void put(Bytes& b, std::size_t at, std::uint64_t x, int bytes) {
  for (int k = 0; k < bytes; ++k)
    b[at + static_cast<std::size_t>(k)] = static_cast<std::byte>((x >> (8 * k)) & 0xFF);
}
void put_f64(Bytes& b, std::size_t at, double x) {
  put(b, at, std::bit_cast<std::uint64_t>(x), 8);
}
std::uint64_t get(const Bytes& b, std::size_t at, int bytes) {
  std::uint64_t x = 0;
  for (int k = bytes - 1; k >= 0; --k)
    x = (x << 8) | std::to_integer<std::uint64_t>(b[at + static_cast<std::size_t>(k)]);
  return x;
}

/// The file with its header checksum (and the payload's, with a new payload) recomputed.
Bytes reseal(const Bytes& file) {
  return detail::native_reseal(file, nullptr);
}
Bytes reseal(const Bytes& file, const Bytes& payload) {
  return detail::native_reseal(file, &payload);
}
Bytes payload_of(const Bytes& file) {
  auto p = detail::native_payload(file, 64 * kMiB);
  if (!p) throw std::runtime_error("no payload");
  return *p;
}

/// Decoding must throw a cedar::Error whose message starts with the source name and contains
/// every one of `parts` (the field, the problem).
void expect_rejected(const Bytes& bytes, const std::vector<std::string>& parts,
                     const std::string& source = "k.cedar") {
  try {
    (void)decode_native(bytes, source);
    ADD_FAILURE() << "accepted; expected an error with: " << ::testing::PrintToString(parts);
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(source + ": ", 0), 0u) << what;
    for (const std::string& part : parts)
      EXPECT_NE(what.find(part), std::string::npos) << "missing \"" << part << "\" in: " << what;
  }
}

std::string error_of(const Bytes& bytes, const std::string& source = "k.cedar") {
  try {
    (void)decode_native(bytes, source);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// ---- round trips --------------------------------------------------------------------------------
template <class Image>
void check_round_trip_version(const Image& image, const TempDir& dir, const std::string& what,
                              int version) {
  SCOPED_TRACE(what + ", version " + std::to_string(version));
  constexpr int n = image_dimension<std::decay_t<decltype(image)>>;
  const NativeWriteOptions options{version, {}};
  const Bytes bytes = encode_native<n>(image, "image", options);
  EXPECT_EQ(encode_native<n>(image, "image", options), bytes)
      << "the same image must give the same bytes";
  EXPECT_EQ(get(bytes, kVersion, 2), static_cast<std::uint64_t>(version));
  const AnyImage any = decode_native(bytes, "memory");
  const Image* back = std::get_if<Image>(&any);
  ASSERT_NE(back, nullptr) << "decoded into another kind or dimension";
  ASSERT_TRUE(*back == image);
  EXPECT_EQ(encode_native<n>(*back, "image", options), bytes);
  EXPECT_EQ(back->grid.dense_tiles(), image.grid.dense_tiles());

  const std::string a = dir.file("a.cedar"), b = dir.file("b.cedar");
  write_native<n>(a, image, options);
  write_native<n>(b, image, options);
  EXPECT_EQ(read_bytes(a), bytes);
  EXPECT_EQ(read_bytes(b), bytes);
  const Image from_file = read_native_as<Image>(a);
  ASSERT_TRUE(from_file == image);

  const NativeInfo info = read_native_info(a);
  EXPECT_EQ(info.kind, Image::kind);
  EXPECT_EQ(info.dimension, n);
  EXPECT_EQ(info.sigma, image.frame.sigma);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(info.size[static_cast<std::size_t>(i)], image.frame.size[i]);
    EXPECT_EQ(info.origin[static_cast<std::size_t>(i)], image.frame.origin[i]);
  }
  EXPECT_EQ(info.surround, image.surround);
  EXPECT_EQ(info.cells, image.frame.cell_count());
  EXPECT_EQ(info.tiles, image.grid.tile_count());
  EXPECT_EQ(info.dense_tiles, image.grid.dense_tiles());
  EXPECT_EQ(info.uniform_tiles, image.grid.uniform_tiles());
  EXPECT_EQ(info.chunks, image.grid.chunk_count());
  EXPECT_EQ(info.version, version);
  EXPECT_EQ(info.file_bytes, bytes.size());
  EXPECT_EQ(info.compressed_bytes + kHeader + info.index_bytes, bytes.size());
  if (version == 1) {
    EXPECT_EQ(info.index_bytes, 0u);
    EXPECT_EQ(info.payload_bytes, payload_of(bytes).size());
  } else {
    EXPECT_EQ(info.index_bytes, 32u * static_cast<std::uint64_t>(image.grid.chunk_count()));
  }
  EXPECT_EQ(dir.listing(), (std::set<std::string>{"a.cedar", "b.cedar"}))
      << "no temporary file may remain";
}

template <class Image>
void check_round_trip(const Image& image, const TempDir& dir, const std::string& what) {
  check_round_trip_version(image, dir, what, 1);
  check_round_trip_version(image, dir, what, 2);
}

template <class T>
class NativeRoundTrip : public ::testing::Test {};
using Dimensions = ::testing::Types<std::integral_constant<int, 1>, std::integral_constant<int, 2>,
                                    std::integral_constant<int, 3>, std::integral_constant<int, 4>>;
TYPED_TEST_SUITE(NativeRoundTrip, Dimensions);

std::size_t images_per_case() {
  return cases(4, 40);
}

TYPED_TEST(NativeRoundTrip, Bir) {
  constexpr int n = TypeParam::value;
  auto rng = rng_for(100 + n);
  SCOPED_TRACE(seed_note());
  const TempDir dir;
  for (std::size_t k = 0; k < images_per_case(); ++k)
    check_round_trip(random_bir<n>(rng), dir, "bir #" + std::to_string(k));
}

TYPED_TEST(NativeRoundTrip, Tir) {
  constexpr int n = TypeParam::value;
  auto rng = rng_for(200 + n);
  SCOPED_TRACE(seed_note());
  const TempDir dir;
  for (std::size_t k = 0; k < images_per_case(); ++k)
    check_round_trip(random_tir<n>(rng), dir, "tir #" + std::to_string(k));
}

TYPED_TEST(NativeRoundTrip, CdrEveryWidth) {
  constexpr int n = TypeParam::value;
  auto rng = rng_for(300 + n);
  SCOPED_TRACE(seed_note());
  const TempDir dir;
  for (const int bits : {2, 3, 4, 8, 9, 16, 17, 32}) {
    for (std::size_t k = 0; k < images_per_case(); ++k) {
      const Cdr<n> image = random_cdr<n>(bits, rng);
      check_round_trip(image, dir,
                       "cdr b=" + std::to_string(bits) + " m=" + std::to_string(image.quant.m) +
                           " #" + std::to_string(k));
    }
  }
}

TYPED_TEST(NativeRoundTrip, UniformAndSingleCellImages) {
  constexpr int n = TypeParam::value;
  const TempDir dir;
  Index<n> one, big;
  for (int i = 0; i < n; ++i) {
    one[i] = 1;
    big[i] = i == 0 ? 1000 : 65;  // several chunks, edge chunks with a single tile row
  }
  for (const Index<n>& size : {one, big}) {
    Cdr<n> cdr;
    cdr.frame = Frame<n>::make(0.5, Vec<n>{}, size);
    cdr.quant = Quant::make(0.125, 127, 8);
    cdr.surround = 127;
    for (const std::int32_t fill : {127, -127, 0}) {
      cdr.grid = Grid<n>(size, 1, fill);
      check_round_trip(cdr, dir, "uniform " + std::to_string(fill));
    }
  }
}

TEST(NativeFormat, EqualImagesGiveEqualBytesWhateverTheirTiling) {
  auto rng = rng_for(400);
  SCOPED_TRACE(seed_note());
  for (int k = 0; k < 5; ++k) {
    const Cdr<2> a = random_cdr<2>(8, rng);
    // The same values, written cell by cell with Grid::set into a grid of another fill.
    Cdr<2> b = a;
    b.grid = Grid<2>(a.frame.size, 4, a.surround == a.quant.m ? -a.quant.m : a.quant.m);
    for (std::int64_t y = 0; y < a.frame.size[1]; ++y) {
      for (std::int64_t x = 0; x < a.frame.size[0]; ++x)
        b.grid.set(Index<2>{{x, y}}, a.grid.get(Index<2>{{x, y}}));
    }
    ASSERT_TRUE(a == b);
    EXPECT_EQ(encode_native<2>(a, "image", kV1), encode_native<2>(b, "image", kV1));
    EXPECT_EQ(encode_native<2>(a), encode_native<2>(b));
  }
}

// ---- the layout, byte by byte
// --------------------------------------------------------------------- docs/format.md, "A worked
// example": a 1-D CDR of 10 cells, m = 5, b = 4.
Cdr<1> worked_example() {
  Cdr<1> cdr;
  cdr.frame = Frame<1>::make(0.5, Vec<1>{{-1.0}}, Index<1>{{10}});
  cdr.quant = Quant::make(0.25, 5, 4);
  cdr.surround = 5;
  cdr.grid = Grid<1>(cdr.frame.size, 1, 5);
  const std::array<std::int32_t, 10> v = {-5, -3, -1, 0, 1, 3, 5, 5, 5, 5};
  for (std::int64_t i = 0; i < 10; ++i) cdr.grid.set(Index<1>{{i}}, v[static_cast<std::size_t>(i)]);
  return cdr;
}

Bytes hex_bytes(const std::vector<int>& v) {
  Bytes b;
  for (const int x : v) b.push_back(static_cast<std::byte>(x));
  return b;
}

TEST(NativeFormat, WorkedExampleMatchesTheDocument) {
  const Bytes file = encode_native<1>(worked_example(), "image", kV1);
  ASSERT_GE(file.size(), kHeader);
  Bytes expected(kPayloadBytes + 8, std::byte{0});
  const std::vector<int> magic = {0x89, 'C', 'E', 'D', 'A', 'R', '\r', '\n', 0x1A, '\n'};
  for (std::size_t k = 0; k < magic.size(); ++k) expected[k] = static_cast<std::byte>(magic[k]);
  put(expected, kVersion, 1, 2);
  put(expected, kKind, 3, 1);
  put(expected, kDimension, 1, 1);
  put(expected, kBits, 4, 1);
  put_f64(expected, kSigma, 0.5);
  put_f64(expected, kOrigin, -1.0);
  put(expected, kSize, 10, 8);
  put(expected, kSurround, 5, 4);
  put(expected, kM, 5, 4);
  put_f64(expected, kGamma, 0.25);
  put(expected, kTiledChunks, 1, 8);
  put(expected, kUniformTileValues, 1, 8);
  put(expected, kDenseTiles, 1, 8);
  put(expected, kDenseCells, 8, 8);
  put(expected, kPayloadBytes, 7, 8);
  EXPECT_EQ(Bytes(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(kPayloadBytes + 8)),
            expected);
  EXPECT_EQ(get(file, kCompressedBytes, 8), file.size() - kHeader);
  // chunk map | (no chunk values) | tile map | tile values | dense cells (u + m at 4 bits, LSB
  // first)
  EXPECT_EQ(payload_of(file), hex_bytes({0x01, 0x01, 0x0A, 0x20, 0x54, 0x86, 0xAA}));
  // The payload checksum is XXH64(payload, seed 0): resealing the same payload changes nothing.
  EXPECT_EQ(reseal(file, payload_of(file)), file);
  // And a standard zstd frame follows the header.
  EXPECT_EQ(get(file, kHeader, 4), 0xFD2FB528u);
  const NativeInfo info = decode_native_info(file, "example");
  EXPECT_EQ(info.payload_bytes, 7u);
  EXPECT_EQ(info.uniform_tiles, 1);
  EXPECT_EQ(info.tiled_chunks, 1);
  EXPECT_EQ(info.uniform_chunks, 0);
}

// ---- malformed payloads (crafted from the worked example)
// ----------------------------------------
TEST(NativeMalformed, PayloadValuesOutOfRange) {
  const Bytes file = encode_native<1>(worked_example(), "image", kV1);
  Bytes p = payload_of(file);
  p[6] = std::byte{0xAB};  // cell 6 stores 11 > 2m = 10
  expect_rejected(reseal(file, p),
                  {"payload: cell (6)", "stored value 11", "outside the cdr range -5..5"});
  p = payload_of(file);
  p[2] = std::byte{0x0F};  // the uniform tile stores 15
  expect_rejected(reseal(file, p), {"payload: tile (1)", "stored value 15"});

  Tir<1> tir;
  tir.frame = Frame<1>::make(1.0, Vec<1>{}, Index<1>{{3}});
  tir.surround = 1;
  tir.grid = Grid<1>(tir.frame.size, 1, 1);
  tir.grid.set(Index<1>{{0}}, -1);
  tir.grid.set(Index<1>{{1}}, 0);
  const Bytes tfile = encode_native<1>(tir, "image", kV1);
  Bytes tp = payload_of(tfile);
  ASSERT_EQ(tp, hex_bytes({0x01, 0x01, 0x24}));
  tp[2] = std::byte{0x34};  // cell 2 stores 3: TIR values are 0..2
  expect_rejected(reseal(tfile, tp), {"payload: cell (2)", "stored value 3", "tir range -1..1"});
}

TEST(NativeMalformed, PayloadNotCanonical) {
  const Bytes file = encode_native<1>(worked_example(), "image", kV1);
  Bytes p = payload_of(file);
  for (std::size_t k = 3; k < 7; ++k) p[k] = std::byte{0xAA};  // the dense tile holds 5 everywhere
  expect_rejected(reseal(file, p),
                  {"payload: tile (0) is stored dense but all its cells hold 5", "one value"});
  // A tiled chunk whose two tiles are both uniform 5.
  Bytes f = file;
  put(f, kUniformTileValues, 2, 8);
  put(f, kDenseTiles, 0, 8);
  put(f, kDenseCells, 0, 8);
  expect_rejected(reseal(f, hex_bytes({0x01, 0x00, 0xAA})),
                  {"payload: chunk (0) is stored tile by tile", "one value"});
}

TEST(NativeMalformed, PayloadStructure) {
  const Bytes file = encode_native<1>(worked_example(), "image", kV1);
  Bytes p = payload_of(file);
  p[1] = std::byte{0x05};  // a padding bit of the tile map
  expect_rejected(reseal(file, p), {"payload: the bits that pad the tile map", "must be 0"});
  p = payload_of(file);
  p[0] = std::byte{0x00};  // the chunk map says uniform, the header says one tiled chunk
  expect_rejected(reseal(file, p),
                  {"payload: more uniform chunks than the 0 that header.tiled_chunks leaves"});
  p = payload_of(file);
  p[1] = std::byte{0x03};  // both tiles dense: more dense tiles than the header lists
  expect_rejected(reseal(file, p), {"payload:", "dense"});
  p = payload_of(file);
  p[1] = std::byte{0x00};  // both tiles uniform
  expect_rejected(reseal(file, p),
                  {"payload: more uniform tiles than header.uniform_tile_values = 1"});
}

// ---- malformed headers
// ---------------------------------------------------------------------------
/// A small valid CDR file of two chunks with dense tiles, and its patched variants.
Bytes base_file() {
  auto rng = rng_for(500);
  Cdr<3> cdr;
  cdr.frame = Frame<3>::make(1.0 / 16, Vec<3>{{1.0, -2.0, 0.5}}, Index<3>{{70, 9, 5}});
  cdr.quant = Quant::make(1.0 / 64, 127, 8);
  cdr.surround = 127;
  fill_random<3>(cdr, 1, {-127, 127}, rng);
  // Whatever the seed: both chunks tiled, each with a dense tile.
  cdr.grid.set(Index<3>{{0, 0, 0}}, -5);
  cdr.grid.set(Index<3>{{1, 0, 0}}, 7);
  cdr.grid.set(Index<3>{{64, 8, 4}}, -9);
  cdr.grid.set(Index<3>{{65, 8, 4}}, 9);
  return encode_native<3>(cdr, "image", kV1);
}

template <class F>
Bytes patched(F&& patch) {
  Bytes b = base_file();
  patch(b);
  return reseal(b);
}

TEST(NativeMalformed, WrongMagic) {
  const Bytes good = base_file();
  for (std::size_t k = 0; k < 10; ++k) {
    Bytes b = good;
    b[k] ^= std::byte{0x20};
    expect_rejected(b, {"header.magic: not a cedar native file"});
  }
  const std::string png = "\x89PNG\r\n\x1a\n\0\0\0\rIHDR";
  Bytes b(png.size());
  std::memcpy(b.data(), png.data(), png.size());
  expect_rejected(b, {"header.magic"});
  expect_rejected(Bytes{}, {"header: truncated: the file has 0 bytes"});
}

TEST(NativeMalformed, WrongVersion) {
  for (const std::uint64_t v : {0u, 3u, 256u, 65535u}) {
    expect_rejected(
        patched([&](Bytes& b) { put(b, kVersion, v, 2); }),
        {"header.version: unsupported version " + std::to_string(v), "reads versions 1 to 2"});
  }
}

TEST(NativeMalformed, KindDimensionReserved) {
  for (const std::uint64_t k : {0u, 4u, 255u}) {
    expect_rejected(patched([&](Bytes& b) { put(b, kKind, k, 1); }),
                    {"header.kind: must be 1 (bir), 2 (tir) or 3 (cdr), got " + std::to_string(k)});
  }
  for (const std::uint64_t n : {0u, 5u, 200u}) {
    expect_rejected(patched([&](Bytes& b) { put(b, kDimension, n, 1); }),
                    {"header.dimension: must be from 1 to 4, got " + std::to_string(n)});
  }
  // n = 2 in a file of a 3-D image: size[2] is then a non-zero unused slot.
  expect_rejected(patched([&](Bytes& b) { put(b, kDimension, 2, 1); }),
                  {"header.origin[2]: must be 0"});
  expect_rejected(patched([&](Bytes& b) { put(b, kReserved, 1, 1); }),
                  {"header.reserved: must be 0, got 1"});
  expect_rejected(patched([&](Bytes& b) { put(b, kSize + 24, 7, 8); }),
                  {"header.size[3]: must be 0 beyond the dimension 3, got 7"});
  expect_rejected(patched([&](Bytes& b) { put_f64(b, kOrigin + 24, -0.0); }),
                  {"header.origin[3]: must be 0"});
  // BIR and TIR have their own widths, and no γ or m.
  expect_rejected(patched([&](Bytes& b) { put(b, kKind, 1, 1); }),
                  {"header.bits: must be 1 for a bir, got 8"});
  expect_rejected(patched([&](Bytes& b) { put(b, kKind, 2, 1); }),
                  {"header.bits: must be 2 for a tir, got 8"});
  expect_rejected(patched([&](Bytes& b) {
                    put(b, kKind, 1, 1);
                    put(b, kBits, 1, 1);
                  }),
                  {"header.m: must be 0 for a bir, got 127"});
  expect_rejected(patched([&](Bytes& b) {
                    put(b, kKind, 2, 1);
                    put(b, kBits, 2, 1);
                    put(b, kM, 0, 4);
                  }),
                  {"header.gamma: must be 0 for a tir, got 0.015625"});
}

TEST(NativeMalformed, BitsOutsideTheRange) {
  for (const std::uint64_t bits : {0u, 1u, 33u, 64u, 255u}) {
    expect_rejected(patched([&](Bytes& b) { put(b, kBits, bits, 1); }),
                    {"header.bits: must be from 2 to 32 for a cdr, got " + std::to_string(bits)});
  }
  // 7 bits cannot hold -127..127.
  expect_rejected(patched([&](Bytes& b) { put(b, kBits, 7, 1); }),
                  {"header.bits:", "cannot hold -m..m for m = 127"});
}

TEST(NativeMalformed, SigmaAndGamma) {
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               inf = std::numeric_limits<double>::infinity();
  // The message of the issue, verbatim.
  EXPECT_EQ(error_of(patched([&](Bytes& b) { put_f64(b, kSigma, nan); })),
            "k.cedar: header.sigma: must be a finite number > 0, got nan");
  for (const double s : {-nan, -1.0, -0.0, 0.0, inf, -inf}) {
    expect_rejected(patched([&](Bytes& b) { put_f64(b, kSigma, s); }),
                    {"header.sigma: must be a finite number > 0"});
  }
  for (const double g : {nan, -nan, -0.5, 0.0, inf}) {
    expect_rejected(patched([&](Bytes& b) { put_f64(b, kGamma, g); }),
                    {"header.gamma: must be a finite number > 0"});
  }
  expect_rejected(patched([&](Bytes& b) { put_f64(b, kGamma, 1e308); }),
                  {"header.gamma: gamma * m overflows"});
  expect_rejected(patched([&](Bytes& b) { put_f64(b, kOrigin + 8, nan); }),
                  {"header.origin[1]: must be finite"});
  expect_rejected(patched([&](Bytes& b) { put_f64(b, kSigma, 1e307); }),
                  {"header.size[0]: the domain's far corner overflows"});
}

TEST(NativeMalformed, MAndSurround) {
  for (const std::uint64_t m : {0u, 0xFFFFFFFFu, 0x80000000u}) {
    expect_rejected(patched([&](Bytes& b) { put(b, kM, m, 4); }),
                    {"header.m: must be from 1 to 2147483647"});
  }
  for (const std::uint64_t v : {0u, 126u, 128u, 0xFFFFFF80u}) {
    expect_rejected(patched([&](Bytes& b) { put(b, kSurround, v, 4); }),
                    {"header.surround: must be -m or +m for a cdr (-127 or 127)"});
  }
  // -127 is a valid surround: the header passes, and the file decodes (the surround is a field).
  EXPECT_NO_THROW((void)decode_native_info(
      patched([&](Bytes& b) { put(b, kSurround, 0xFFFFFF81u, 4); }), "k.cedar"));
}

TEST(NativeMalformed, SizeOverflowsOrExceedsTheLimits) {
  const std::uint64_t axis = std::uint64_t{1} << 31;
  const auto sizes = [](std::uint64_t a, std::uint64_t b, std::uint64_t c) {
    return [=](Bytes& f) {
      put(f, kSize, a, 8);
      put(f, kSize + 8, b, 8);
      put(f, kSize + 16, c, 8);
    };
  };
  expect_rejected(patched(sizes(0, 9, 5)), {"header.size[0]: must be from 1 to 2147483648, got 0"});
  expect_rejected(patched(sizes(70, axis + 1, 5)),
                  {"header.size[1]: must be from 1 to 2147483648, got 2147483649"});
  expect_rejected(patched(sizes(~std::uint64_t{0}, 9, 5)),
                  {"header.size[0]:", "got 18446744073709551615"});
  expect_rejected(patched(sizes(std::uint64_t{1} << 63, 9, 5)), {"header.size[0]:"});
  // 2^93 cells: the product overflows 64 bits.
  expect_rejected(patched(sizes(axis, axis, axis)), {"header.size: more than 1099511627776 cells"});
  // 2^40 + 2^20 cells: no overflow, but beyond kMaxCells.
  expect_rejected(patched(sizes(std::uint64_t{1} << 20, (std::uint64_t{1} << 20) + 1, 1)),
                  {"header.size: more than"});
  // Inside the limits but not what the counts describe.
  expect_rejected(patched(sizes(7, 9, 5)), {"header.tiled_chunks: must be at most 1"});
}

TEST(NativeMalformed, Counts) {
  const Bytes good = base_file();
  const auto tiled = get(good, kTiledChunks, 8), uniform = get(good, kUniformTileValues, 8),
             dense = get(good, kDenseTiles, 8), cells = get(good, kDenseCells, 8),
             payload = get(good, kPayloadBytes, 8);
  ASSERT_GT(dense, 0u);
  expect_rejected(patched([&](Bytes& b) { put(b, kTiledChunks, 3, 8); }),
                  {"header.tiled_chunks: must be at most 2 (the chunks of the grid), got 3"});
  expect_rejected(patched([&](Bytes& b) { put(b, kTiledChunks, ~std::uint64_t{0}, 8); }),
                  {"header.tiled_chunks"});
  expect_rejected(patched([&](Bytes& b) { put(b, kUniformTileValues, ~std::uint64_t{0}, 8); }),
                  {"header.uniform_tile_values: must be at most"});
  expect_rejected(patched([&](Bytes& b) { put(b, kDenseTiles, std::uint64_t{1} << 62, 8); }),
                  {"header.dense_tiles: must be at most"});
  expect_rejected(patched([&](Bytes& b) { put(b, kUniformTileValues, uniform + 1, 8); }),
                  {"header.uniform_tile_values:", "tiled chunks"});
  expect_rejected(patched([&](Bytes& b) { put(b, kDenseCells, cells + 1000000, 8); }),
                  {"header.dense_cells:"});
  expect_rejected(patched([&](Bytes& b) { put(b, kDenseCells, 2 * dense - 1, 8); }),
                  {"header.dense_cells:"});
  expect_rejected(patched([&](Bytes& b) { put(b, kPayloadBytes, payload + 1, 8); }),
                  {"header.payload_bytes: must be " + std::to_string(payload)});
  // Consistent counts (one chunk fewer tiled, one chunk value more) that the payload does not
  // match.
  ASSERT_EQ(tiled, 2u);
  expect_rejected(patched([&](Bytes& b) {
                    put(b, kTiledChunks, tiled - 1, 8);
                    put(b, kPayloadBytes, payload + 1, 8);
                  }),
                  {"payload: the zstd frame declares " + std::to_string(payload) + " bytes"});
}

TEST(NativeMalformed, Checksums) {
  const Bytes good = base_file();
  Bytes b = good;
  put_f64(b, kOrigin, 3.0);  // a valid value, but not what the checksum covers
  expect_rejected(b, {"header.header_xxh64: checksum mismatch", "the header is corrupt"});
  b = good;
  b[kHeaderHash] ^= std::byte{1};
  expect_rejected(b, {"header.header_xxh64: checksum mismatch"});
  b = good;
  put(b, kPayloadHash, get(good, kPayloadHash, 8) ^ 1, 8);
  expect_rejected(reseal(b), {"payload: checksum mismatch", "the file is corrupt"});
}

TEST(NativeMalformed, FlippedPayloadByte) {
  auto rng = rng_for(600);
  SCOPED_TRACE(seed_note());
  // Incompressible values: zstd stores them as they are, so a flipped byte reaches the checksum.
  Cdr<3> cdr;
  cdr.frame = Frame<3>::make(1.0, Vec<3>{}, Index<3>{{40, 40, 40}});
  cdr.quant = Quant::make(1.0, 127, 8);
  cdr.surround = 127;
  cdr.grid = Grid<3>(cdr.frame.size, 1, 127);
  std::array<std::int32_t, 512> v;
  std::array<std::uint8_t, 512> mask;
  auto builder = cdr.grid.chunk_builder(127);
  for (int tile = 0; tile < 512; ++tile) {
    cdr.grid.in_grid_mask(Index<3>{}, tile, mask);
    for (auto& x : v) x = static_cast<std::int32_t>(rng() % 255) - 127;
    builder.set_values(tile, v, mask);
  }
  cdr.grid.set_chunk(Index<3>{}, std::move(builder));
  const Bytes good = encode_native<3>(cdr, "image", kV1);
  Bytes b = good;
  b[kHeader + (good.size() - kHeader) / 2] ^= std::byte{0x10};
  expect_rejected(b, {"payload: checksum mismatch"});
  // Anywhere in the frame: rejected (zstd, sizes or checksum), or harmless (the same image).
  int rejected = 0;
  for (int k = 0; k < 200; ++k) {
    b = good;
    b[kHeader + rng() % (good.size() - kHeader)] ^= static_cast<std::byte>(1 + rng() % 255);
    try {
      const AnyImage any = decode_native(b, "k.cedar");
      EXPECT_TRUE(std::get<Cdr<3>>(any) == cdr);
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("k.cedar: payload: ", 0), 0u) << e.what();
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 190);
}

TEST(NativeMalformed, TruncatedAtEveryHeaderByte) {
  const Bytes good = base_file();
  for (std::size_t k = 0; k < kHeader; ++k) {
    SCOPED_TRACE(k);
    expect_rejected(Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(k)),
                    {"header: truncated: the file has " + std::to_string(k) + " bytes, a ",
                     k < 12 ? "header has 168" : "version-1 header has 168"});
  }
}

TEST(NativeMalformed, TruncatedInThePayload) {
  auto rng = rng_for(700);
  SCOPED_TRACE(seed_note());
  const Bytes good = base_file();
  const std::size_t frame = good.size() - kHeader;
  std::set<std::size_t> cuts = {0, 1, frame - 1};
  while (cuts.size() < 60) cuts.insert(rng() % frame);
  for (const std::size_t cut : cuts) {
    SCOPED_TRACE(cut);
    expect_rejected(Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(kHeader + cut)),
                    {"payload: truncated: header.compressed_bytes says " + std::to_string(frame) +
                     " bytes, the file has " + std::to_string(cut) + " after the header"});
  }
  // The same through a file: the message names the path.
  const TempDir dir;
  const std::string path = dir.file("cut.cedar");
  write_bytes(path, Bytes(good.begin(), good.end() - 5));
  EXPECT_THROW(
      {
        try {
          (void)read_native(path);
        } catch (const Error& e) {
          EXPECT_EQ(std::string(e.what()).rfind(path + ": payload: truncated", 0), 0u) << e.what();
          throw;
        }
      },
      Error);
  EXPECT_THROW((void)read_native_info(path), Error);
}

TEST(NativeMalformed, TrailingBytesAndSizes) {
  Bytes b = base_file();
  b.push_back(std::byte{0});
  expect_rejected(b, {"payload: 1 trailing bytes after the"});
  expect_rejected(
      patched([&](Bytes& f) { put(f, kCompressedBytes, get(f, kCompressedBytes, 8) - 3, 8); }),
      {"payload: 3 trailing bytes", "header.compressed_bytes"});
  expect_rejected(patched([&](Bytes& f) { put(f, kCompressedBytes, std::uint64_t{1} << 62, 8); }),
                  {"payload: truncated"});
  // A payload that is not a zstd frame, or a zstd frame of another size.
  Bytes g = base_file();
  g[kHeader] ^= std::byte{0xFF};
  expect_rejected(g, {"payload: not a zstd frame"});
  const Bytes file = encode_native<1>(worked_example(), "image", kV1);
  Bytes wrong = reseal(file, hex_bytes({0x01, 0x01, 0x0A, 0x20, 0x54, 0x86, 0xAA, 0x00}));
  put(wrong, kPayloadBytes, 7, 8);
  expect_rejected(reseal(wrong),
                  {"payload: the zstd frame declares 8 bytes, header.payload_bytes says 7"});
}

// ---- no large allocation from a claim
// --------------------------------------------------------------
TEST(NativeMalformed, HugeClaimsInATinyFileAllocateLittle) {
  // The probe works: a real large request is seen.
  const std::size_t probe = largest_allocation([] {
    void* p = ::operator new(100 * kMiB);
    ::operator delete(p);
  });
  ASSERT_GE(probe, 100 * kMiB) << "the operator new replacement is not in effect";

  const Bytes good =
      encode_native<1>(worked_example(), "image", kV1);  // a 3-D header is patched from it
  const auto claim = [&](std::uint64_t a, std::uint64_t b, std::uint64_t c, bool consistent) {
    Bytes f = good;
    put(f, kDimension, 3, 1);
    put(f, kSize, a, 8);
    put(f, kSize + 8, b, 8);
    put(f, kSize + 16, c, 8);
    if (consistent) {  // all chunks uniform: the counts and the payload size they imply
      const std::uint64_t chunks = ((a + 63) / 64) * ((b + 63) / 64) * ((c + 63) / 64);
      put(f, kTiledChunks, 0, 8);
      put(f, kUniformTileValues, 0, 8);
      put(f, kDenseTiles, 0, 8);
      put(f, kDenseCells, 0, 8);
      put(f, kPayloadBytes, (chunks + 7) / 8 + (chunks * 4 + 7) / 8, 8);
    }
    return reseal(f);
  };
  const TempDir dir;
  struct Case {
    Bytes file;
    std::string message;
  };
  const std::vector<Case> cases_ = {
      // 2^41 cells: beyond kMaxCells.
      {claim(std::uint64_t{1} << 14, std::uint64_t{1} << 14, std::uint64_t{1} << 13, false),
       "header.size: more than"},
      // 2^40 cells exactly (the limit), counts inconsistent with them.
      {claim(std::uint64_t{1} << 14, std::uint64_t{1} << 13, std::uint64_t{1} << 13, false),
       "header.payload_bytes: must be"},
      // 2^40 cells, consistent counts: 2^22 uniform chunks need a 2.5 MiB payload, which no
      // zstd frame of this file's size can hold.
      {claim(std::uint64_t{1} << 14, std::uint64_t{1} << 13, std::uint64_t{1} << 13, true),
       "cannot come from a zstd frame of"},
  };
  for (const Case& c : cases_) {
    SCOPED_TRACE(c.message);
    ASSERT_LT(c.file.size(), 4096u);
    const std::size_t largest = largest_allocation([&] { expect_rejected(c.file, {c.message}); });
    EXPECT_LT(largest, 64 * kMiB);
    const std::string path = dir.file("huge.cedar");
    write_bytes(path, c.file);
    const std::size_t from_file = largest_allocation([&] {
      EXPECT_THROW((void)read_native(path), Error);
      EXPECT_THROW((void)read_native_info(path), Error);
    });
    EXPECT_LT(from_file, 64 * kMiB);
  }
}

// ---- files
// -----------------------------------------------------------------------------------------
TEST(NativeFiles, NoPartialFileInAMissingDirectory) {
  const TempDir dir;
  const std::string path = dir.file("missing/k.cedar");
  try {
    write_native<1>(path, worked_example());
    FAIL() << "wrote into a missing directory";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": cannot write: cannot create a temporary file in ", 0), 0u)
        << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
  EXPECT_TRUE(dir.listing().empty());
}

TEST(NativeFiles, NoPartialFileInAReadOnlyDirectory) {
  const TempDir dir;
  const std::string path = dir.file("k.cedar");
  const auto attempt = [&]() -> std::string {
    try {
      write_native<1>(path, worked_example());
      return "wrote it";
    } catch (const Error& e) {
      return e.what();
    }
  };
  fs::permissions(dir.path(), fs::perms::owner_read | fs::perms::owner_exec |
                                  fs::perms::group_read | fs::perms::group_exec |
                                  fs::perms::others_read | fs::perms::others_exec);
  std::string message;
  if (::access(dir.path().c_str(), W_OK) != 0) {
    message = attempt();
  } else {
    // Root ignores permissions: try as the unprivileged user 65534 ("nobody") in a child.
    int out[2];
    ASSERT_EQ(::pipe(out), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(out[0]);
      if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(3);
      const std::string m = attempt();
      const bool ok = ::write(out[1], m.data(), m.size()) == static_cast<ssize_t>(m.size());
      ::_exit(ok ? 0 : 4);
    }
    ::close(out[1]);
    char buf[512];
    for (ssize_t r; (r = ::read(out[0], buf, sizeof buf)) > 0;)
      message.append(buf, static_cast<std::size_t>(r));
    ::close(out[0]);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
  }
  EXPECT_EQ(message.rfind(path + ": cannot write: cannot create a temporary file in ", 0), 0u)
      << message;
  EXPECT_NE(message.find("Permission denied"), std::string::npos) << message;
  fs::permissions(dir.path(), fs::perms::owner_all);
  EXPECT_TRUE(dir.listing().empty());
}

TEST(NativeFiles, FailedRenameRemovesTheTemporaryFile) {
  // The target is a non-empty directory: the temporary file is written and synced, then the
  // rename fails, and the temporary file must go.
  const TempDir dir;
  const std::string path = dir.file("k.cedar");
  fs::create_directories(dir.path() / "k.cedar" / "inside");
  try {
    write_native<1>(path, worked_example());
    FAIL() << "renamed over a directory";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": cannot write: renaming ", 0), 0u) << what;
  }
  EXPECT_EQ(dir.listing(), std::set<std::string>{"k.cedar"});
  EXPECT_TRUE(fs::is_directory(path));
}

TEST(NativeFiles, ReplacesAnExistingFileAndKeepsItOnAnInvalidImage) {
  const TempDir dir;
  const std::string path = dir.file("k.cedar");
  write_bytes(path, hex_bytes({1, 2, 3}));
  write_native<1>(path, worked_example());
  EXPECT_TRUE(std::get<Cdr<1>>(read_native(path)) == worked_example());
  const Bytes before = read_bytes(path);
  // Invalid images are refused before any file is touched.
  Cdr<1> bad = worked_example();
  bad.grid.set(Index<1>{{3}}, 6);
  try {
    write_native<1>(path, bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": image: cell (3) holds 6, outside the cdr range -5..5");
  }
  bad = worked_example();
  bad.surround = 4;
  EXPECT_THROW(write_native<1>(path, bad), Error);
  bad = worked_example();
  bad.quant.bits = 3;
  try {
    write_native<1>(path, bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": image.quant.bits:"), std::string::npos)
        << e.what();
  }
  Bir<2> bir;
  bir.frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{3, 3}});
  bir.grid = Grid<2>(bir.frame.size, 1, 2);
  EXPECT_THROW(write_native<2>(path, bir), Error);
  bir.grid = Grid<2>(Index<2>{{3, 4}}, 1, 0);
  EXPECT_THROW(write_native<2>(path, bir), Error);
  EXPECT_EQ(read_bytes(path), before);
  EXPECT_EQ(dir.listing(), std::set<std::string>{"k.cedar"});
}

TEST(NativeFiles, ReadErrorsNameThePath) {
  const TempDir dir;
  const std::string missing = dir.file("none.cedar");
  try {
    (void)read_native(missing);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": cannot open: No such file or directory");
  }
  try {
    (void)read_native(dir.path().string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  const std::string path = dir.file("k.cedar");
  write_native<1>(path, worked_example());
  try {
    (void)read_native_as<Bir<3>>(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": header.kind: holds a cdr of dimension 1, expected a bir of dimension 3");
  }
}

// ---- the fuzz seed corpus
// --------------------------------------------------------------------------- fuzz/corpus/native/
// holds a few tiny valid files of every kind, made by corpus_images() below
// (CEDAR_WRITE_NATIVE_CORPUS=1 rewrites them). Without it, this test checks that every committed
// file is small and decodes to an image that encodes back to the same image: old files stay
// readable. (The exact bytes of the format are pinned by the worked example above.)
std::vector<std::pair<std::string, AnyImage>> corpus_images() {
  std::vector<std::pair<std::string, AnyImage>> out;
  std::mt19937_64 rng(0xC0DE);  // fixed, whatever CEDAR_TEST_SEED says: the files are committed
  const auto small = [&](auto image, const char* name) {
    out.emplace_back(name, std::move(image));
  };
  {
    Bir<2> b;
    b.frame = Frame<2>::make(0.25, Vec<2>{{-1.0, 2.0}}, Index<2>{{21, 13}});
    b.surround = 0;
    fill_random<2>(b, 1, {0, 1}, rng);
    small(b, "bir2.cedar");
  }
  {
    Bir<1> b;
    b.frame = Frame<1>::make(1.0, Vec<1>{}, Index<1>{{70}});
    b.surround = 1;
    fill_random<1>(b, 1, {0, 1}, rng);
    small(b, "bir1.cedar");
  }
  {
    Tir<3> t;
    t.frame = Frame<3>::make(0.5, Vec<3>{{0.0, 0.0, 0.0}}, Index<3>{{9, 10, 3}});
    t.surround = 1;
    fill_random<3>(t, 1, {-1, 1}, rng);
    small(t, "tir3.cedar");
  }
  {
    Tir<4> t;
    t.frame = Frame<4>::make(2.0, Vec<4>{{1, 2, 3, 4}}, Index<4>{{3, 2, 9, 2}});
    t.surround = -1;
    fill_random<4>(t, 1, {-1, 1}, rng);
    small(t, "tir4.cedar");
  }
  small(worked_example(), "cdr1_example.cedar");
  {
    Cdr<2> c;
    c.frame = Frame<2>::make(1.0 / 16, Vec<2>{}, Index<2>{{17, 11}});
    c.quant = Quant::make(1.0 / 127 / 8, 127, 8);
    c.surround = 127;
    fill_random<2>(c, 1, {-127, 127}, rng);
    small(c, "cdr2_b8.cedar");
  }
  {
    Cdr<3> c;
    c.frame = Frame<3>::make(0.1, Vec<3>{{-0.5, 0.5, 0.0}}, Index<3>{{6, 5, 4}});
    c.quant = Quant::make(0.01, 3, 3);
    c.surround = -3;
    fill_random<3>(c, 1, {-3, 3}, rng);
    small(c, "cdr3_b3.cedar");
  }
  {
    Cdr<2> c;
    c.frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{9, 2}});
    c.quant = Quant::make(0.5, 65535, 17);
    c.surround = -65535;
    fill_random<2>(c, 4, {-65535, 65535}, rng);
    small(c, "cdr2_b17.cedar");
  }
  {
    Cdr<3> c;  // uniform: one chunk value
    c.frame = Frame<3>::make(1.0, Vec<3>{}, Index<3>{{100, 100, 100}});
    c.quant = Quant::make(0.5, 127, 8);
    c.surround = 127;
    c.grid = Grid<3>(c.frame.size, 1, -127);
    small(c, "cdr3_uniform.cedar");
  }
  return out;
}

TEST(NativeCorpus, SeedFilesAreValid) {
  const fs::path dir = fs::path(CEDAR_SOURCE_DIR) / "fuzz" / "corpus" / "native";
  const char* write = std::getenv("CEDAR_WRITE_NATIVE_CORPUS");
  if (write && std::string(write) == "1") {
    fs::create_directories(dir);
    for (const auto& [name, image] : corpus_images()) {
      // The version-1 seeds under their names, the same images in version 2 as v2_<name>.
      for (const int version : {1, 2}) {
        const std::string path = (dir / (version == 1 ? name : "v2_" + name)).string();
        std::visit(
            [&](const auto& im) {
              write_native<image_dimension<std::decay_t<decltype(im)>>>(path, im, {version, {}});
            },
            image);
        EXPECT_TRUE(read_native(path) == image) << name;
      }
    }
  }
  std::set<std::string> kinds;
  std::set<int> versions;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string path = entry.path().string();
    SCOPED_TRACE(path);
    EXPECT_LT(fs::file_size(path), 4096u);
    versions.insert(read_native_info(path).version);
    const AnyImage image = read_native(path);
    std::visit(
        [&](const auto& im) {
          constexpr int n = image_dimension<std::decay_t<decltype(im)>>;
          EXPECT_TRUE(decode_native(encode_native<n>(im), "again") == image);
          kinds.insert(image_kind_name(im.kind));
        },
        image);
  }
  EXPECT_EQ(kinds, (std::set<std::string>{"bir", "tir", "cdr"}));
  EXPECT_EQ(versions, (std::set<int>{1, 2}));
}

}  // namespace
}  // namespace cedar::test
