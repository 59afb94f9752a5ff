// cedar-mpi's wire format (apps/cedar-mpi/wire.hpp, docs/mpi.md "Wire format"): every chunk of
// random grids survives encode → decode → Grid::set_chunk cell by cell, and the decoders reject
// every truncation, every field out of range and every non-canonical encoding with a message
// that names the field; random corruptions never crash them.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/error.hpp"
#include "cedar/grid.hpp"
#include "core/index.hpp"
#include "support/test_support.hpp"
#include "wire.hpp"

namespace cedar::mpi {
namespace {

using Bytes = std::vector<std::byte>;

// A grid with random blobs of values in -m..m (so that some tiles and chunks stay uniform, some
// chunks turn uniform at another value, and edge chunks and tiles are partial).
template <int n>
Grid<n> random_grid(std::mt19937_64& rng, int width, std::int32_t m, std::int32_t fill) {
  Index<n> size;
  for (int i = 0; i < n; ++i)
    size[i] = 1 + static_cast<std::int64_t>(rng() % (n <= 2 ? 150 : n == 3 ? 80 : 20));
  Grid<n> grid(size, width, fill);
  const int blobs = static_cast<int>(rng() % 6);
  for (int b = 0; b < blobs; ++b) {
    Index<n> lo, hi;
    for (int i = 0; i < n; ++i) {
      lo[i] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(size[i]));
      hi[i] = std::min<std::int64_t>(size[i], lo[i] + 1 + static_cast<std::int64_t>(rng() % 20));
    }
    const bool constant = rng() % 2 == 0;
    const auto value = [&] {
      return static_cast<std::int32_t>(static_cast<std::int64_t>(rng() % (2 * m + 1)) - m);
    };
    const std::int32_t v = value();
    detail::for_each_index<n>(lo, hi,
                              [&](const Index<n>& p) { grid.set(p, constant ? v : value()); });
  }
  return grid;
}

template <int n>
void round_trip(std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  std::int64_t dense_tiles = 0;  // so that the test cannot pass on uniform grids alone
  for (int round = 0; round < 12; ++round) {
    const int width = 1 << (rng() % 3);
    const std::int32_t m = width == 1 ? 127 : width == 2 ? 2000 : 100000;
    const std::int32_t fill = rng() % 2 ? m : -m;
    const Grid<n> grid = random_grid<n>(rng, width, m, fill);
    Grid<n> copy(grid.size(), width, fill);
    for (std::int64_t k = 0; k < grid.chunk_count(); ++k) {
      const Bytes message = encode_chunk<n>(grid, k);
      DecodedChunk<n> d = decode_chunk<n>(message, copy, fill, {-m, m});
      ASSERT_EQ(d.index, k);
      copy.set_chunk(detail::unlinear<n>(k, grid.chunk_counts()), std::move(d.chunk));
    }
    ASSERT_TRUE(copy == grid) << "round " << round;
    EXPECT_EQ(copy.dense_tiles(), grid.dense_tiles());
    dense_tiles += grid.dense_tiles();
    for (std::int64_t k = 0; k < grid.chunk_count(); ++k) {
      std::int32_t a = 0, b = 0;
      const Index<n> c = detail::unlinear<n>(k, grid.chunk_counts());
      EXPECT_EQ(copy.chunk_uniform(c, a), grid.chunk_uniform(c, b)) << "chunk " << k;
      EXPECT_EQ(a, b);
    }
  }
  EXPECT_GT(dense_tiles, 0);
}

TEST(Wire, ChunksRoundTrip1D) {
  round_trip<1>(1);
}
TEST(Wire, ChunksRoundTrip2D) {
  round_trip<2>(2);
}
TEST(Wire, ChunksRoundTrip3D) {
  round_trip<3>(3);
}
TEST(Wire, ChunksRoundTrip4D) {
  round_trip<4>(4);
}

// A 2-D grid of 70 x 9 cells (2 chunks): chunk 0 tiled with a dense tile (0, 0) and a uniform
// tile (1, 0) of 3, chunk 1 uniform at the fill; m = 7, fill -7.
Grid<2> sample() {
  Grid<2> g({70, 9}, 1, -7);
  for (std::int64_t x = 0; x < 8; ++x) g.set({x, 0}, static_cast<std::int32_t>(x % 3));
  for (std::int64_t x = 8; x < 16; ++x) {
    for (std::int64_t y = 0; y < 8; ++y) g.set({x, y}, 3);
  }
  return g;
}

/// A random corruption of a good message: one to three bytes flipped, and a quarter of the
/// time truncated at a random length.
template <class Rng>
Bytes corrupted(Bytes m, Rng& rng) {
  const int flips = 1 + static_cast<int>(rng() % 3);
  for (int f = 0; f < flips; ++f) m[rng() % m.size()] ^= static_cast<std::byte>(1 + rng() % 255);
  if (rng() % 4 == 0) m.resize(rng() % m.size());
  return m;
}

std::string decode_error(const Bytes& message, const Grid<2>& grid) {
  try {
    decode_chunk<2>(message, grid, -7, {-7, 7});
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Wire, ChunkDecoderRejectsCorruptMessages) {
  const Grid<2> g = sample();
  const Bytes tiled = encode_chunk<2>(g, 0), uniform = encode_chunk<2>(g, 1);
  ASSERT_EQ(uniform.size(), 20u);
  ASSERT_EQ(decode_error(tiled, g), "");
  ASSERT_EQ(decode_error(uniform, g), "");
  // Layout (docs/mpi.md): magic 0..3, dimension 4, value_bytes 5, form 6, reserved 7, chunk
  // 8..15; tiled: per in-grid tile a kind byte, then 4 value bytes or the tile's cells.
  const auto with = [](Bytes m, std::size_t at, std::uint8_t v) {
    m[at] = static_cast<std::byte>(v);
    return m;
  };
  EXPECT_NE(decode_error(with(tiled, 0, 'x'), g).find("bad magic"), std::string::npos);
  EXPECT_NE(decode_error(with(tiled, 4, 3), g).find("dimension"), std::string::npos);
  EXPECT_NE(decode_error(with(tiled, 5, 2), g).find("value_bytes"), std::string::npos);
  EXPECT_NE(decode_error(with(tiled, 6, 2), g).find("form"), std::string::npos);
  EXPECT_NE(decode_error(with(tiled, 7, 1), g).find("reserved"), std::string::npos);
  EXPECT_NE(decode_error(with(uniform, 8, 2), g).find("not one of the image's 2 chunks"),
            std::string::npos);
  EXPECT_NE(decode_error(with(uniform, 15, 0x80), g).find("not one of"), std::string::npos);
  EXPECT_NE(decode_error(with(uniform, 16, 8), g).find("outside the image's range -7..7"),
            std::string::npos);
  EXPECT_NE(decode_error(with(tiled, 16, 2), g).find("tile 0: must be 0 (uniform) or 1 (dense)"),
            std::string::npos);
  // Tile 0 is dense: its cells follow its kind byte (row 0 holds 0 1 2 0 1 2 0 1).
  EXPECT_NE(decode_error(with(tiled, 17, 0xF0), g).find("tile 0 holds -16"), std::string::npos);
  Bytes flat = tiled;  // tile 0 sent cell by cell but holding one value: not canonical
  for (std::size_t k = 17; k < 17 + 64; ++k) flat[k] = std::byte{0};
  EXPECT_NE(decode_error(flat, g).find("all its cells hold 0"), std::string::npos);
  // Every tile uniform at one value, sent tile by tile: not canonical.
  // (A whole chunk: the tiles of an edge chunk beyond the grid hold the fill, so it can be tiled.)
  const Grid<2> same({64, 64}, 1, -7);
  Bytes tiles{tiled.begin(), tiled.begin() + 16};
  for (int t = 0; t < 64; ++t) {
    tiles.push_back(std::byte{0});
    for (const int b : {3, 0, 0, 0}) tiles.push_back(static_cast<std::byte>(b));
  }
  EXPECT_NE(decode_error(tiles, same).find("all its tiles hold 3"), std::string::npos);
  // Every truncation, and a byte too many.
  for (std::size_t k = 0; k < tiled.size(); ++k) {
    const std::string e = decode_error(Bytes(tiled.begin(), tiled.begin() + k), g);
    EXPECT_TRUE(e.find("truncated") != std::string::npos ||
                e.find("bad magic") != std::string::npos)
        << k << " bytes: " << e;
  }
  Bytes longer = tiled;
  longer.push_back(std::byte{0});
  EXPECT_NE(decode_error(longer, g).find("1 bytes after the end"), std::string::npos);
}

TEST(Wire, RandomCorruptionsNeverCrashTheChunkDecoder) {
  auto rng = test::rng_for(5);
  SCOPED_TRACE(test::seed_note());
  const Grid<2> g = sample();
  const Bytes tiled = encode_chunk<2>(g, 0);
  int rejected = 0;
  for (int k = 0; k < 2000; ++k) {
    const Bytes m = corrupted(tiled, rng);
    rejected += !decode_error(m, g).empty();  // throws cedar::Error or decodes: never crashes
  }
  EXPECT_GT(rejected, 1000);  // most corruptions hit a field the decoder checks
}

TEST(Wire, SummariesAndEndsRoundTripAndRejectCorruption) {
  ChunksDone d{7, {11, 13, 17}, {64, 9, 0, 0}, -127};
  const Bytes done = encode_chunks_done(d);
  ASSERT_EQ(done.size(), 80u);
  const ChunksDone back = decode_chunks_done(done);
  EXPECT_EQ(back.chunks_sent, 7);
  EXPECT_EQ(back.stats.block_evaluations, 11);
  EXPECT_EQ(back.stats.cell_evaluations, 13);
  EXPECT_EQ(back.stats.tape_prunings, 17);
  EXPECT_EQ(back.size, d.size);
  EXPECT_EQ(back.surround, -127);
  const auto done_error = [](Bytes m) -> std::string {
    try {
      decode_chunks_done(m);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(done_error(Bytes(done.begin(), done.end() - 1)).find("must be 80 bytes"),
            std::string::npos);
  Bytes negative = done;
  negative[15] = std::byte{0x80};  // chunks_sent < 0
  EXPECT_NE(done_error(negative).find("chunks_sent: must be >= 0"), std::string::npos);
  Bytes reserved = done;
  reserved[4] = std::byte{1};
  EXPECT_NE(done_error(reserved).find("reserved"), std::string::npos);
  EXPECT_NE(done_error(encode_end({})).find("bad magic"), std::string::npos);

  const cli::Outcome o{2, "x.json: shape: unknown", "Run 'cedar-mpi --help'"};
  const Bytes end = encode_end(o);
  const cli::Outcome e = decode_end(end);
  EXPECT_EQ(e.status, 2);
  EXPECT_EQ(e.error, o.error);
  EXPECT_EQ(e.hint, o.hint);
  const auto end_error = [](Bytes m) -> std::string {
    try {
      decode_end(m);
    } catch (const Error& x) {
      return x.what();
    }
    return "";
  };
  for (std::size_t k = 0; k < end.size(); ++k) {
    EXPECT_NE(end_error(Bytes(end.begin(), end.begin() + k)), "") << k << " bytes";
  }
  Bytes status = end;
  status[5] = std::byte{1};  // status 258
  EXPECT_NE(end_error(status).find("status: must be an exit status"), std::string::npos);
  Bytes longer = end;
  longer.push_back(std::byte{'!'});
  EXPECT_NE(end_error(longer).find("error_bytes + hint_bytes"), std::string::npos);
  EXPECT_NE(end_error(encode_end({0, "an error", ""})).find("status 0 with an error"),
            std::string::npos);
  EXPECT_NE(end_error(done).find("bad magic"), std::string::npos);
}

// ---- a version-2 .cedar's messages: begin, frames, window-done (docs/mpi.md "Wire format") ----
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

/// Every proper prefix of a good message fails to decode; returns the error of the message with
/// one byte more, for the caller to match.
template <class Err>
std::string prefixes_fail_and_longer_error(const Bytes& good, const Err& err) {
  for (std::size_t k = 0; k < good.size(); ++k)
    EXPECT_NE(err(Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(k))), "") << k;
  Bytes longer = good;
  longer.push_back(std::byte{0});
  return err(longer);
}

TEST(Wire, FramesRoundTripAndRejectCorruption) {
  Cdr<2> im;  // chunk 0 tiled (a dense tile), chunk 1 uniform at the surround
  im.frame = Frame<2>::make(0.5, {0.0, 0.0}, {70, 9});
  im.quant = Quant::make(0.25, 7, 4);
  im.surround = -7;
  im.grid = sample();
  const std::vector<std::int64_t> ks = {0, 1};
  std::vector<native_detail::EncodedChunk> enc = native_detail::encode_chunks(im, ks, {}, "s");
  ASSERT_FALSE(enc[0].uniform);
  ASSERT_TRUE(enc[1].uniform);
  const std::vector<CompressedChunk> frames = {{0, enc[0]}, {1, enc[1]}};
  const Bytes m = encode_frames(frames);
  ASSERT_EQ(m.size(), 8 + 2 * 56 + enc[0].frame.size());
  const std::vector<CompressedChunk> back = decode_frames(m);
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t j = 0; j < 2; ++j) {
    const native_detail::EncodedChunk &a = back[j].encoded, &b = enc[j];
    EXPECT_EQ(back[j].chunk, frames[j].chunk);
    EXPECT_EQ(a.uniform, b.uniform);
    EXPECT_EQ(a.stored, b.stored);
    EXPECT_EQ(a.payload_bytes, b.payload_bytes);
    EXPECT_EQ(a.frame_xxh64, b.frame_xxh64);
    EXPECT_EQ(a.uniform_tiles, b.uniform_tiles);
    EXPECT_EQ(a.dense_tiles, b.dense_tiles);
    EXPECT_EQ(a.dense_cells, b.dense_cells);
    EXPECT_TRUE(a.frame == b.frame);
  }
  const auto err = [](const Bytes& x) { return error_of([&] { decode_frames(x); }); };
  // Layout: magic 0..3, count 4..7; record 0 at 8: chunk 8..15, form 16, reserved 17..19, word
  // 20..23, frame_bytes 24..27, reserved 28..31, frame_xxh64, uniform_tiles, dense_tiles,
  // dense_cells (8 bytes each), then the frame.
  const auto with = [](Bytes x, std::size_t at, std::uint8_t v) {
    x[at] = static_cast<std::byte>(v);
    return x;
  };
  EXPECT_NE(err(with(m, 0, 'x')).find("bad magic"), std::string::npos);
  EXPECT_NE(err(with(with(m, 4, 0), 5, 0)).find("count: must be at least 1"), std::string::npos);
  EXPECT_NE(err(with(m, 7, 0x10)).find("records do not fit"), std::string::npos);
  EXPECT_NE(err(with(m, 15, 0x40)).find("beyond any grid's chunks"), std::string::npos);
  EXPECT_NE(err(with(m, 16, 2)).find("form: must be 0 (uniform) or 1 (tiled)"), std::string::npos);
  EXPECT_NE(err(with(m, 18, 1)).find("reserved"), std::string::npos);
  EXPECT_NE(err(with(m, 30, 1)).find("reserved"), std::string::npos);
  EXPECT_NE(err(with(m, 16, 0)).find("frame_bytes: must be 0 for a uniform chunk"),
            std::string::npos);
  const std::size_t second = 8 + 56 + enc[0].frame.size();  // record 1 (uniform)
  EXPECT_NE(err(with(m, second + 8, 1)).find("frame_bytes: must be at least 1 for a tiled"),
            std::string::npos);
  for (std::size_t k = 0; k < m.size(); ++k) {
    const std::string e = err(Bytes(m.begin(), m.begin() + static_cast<std::ptrdiff_t>(k)));
    EXPECT_TRUE(e.find("truncated") != std::string::npos ||
                e.find("bad magic") != std::string::npos ||
                e.find("records do not fit") != std::string::npos)
        << k << " bytes: " << e;
  }
  Bytes longer = m;
  longer.push_back(std::byte{0});
  EXPECT_NE(err(longer).find("1 bytes after the end"), std::string::npos);
  // What the decoder lets through, check_encoded (rank 0) refuses: a flipped frame byte.
  Bytes flipped = m;
  flipped[8 + 56 + enc[0].frame.size() / 2] ^= std::byte{1};
  const std::vector<CompressedChunk> f = decode_frames(flipped);
  EXPECT_NE(error_of([&] {
              native_detail::check_encoded(f[0].encoded, 0, 2, 4, 15);
            }).find("checksum mismatch"),
            std::string::npos);

  // begin: exactly 112 bytes, reserved 0.
  const auto identity = native_detail::identity_of(im, "s");
  const Bytes begin = encode_begin(identity);
  ASSERT_EQ(begin.size(), 112u);
  EXPECT_TRUE(decode_begin(begin) == identity);
  const auto begin_err = [](const Bytes& x) { return error_of([&] { decode_begin(x); }); };
  EXPECT_NE(begin_err(Bytes(begin.begin(), begin.end() - 1)).find("must be 112 bytes"),
            std::string::npos);
  EXPECT_NE(begin_err(with(begin, 5, 1)).find("reserved"), std::string::npos);
  EXPECT_NE(begin_err(m).find("bad magic"), std::string::npos);

  // window-done: exactly 40 bytes, fields >= 0, end >= first.
  const WindowDone d{64, 128, 123456, 789};
  const Bytes wd = encode_window_done(d);
  ASSERT_EQ(wd.size(), 40u);
  const WindowDone e = decode_window_done(wd);
  EXPECT_EQ(e.first, 64);
  EXPECT_EQ(e.end, 128);
  EXPECT_EQ(e.grid_bytes, 123456);
  EXPECT_EQ(e.dense_tiles, 789);
  const auto wd_err = [](const Bytes& x) { return error_of([&] { decode_window_done(x); }); };
  EXPECT_NE(wd_err(Bytes(wd.begin(), wd.end() - 1)).find("must be 40 bytes"), std::string::npos);
  EXPECT_NE(wd_err(with(wd, 39, 0x80)).find("dense_tiles: must be >= 0"), std::string::npos);
  EXPECT_NE(wd_err(encode_window_done({5, 4, 0, 0})).find("end: before first"), std::string::npos);
  EXPECT_NE(wd_err(begin).find("bad magic"), std::string::npos);
}

// assign (rank 0 → a rank, docs/mpi.md "Wire format"): exactly 24 bytes, kind 0..2, first >= 0,
// end >= first, a unit of at least one chunk; every truncation and trailing bytes refused.
TEST(Wire, AssignRoundTripsAndRejectsCorruption) {
  for (const Assign a :
       {Assign{Assign::Kind::unit, 64, 1088}, Assign{Assign::Kind::unit, 0, 1},
        Assign{Assign::Kind::window_over, 0, 35937}, Assign{Assign::Kind::window_over, 7, 7},
        Assign{Assign::Kind::stop, 0, 0}}) {
    const Bytes m = encode_assign(a);
    ASSERT_EQ(m.size(), 24u);
    const Assign b = decode_assign(m);
    EXPECT_EQ(b.kind, a.kind);
    EXPECT_EQ(b.first, a.first);
    EXPECT_EQ(b.end, a.end);
  }
  const Bytes good = encode_assign({Assign::Kind::unit, 64, 1088});
  const auto with = [](Bytes x, std::size_t at, std::uint8_t v) {
    x[at] = static_cast<std::byte>(v);
    return x;
  };
  const auto err = [](const Bytes& x) { return error_of([&] { decode_assign(x); }); };
  EXPECT_NE(prefixes_fail_and_longer_error(good, err).find("must be 24 bytes"), std::string::npos);
  EXPECT_NE(err(with(good, 4, 3)).find("kind: must be 0 (unit), 1 (window over) or 2 (stop)"),
            std::string::npos);
  EXPECT_NE(err(with(good, 15, 0x80)).find("first: must be >= 0"), std::string::npos);
  EXPECT_NE(err(encode_assign({Assign::Kind::unit, 9, 8})).find("end: before first"),
            std::string::npos);
  EXPECT_NE(err(encode_assign({Assign::Kind::unit, 9, 9})).find("a unit holds no chunk"),
            std::string::npos);
  EXPECT_NE(err(encode_window_done({5, 6, 0, 0})).find("bad magic"), std::string::npos);
}

// check parts (docs/mpi.md "check"): random parts round-trip to the bit (counts, lost steps,
// slack sums, worst cells with their severities, of n = 1..4); every truncation, trailing bytes
// and fields out of range are refused; 2000 random corruptions never crash the decoder.
CheckParts random_check_parts(std::mt19937_64& rng) {
  CheckParts c;
  c.check = "maximal of /tmp/some file.cedar against s.json";
  c.parts.resize(1 + rng() % 5);
  std::int64_t chunk = -1;
  for (CheckPart& p : c.parts) {
    p.chunk = chunk;
    chunk += 1 + static_cast<std::int64_t>(rng() % 7);
    p.checked = static_cast<std::int64_t>(rng() % 100000);
    p.violated = static_cast<std::int64_t>(rng() % 100);
    p.undecided = static_cast<std::int64_t>(rng() % 100);
    p.improvable = static_cast<std::int64_t>(rng() % 100);
    for (std::uint64_t j = rng() % 3; j > 0; --j)
      p.lost_steps[static_cast<std::int64_t>(rng() % 9)] = static_cast<std::int64_t>(rng() % 50);
    p.slack_sum = std::ldexp(static_cast<double>(rng() % 1000000) - 5e5, -17);
    p.slack_count = static_cast<std::int64_t>(rng() % 1000);
    const int n = 1 + static_cast<int>(rng() % 4);
    for (std::uint64_t j = rng() % (4 * PropertyReport::kWorst + 1); j > 0; --j) {
      CellReport cell;
      for (int i = 0; i < n; ++i) {
        cell.index.push_back(static_cast<std::int64_t>(rng() % 5000) - 100);
        cell.centre.push_back(std::ldexp(static_cast<double>(rng() % 100000), -9));
      }
      cell.value = static_cast<std::int32_t>(rng() % 255) - 127;
      cell.slack = std::ldexp(static_cast<double>(rng() % 100000) - 5e4, -11);
      cell.what = "its ball overlaps the ball of cell (" + std::to_string(rng() % 99) + ")";
      p.worst.emplace_back(-cell.slack, std::move(cell));
    }
  }
  return c;
}

TEST(Wire, CheckPartsRoundTripAndRejectCorruption) {
  auto rng = test::rng_for(17);
  SCOPED_TRACE(test::seed_note());
  for (int k = 0; k < 50; ++k) {
    const CheckParts c = random_check_parts(rng);
    const CheckParts d = decode_check_parts(encode_check_parts(c));
    EXPECT_EQ(d.check, c.check);
    ASSERT_EQ(d.parts.size(), c.parts.size());
    for (std::size_t j = 0; j < c.parts.size(); ++j) {
      const CheckPart &a = c.parts[j], &b = d.parts[j];
      EXPECT_EQ(std::tie(a.chunk, a.checked, a.violated, a.undecided, a.improvable, a.lost_steps,
                         a.slack_count),
                std::tie(b.chunk, b.checked, b.violated, b.undecided, b.improvable, b.lost_steps,
                         b.slack_count));
      EXPECT_EQ(std::bit_cast<std::uint64_t>(a.slack_sum),
                std::bit_cast<std::uint64_t>(b.slack_sum));
      ASSERT_EQ(a.worst.size(), b.worst.size());
      for (std::size_t w = 0; w < a.worst.size(); ++w) {
        EXPECT_EQ(a.worst[w].first, b.worst[w].first);
        const CellReport &x = a.worst[w].second, &y = b.worst[w].second;
        EXPECT_EQ(std::tie(x.index, x.centre, x.value, x.slack, x.what),
                  std::tie(y.index, y.centre, y.value, y.slack, y.what));
      }
    }
  }
  CheckParts one;
  one.check = "consistent of a.cedar";
  one.parts.resize(2);
  one.parts[1].chunk = 3;
  one.parts[1].worst.emplace_back(1.5, CellReport{{1, 2}, {0.5, 1.5}, -3, -1.5, "why"});
  const Bytes good = encode_check_parts(one);
  const auto err = [](const Bytes& x) { return error_of([&] { decode_check_parts(x); }); };
  EXPECT_NE(prefixes_fail_and_longer_error(good, err).find("bytes after the end"),
            std::string::npos);
  const auto field = [&](CheckParts c, const auto& change) {
    change(c);
    return err(encode_check_parts(c));
  };
  EXPECT_NE(field(one, [](CheckParts& c) { c.parts[0].chunk = -2; }).find("chunk: must be >= -1"),
            std::string::npos);
  EXPECT_NE(field(one, [](CheckParts& c) { c.parts[1].violated = -1; }).find("violated: must be"),
            std::string::npos);
  EXPECT_NE(field(one, [](CheckParts& c) { c.parts[1].slack_count = -1; }).find("slack_count"),
            std::string::npos);
  EXPECT_NE(field(one, [](CheckParts& c) { c.parts[1].lost_steps[-1] = 2; }).find("lost_steps"),
            std::string::npos);
  EXPECT_NE(field(one,
                  [](CheckParts& c) {
                    for (int k = 0; k < 40; ++k) c.parts[1].worst.push_back(c.parts[1].worst[0]);
                  })
                .find("worst: at most 40 cells"),
            std::string::npos);
  EXPECT_NE(field(one, [](CheckParts& c) { c.check = std::string(16385, 'x'); })
                .find("check_bytes: at most 16384"),
            std::string::npos);
  EXPECT_NE(field(one,
                  [](CheckParts& c) {
                    c.parts[1].worst[0].second.index.resize(5);
                    c.parts[1].worst[0].second.centre.resize(5);
                  })
                .find("worst.dimension: must be 1..4"),
            std::string::npos);
  EXPECT_NE(err(encode_assign({Assign::Kind::stop, 0, 0})).find("bad magic"), std::string::npos);
  // A part count the message cannot hold is refused before anything is allocated.
  Bytes huge = good;
  const std::size_t count_at = 8 + one.check.size();
  for (std::size_t b = 0; b < 8; ++b) huge[count_at + b] = std::byte{0xff};
  EXPECT_NE(err(huge).find("parts cannot fit"), std::string::npos);
  int rejected = 0;
  for (int k = 0; k < 2000; ++k) {
    const Bytes m = corrupted(good, rng);
    rejected += !err(m).empty();
  }
  EXPECT_GT(rejected, 500);
}

TEST(Wire, RandomCorruptionsNeverCrashTheFramesDecoder) {
  auto rng = test::rng_for(6);
  SCOPED_TRACE(test::seed_note());
  Cdr<2> im;
  im.frame = Frame<2>::make(0.5, {0.0, 0.0}, {70, 9});
  im.quant = Quant::make(0.25, 7, 4);
  im.surround = -7;
  im.grid = sample();
  const std::vector<std::int64_t> ks = {0, 1};
  std::vector<native_detail::EncodedChunk> enc = native_detail::encode_chunks(im, ks, {}, "s");
  const std::vector<CompressedChunk> frames = {{0, enc[0]}, {1, enc[1]}};
  const Bytes good = encode_frames(frames);
  int rejected = 0;
  for (int k = 0; k < 2000; ++k) {
    const Bytes m = corrupted(good, rng);
    // Decoded or refused, never a crash; what decodes must pass check_encoded to be written.
    const std::string e = error_of([&] {
      for (const CompressedChunk& f : decode_frames(m))
        native_detail::check_encoded(f.encoded, f.chunk, 2, 4, 15);
    });
    rejected += !e.empty();
  }
  EXPECT_GT(rejected, 1000);
}

}  // namespace
}  // namespace cedar::mpi
