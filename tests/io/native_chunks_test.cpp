// src/io/native_chunks.hpp: version-2 chunks encoded apart and assembled elsewhere (cedar-mpi).
// The oracle is the in-memory writer (encode_native): a file assembled by ChunkFileWriter from
// chunks that "ranks" encoded on their own — each from an image holding only its own chunks (the
// others at the surround), with its own thread count — is byte for byte encode_native's file of
// the whole image, for every kind, n = 1..4 and P = 1..4. check_encoded refuses every chunk that
// is not what an encoder makes (flipped frame bytes, wrong sizes, values and counts).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "cedar/error.hpp"
#include "cedar/io/native.hpp"
#include "core/index.hpp"
#include "io/native_chunks.hpp"
#include "io/native_fixtures.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using native_detail::ChunkFileWriter;
using native_detail::EncodedChunk;

/// `image` with every chunk k whose k mod P ≠ r set to the surround: what rank r rasterises.
template <class Image>
Image ranks_share(const Image& image, int r, int P) {
  constexpr int n = image_dimension<Image>;
  Image part = image;
  const Grid<n>& g = image.grid;
  for (std::int64_t k = 0; k < g.chunk_count(); ++k) {
    if (k % P == r) continue;
    part.grid.set_chunk(detail::unlinear<n>(k, g.chunk_counts()), g.chunk_builder(image.surround));
  }
  return part;
}

/// Assembles `image`'s file from chunks encoded by P "ranks", and checks it against
/// encode_native. Returns the number of tiled chunks (so that the test cannot pass on uniform
/// images alone).
template <class Image>
std::int64_t assemble(const Image& image, int P, const TempDir& dir, std::mt19937_64& rng) {
  constexpr int n = image_dimension<Image>;
  const Bytes want = encode_native<n>(image);
  std::vector<std::vector<EncodedChunk>> by_rank(static_cast<std::size_t>(P));
  for (int r = 0; r < P; ++r) {
    std::vector<std::int64_t> ks;
    for (std::int64_t k = r; k < image.grid.chunk_count(); k += P) ks.push_back(k);
    Exec exec;
    exec.threads = 1 + static_cast<int>(rng() % 3);
    by_rank[static_cast<std::size_t>(r)] =
        native_detail::encode_chunks(ranks_share(image, r, P), ks, exec, "part");
  }
  const std::string path = dir.file("assembled.cedar");
  std::int64_t tiled = 0;
  {
    ChunkFileWriter<Image> writer(path, image);
    EXPECT_EQ(writer.chunks(), image.grid.chunk_count());
    for (std::int64_t k = 0; k < image.grid.chunk_count(); ++k) {
      const EncodedChunk& c =
          by_rank[static_cast<std::size_t>(k % P)][static_cast<std::size_t>(k / P)];
      tiled += !c.uniform;
      writer.add(c);
    }
    writer.finish();
  }
  EXPECT_TRUE(read_bytes(path) == want) << "P = " << P;
  const auto identity = native_detail::identity_of(image, "model");
  EXPECT_TRUE(std::equal(identity.begin(), identity.end(), want.begin()));
  return tiled;
}

template <int n>
void assembled_files_are_encode_natives(std::uint64_t salt) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  TempDir dir;
  std::int64_t tiled = 0;
  for (int round = 0; round < 4; ++round) {
    const int P = 1 + round;
    tiled += assemble(random_bir<n>(rng), P, dir, rng);
    tiled += assemble(random_tir<n>(rng), P, dir, rng);
    const int bits = std::array<int, 4>{2, 8, 13, 24}[static_cast<std::size_t>(rng() % 4)];
    tiled += assemble(random_cdr<n>(bits, rng), P, dir, rng);
  }
  EXPECT_GT(tiled, 0);
}

TEST(NativeChunks, AssembledFilesAreEncodeNatives1D) {
  assembled_files_are_encode_natives<1>(1);
}
TEST(NativeChunks, AssembledFilesAreEncodeNatives2D) {
  assembled_files_are_encode_natives<2>(2);
}
TEST(NativeChunks, AssembledFilesAreEncodeNatives3D) {
  assembled_files_are_encode_natives<3>(3);
}
TEST(NativeChunks, AssembledFilesAreEncodeNatives4D) {
  assembled_files_are_encode_natives<4>(4);
}

std::string check_error(const EncodedChunk& c, int n, int bits, std::uint64_t levels) {
  try {
    native_detail::check_encoded(c, 5, n, bits, levels);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A 2-D CDR (m = 7, 4 bits) of 70 x 9 cells: chunk 0 tiled, chunk 1 uniform at the surround.
Cdr<2> sample() {
  Cdr<2> im;
  im.frame = Frame<2>::make(0.5, {0.0, 0.0}, {70, 9});
  im.quant = Quant::make(0.25, 7, 4);
  im.surround = -7;
  im.grid = Grid<2>({70, 9}, 1, -7);
  for (std::int64_t x = 0; x < 8; ++x) im.grid.set({x, 0}, static_cast<std::int32_t>(x % 3));
  return im;
}

TEST(NativeChunks, CheckEncodedRefusesWhatNoEncoderMakes) {
  const Cdr<2> im = sample();
  const std::vector<std::int64_t> ks = {0, 1};
  const std::vector<EncodedChunk> c = native_detail::encode_chunks(im, ks, {}, "s");
  ASSERT_FALSE(c[0].uniform);
  ASSERT_TRUE(c[1].uniform);
  ASSERT_EQ(check_error(c[0], 2, 4, 15), "");
  ASSERT_EQ(check_error(c[1], 2, 4, 15), "");
  // Every flipped byte of the frame: the checksum.
  for (std::size_t at = 0; at < c[0].frame.size(); ++at) {
    EncodedChunk x = c[0];
    x.frame[at] ^= std::byte{0x10};
    EXPECT_NE(check_error(x, 2, 4, 15).find("chunk 5: checksum mismatch"), std::string::npos)
        << "byte " << at;
  }
  const auto with = [&](auto change) {
    EncodedChunk x = c[0];
    change(x);
    return check_error(x, 2, 4, 15);
  };
  EXPECT_NE(with([](EncodedChunk& x) { ++x.payload_bytes; }).find("does not declare"),
            std::string::npos);
  EXPECT_NE(with([](EncodedChunk& x) { x.payload_bytes = 0; }).find("payload_bytes 0"),
            std::string::npos);
  EXPECT_NE(with([](EncodedChunk& x) { x.frame.clear(); }).find("its frame has 0 bytes"),
            std::string::npos);
  EXPECT_NE(with([](EncodedChunk& x) { x.dense_cells = 1; }).find("no chunk has"),
            std::string::npos);
  EXPECT_NE(with([](EncodedChunk& x) { x.uniform_tiles = 100; }).find("no chunk has"),
            std::string::npos);
  EXPECT_NE(with([](EncodedChunk& x) {
              x.dense_tiles = 0;
              x.dense_cells = 0;
              x.uniform_tiles = 1;
            }).find("no chunk has"),
            std::string::npos);
  // A chunk of a larger dimension or width does not fit.
  const std::string one_d = check_error(c[0], 1, 4, 15);
  EXPECT_TRUE(one_d.find("is not the payload of a chunk") != std::string::npos ||
              one_d.find("no chunk has") != std::string::npos)
      << one_d;
  EncodedChunk u = c[1];
  u.stored = 15;
  EXPECT_NE(check_error(u, 2, 4, 15).find("stored value 15, outside 0..14"), std::string::npos);
  u = c[1];
  u.dense_tiles = 1;
  EXPECT_NE(check_error(u, 2, 4, 15).find("a uniform chunk has no frame"), std::string::npos);
}

TEST(NativeChunks, WriterRefusesWrongChunksAndLeavesNoFileUnfinished) {
  const Cdr<2> im = sample();
  const std::vector<std::int64_t> ks = {0, 1};
  const std::vector<EncodedChunk> c = native_detail::encode_chunks(im, ks, {}, "s");
  TempDir dir;
  const std::string path = dir.file("w.cedar");
  {
    ChunkFileWriter<Cdr<2>> w(path, im);
    EncodedChunk bad = c[0];
    bad.frame_xxh64 ^= 1;
    try {
      w.add(bad);
      ADD_FAILURE() << "a corrupt chunk was written";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": cannot write: chunk 0: checksum mismatch"),
                std::string::npos)
          << e.what();
    }
    w.add(c[0]);
    EXPECT_THROW(w.finish(), Error);  // chunk 1 is missing
  }
  EXPECT_TRUE(dir.listing().empty());  // no file, no temporary
  {
    ChunkFileWriter<Cdr<2>> w(path, im);
    w.add(c[0]);
    w.add(c[1]);
    EXPECT_THROW(w.add(c[1]), Error);  // more chunks than the grid's
    w.finish();
  }
  EXPECT_TRUE(read_bytes(path) == encode_native<2>(im));
  // The file reads back as the image (and a copy of it, written by the fixtures, too).
  write_bytes(dir.file("copy.cedar"), read_bytes(path));
  EXPECT_TRUE(std::get<Cdr<2>>(read_native(dir.file("copy.cedar"))).grid == im.grid);
  // encode_chunks refuses chunks beyond the grid and values out of range, as write_native does.
  const std::vector<std::int64_t> beyond = {2};
  EXPECT_THROW(native_detail::encode_chunks(im, beyond, {}, "s"), Error);
  Cdr<2> out_of_range = im;
  out_of_range.grid.set({3, 3}, 9);
  try {
    native_detail::encode_chunks(out_of_range, ks, {}, "s");
    ADD_FAILURE() << "a value out of range was encoded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cell (3, 3) holds 9, outside the cdr range -7..7"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace cedar::test
