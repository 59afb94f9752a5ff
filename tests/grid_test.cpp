// DESIGN "Core types": the sparse tiled grid against a dense reference array.

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "cedar/grid.hpp"
#include "cedar/image_base.hpp"
#include "core/window.hpp"
#include "support/test_support.hpp"

namespace cedar {
namespace {

template <int n>
std::int64_t linear(const Index<n>& p, const Index<n>& size) {
  std::int64_t k = 0;
  for (int i = n - 1; i >= 0; --i) k = k * size[i] + p[i];
  return k;
}

/// The value width of a test's round r (1, 2 and 4 bytes in turn) and the largest value stored
/// at a width.
int width_of_round(int round) {
  return round % 3 == 0 ? 1 : round % 3 == 1 ? 2 : 4;
}
std::int32_t limit_of_width(int width) {
  return width == 1 ? 127 : width == 2 ? 32767 : 2147483647;
}

/// A random grid size of 1..max_side cells per axis.
template <int n, class Rng>
Index<n> random_size(Rng& rng, std::int64_t max_side) {
  Index<n> size;
  for (int i = 0; i < n; ++i)
    size[i] = 1 + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(max_side));
  return size;
}

/// Whether tile t of chunk c lies in a grid of `tiles` tiles per axis.
template <int n>
bool tile_in_grid(const Index<n>& c, int t, const Index<n>& tiles) {
  for (int i = 0; i < n; ++i)
    if (c[i] * 8 + ((t >> (3 * i)) & 7) >= tiles[i]) return false;
  return true;
}

template <int n>
void check_against_dense(std::uint64_t salt, std::int64_t max_side, int width) {
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  for (int round = 0; round < 10; ++round) {
    const Index<n> size = random_size<n>(rng, max_side);
    std::int64_t cells = 1;
    for (int i = 0; i < n; ++i) cells *= size[i];
    const std::int32_t limit = limit_of_width(width);
    const std::int32_t fill = static_cast<std::int32_t>(rng() % 3) - 1;
    Grid<n> grid(size, width, fill);
    std::vector<std::int32_t> dense(static_cast<std::size_t>(cells), fill);
    // Random writes clustered in a few blobs, so that some tiles stay uniform.
    for (int k = 0; k < 2000; ++k) {
      Index<n> p;
      for (int i = 0; i < n; ++i)
        p[i] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>((size[i] + 3) / 4));
      const std::int32_t v = static_cast<std::int32_t>(
          rng() % 2 ? limit : -limit + static_cast<std::int32_t>(rng() % 5));
      grid.set(p, v);
      dense[static_cast<std::size_t>(linear<n>(p, size))] = v;
    }
    Index<n> p{};
    for (std::int64_t k = 0; k < cells; ++k) {
      std::int64_t rest = k;
      for (int i = 0; i < n; ++i) {
        p[i] = rest % size[i];
        rest /= size[i];
      }
      ASSERT_EQ(grid.get(p), dense[static_cast<std::size_t>(k)]);
    }
    // A copy is equal; changing one cell makes it unequal; setting it back makes it equal again.
    Grid<n> copy = grid;
    EXPECT_TRUE(copy == grid);
    Index<n> last;
    for (int i = 0; i < n; ++i) last[i] = size[i] - 1;
    const std::int32_t old = copy.get(last);
    copy.set(last, old == 0 ? 1 : 0);
    EXPECT_FALSE(copy == grid);
    copy.set(last, old);
    EXPECT_TRUE(copy == grid);
    EXPECT_EQ(grid.uniform_tiles() + grid.dense_tiles(), grid.tile_count());
  }
}

TEST(Grid, MatchesDenseReference1D) {
  check_against_dense<1>(1, 1000, 1);
}
TEST(Grid, MatchesDenseReference2D) {
  check_against_dense<2>(2, 150, 2);
}
TEST(Grid, MatchesDenseReference3D) {
  check_against_dense<3>(3, 40, 4);
}
TEST(Grid, MatchesDenseReference4D) {
  check_against_dense<4>(4, 12, 1);
}

TEST(Grid, UniformTilesCostNothing) {
  const Index<3> size{{1024, 1024, 1024}};
  Grid<3> grid(size, 1, 127);
  EXPECT_EQ(grid.dense_tiles(), 0);
  EXPECT_LT(grid.memory_bytes(), 200000u);  // 4096 chunk records
  grid.set(Index<3>{{500, 500, 500}}, -3);
  EXPECT_EQ(grid.dense_tiles(), 1);
  EXPECT_EQ(grid.get(Index<3>{{500, 500, 500}}), -3);
  EXPECT_EQ(grid.get(Index<3>{{501, 500, 500}}), 127);
  grid.set(Index<3>{{500, 500, 500}}, 127);  // back to uniform: the chunk collapses
  EXPECT_EQ(grid.dense_tiles(), 0);
}

TEST(Grid, ChunkBuilderStoresUniformTilesAsOneValue) {
  Grid<2> grid(Index<2>{{70, 70}}, 1, 0);  // edge chunks and tiles are partial
  auto b = grid.chunk_builder(0);
  std::array<std::int32_t, 64> values{};
  std::array<std::uint8_t, 64> mask;
  grid.in_grid_mask(Index<2>{{1, 1}}, 0, mask);  // tile (8, 8) of the grid: cells 64..69 only
  int inside = 0;
  for (auto m : mask) inside += m;
  EXPECT_EQ(inside, 36);
  values.fill(5);
  b.set_values(0, values, mask);
  grid.set_chunk(Index<2>{{1, 1}}, std::move(b));
  EXPECT_EQ(grid.dense_tiles(), 0);  // in-grid cells all 5: uniform
  EXPECT_EQ(grid.get(Index<2>{{69, 69}}), 5);
  EXPECT_EQ(grid.get(Index<2>{{63, 69}}), 0);
  EXPECT_EQ(Grid<2>::width_for(127), 1);
  EXPECT_EQ(Grid<2>::width_for(128), 2);
  EXPECT_EQ(Grid<2>::width_for(40000), 4);
}

// ---- the stored form (Grid::stored_tile, ChunkBuilder::set_stored / begin_stored / end_stored,
// the copying set_chunk) against set_values and an independent decoding of the bytes ----------

/// Value k of a stored tile, decoded here (little-endian two's complement of `width` bytes).
std::int32_t decode(const std::byte* at, int width, int k) {
  switch (width) {
    case 1: {
      std::int8_t v;
      std::memcpy(&v, at + k, 1);
      return v;
    }
    case 2: {
      std::int16_t v;
      std::memcpy(&v, at + 2 * k, 2);
      return v;
    }
    default: {
      std::int32_t v;
      std::memcpy(&v, at + 4 * k, 4);
      return v;
    }
  }
}

void encode(std::byte* at, int width, int k, std::int32_t value) {
  const std::int8_t v1 = static_cast<std::int8_t>(value);
  const std::int16_t v2 = static_cast<std::int16_t>(value);
  if (width == 1) std::memcpy(at + k, &v1, 1);
  if (width == 2) std::memcpy(at + 2 * k, &v2, 2);
  if (width == 4) std::memcpy(at + 4 * k, &value, 4);
}

/// One random tile: uniform, dense, or dense with all in-grid cells equal and garbage padding
/// (which every way of storing must turn into a uniform tile).
std::vector<std::int32_t> random_tile(std::mt19937_64& rng, int cells, std::int32_t limit) {
  std::vector<std::int32_t> v(static_cast<std::size_t>(cells));
  const auto value = [&] {
    // In 64 bits: limit may be INT32_MAX (4-byte values), where 2·limit + 1 overflows an int.
    const std::uint64_t span = 2 * static_cast<std::uint64_t>(limit) + 1;
    return static_cast<std::int32_t>(static_cast<std::int64_t>(rng() % span) - limit);
  };
  const std::int32_t c = value();
  switch (rng() % 3) {
    case 0:  // two values only, at random cells
      for (auto& x : v) x = rng() % 4 ? c : -c;
      break;
    case 1:
      for (auto& x : v) x = value();
      break;
    default:  // one value; padding overwritten with garbage by the caller
      for (auto& x : v) x = c;
      break;
  }
  return v;
}

template <int n>
void stored_form_matches_set_values(std::uint64_t salt, std::int64_t max_side) {
  using G = Grid<n>;
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  for (int round = 0; round < 6; ++round) {
    const int width = width_of_round(round);
    const std::int32_t limit = limit_of_width(width);
    const Index<n> size = random_size<n>(rng, max_side);
    const std::int32_t fill = static_cast<std::int32_t>(rng() % 5) - 2;
    // Four grids of the same tiles: by set_values (the reference), by set_stored (padding
    // garbage), by begin_stored / end_stored, and by one reused builder installed by copy.
    G ref(size, width, fill), by_copy(size, width, fill), in_place(size, width, fill),
        reused(size, width, fill);
    typename G::ChunkBuilder scratch = ref.chunk_builder(fill);
    const Index<n> chunks = ref.chunk_counts();
    std::int64_t count = 1;
    for (int i = 0; i < n; ++i) count *= chunks[i];
    for (std::int64_t k = 0; k < count; ++k) {
      Index<n> c;
      std::int64_t rest = k;
      for (int i = 0; i < n; ++i) {
        c[i] = rest % chunks[i];
        rest /= chunks[i];
      }
      auto a = ref.chunk_builder(fill), b = ref.chunk_builder(fill), d = ref.chunk_builder(fill);
      scratch.clear(fill);
      if (rng() % 4 == 0) b.reserve_dense(static_cast<int>(rng() % 8));
      const Index<n> tiles = ref.tile_counts();
      for (int t = 0; t < G::kTilesPerChunk; ++t) {
        if (!tile_in_grid<n>(c, t, tiles) || rng() % 3 == 0) continue;  // some tiles keep the fill
        std::array<std::uint8_t, G::kTileCells> mask;
        ref.in_grid_mask(c, t, mask);
        bool whole = true;
        for (auto m : mask) whole = whole && m;
        std::vector<std::int32_t> v = random_tile(rng, G::kTileCells, limit);
        std::vector<std::byte> bytes(static_cast<std::size_t>(G::kTileCells * width));
        for (int j = 0; j < G::kTileCells; ++j) {
          // Padding: garbage in the stored form (set_values ignores it by the mask anyway).
          const std::int32_t x = mask[static_cast<std::size_t>(j)]
                                     ? v[static_cast<std::size_t>(j)]
                                     : static_cast<std::int32_t>(rng() % 100) + 1;
          encode(bytes.data(), width, j, x);
        }
        a.set_values(t, v, mask);
        const std::span<const std::uint8_t> in_grid = whole && rng() % 2
                                                          ? std::span<const std::uint8_t>()
                                                          : std::span<const std::uint8_t>(mask);
        b.set_stored(t, bytes.data(), in_grid);
        std::memcpy(d.begin_stored(t), bytes.data(), bytes.size());
        d.end_stored(t, in_grid);
        scratch.set_stored(t, bytes.data(), in_grid);
      }
      ref.set_chunk(c, std::move(a));
      by_copy.set_chunk(c, std::move(b));
      in_place.set_chunk(c, std::move(d));
      reused.set_chunk(c, scratch);
    }
    for (const G* g : {&by_copy, &in_place, &reused}) {
      EXPECT_TRUE(*g == ref) << "round " << round;
      EXPECT_EQ(g->dense_tiles(), ref.dense_tiles()) << "round " << round;
    }
    // stored_tile / stored_chunk agree with the value accessors, and their bytes with
    // read_tile (padding 0); the other grids store the same bytes.
    std::vector<std::int32_t> values(static_cast<std::size_t>(G::kTileCells));
    const Index<n> tiles = ref.tile_counts();
    for (std::int64_t k = 0; k < ref.tile_count(); ++k) {
      Index<n> t;
      std::int64_t rest = k;
      for (int i = 0; i < n; ++i) {
        t[i] = rest % tiles[i];
        rest /= tiles[i];
      }
      std::int32_t v = 12345, w = 54321;
      const std::byte* s = ref.stored_tile(t, v);
      ASSERT_EQ(s == nullptr, ref.tile_uniform(t));
      ref.read_tile(t, values);
      if (!s) {
        EXPECT_EQ(v, ref.tile_value(t));
      } else {
        for (int j = 0; j < G::kTileCells; ++j)
          ASSERT_EQ(decode(s, width, j), values[static_cast<std::size_t>(j)]) << "tile " << k;
      }
      for (const G* g : {&by_copy, &in_place, &reused}) {
        const std::byte* o = g->stored_tile(t, w);
        ASSERT_EQ(o == nullptr, s == nullptr);
        if (o) {
          EXPECT_EQ(std::memcmp(o, s, static_cast<std::size_t>(G::kTileCells * width)), 0);
        } else {
          EXPECT_EQ(w, v);
        }
      }
    }
    for (std::int64_t k = 0; k < count; ++k) {
      Index<n> c;
      std::int64_t rest = k;
      for (int i = 0; i < n; ++i) {
        c[i] = rest % chunks[i];
        rest /= chunks[i];
      }
      std::int32_t u = 0, v = 0;
      const auto* chunk = ref.stored_chunk(c, v);
      EXPECT_EQ(chunk == nullptr, ref.chunk_uniform(c, u));
      if (!chunk) {
        EXPECT_EQ(u, v);
      }
    }
  }
}

TEST(Grid, StoredFormMatchesSetValues1D) {
  stored_form_matches_set_values<1>(11, 300);
}
TEST(Grid, StoredFormMatchesSetValues2D) {
  stored_form_matches_set_values<2>(12, 150);
}
TEST(Grid, StoredFormMatchesSetValues3D) {
  stored_form_matches_set_values<3>(13, 80);
}
TEST(Grid, StoredFormMatchesSetValues4D) {
  stored_form_matches_set_values<4>(14, 12);
}

// A stored tile whose values are all equal but one, at any cell, is dense (the
// word-wise uniformity test must look at every byte), at every width.
TEST(Grid, SetStoredSeesEveryValue) {
  for (const int width : {1, 2, 4}) {
    Grid<3> grid(Index<3>{{8, 8, 8}}, width, 0);
    for (int last = 0; last < Grid<3>::kTileCells; ++last) {
      std::vector<std::byte> bytes(static_cast<std::size_t>(Grid<3>::kTileCells * width));
      for (int j = 0; j < Grid<3>::kTileCells; ++j)
        encode(bytes.data(), width, j, j == last ? 6 : 5);
      auto b = grid.chunk_builder(0);
      b.set_stored(0, bytes.data(), {});
      grid.set_chunk(Index<3>{}, std::move(b));
      EXPECT_EQ(grid.dense_tiles(), 1) << "width " << width << " cell " << last;
      EXPECT_EQ(grid.get(Index<3>{{last % 8, last / 8 % 8, last / 64}}), 6);
    }
  }
}

// read_box (and fill_window, which reads windows with it) against get(p) cell by cell: random
// grids of every width with uniform chunks, uniform and dense tiles and partial edge tiles;
// random boxes (edge tiles included) into a strided buffer whose other entries must stay
// untouched; windows reaching beyond the domain read the surround there.
template <int n>
void read_box_matches_get(std::uint64_t salt, std::int64_t max_side) {
  using G = Grid<n>;
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  for (int round = 0; round < 9; ++round) {
    const int width = width_of_round(round);
    const std::int32_t limit = limit_of_width(width);
    const Index<n> size = random_size<n>(rng, max_side);
    ImageBase<n> image;
    image.surround = static_cast<std::int32_t>(rng() % 7) - 3;
    image.grid = G(size, width, 1);
    image.frame = Frame<n>::make(1.0, Vec<n>{}, size);
    const Index<n> chunks = image.grid.chunk_counts(), tiles = image.grid.tile_counts();
    std::int64_t count = 1;
    for (int i = 0; i < n; ++i) count *= chunks[i];
    for (std::int64_t k = 0; k < count; ++k) {
      const Index<n> c = detail::unlinear<n>(k, chunks);
      if (rng() % 4 == 0) continue;  // a uniform chunk
      auto b = image.grid.chunk_builder(static_cast<std::int32_t>(rng() % 5) - 2);
      for (int t = 0; t < G::kTilesPerChunk; ++t) {
        if (!tile_in_grid<n>(c, t, tiles) || rng() % 3 == 0) continue;
        std::array<std::uint8_t, G::kTileCells> mask;
        image.grid.in_grid_mask(c, t, mask);
        b.set_values(t, random_tile(rng, G::kTileCells, limit), mask);
      }
      image.grid.set_chunk(c, std::move(b));
    }
    for (int box = 0; box < 40; ++box) {
      // A box in the grid, into a buffer with one spare entry per axis (stride > extent).
      Index<n> lo, hi, stride;
      std::int64_t total = 1;
      for (int i = 0; i < n; ++i) {
        lo[i] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(size[i]));
        hi[i] = lo[i] + 1 +
                static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(size[i] - lo[i]));
        stride[i] = total;
        total *= hi[i] - lo[i] + 1;
      }
      constexpr std::int32_t kUntouched = 0x5eed;
      std::vector<std::int32_t> out(static_cast<std::size_t>(total), kUntouched);
      image.grid.read_box(lo, hi, out.data(), stride);
      std::int64_t wrong = 0, touched = 0;
      Index<n> extent;
      for (int i = 0; i < n; ++i) extent[i] = hi[i] - lo[i] + 1;
      for (std::int64_t k = 0; k < total; ++k) {
        const Index<n> q = detail::unlinear<n>(k, extent);
        bool in_box = true;
        Index<n> p;
        for (int i = 0; i < n; ++i) {
          p[i] = lo[i] + q[i];
          in_box = in_box && p[i] < hi[i];
        }
        const std::int32_t v = out[static_cast<std::size_t>(k)];
        if (in_box) {
          wrong += v != image.grid.get(p);
        } else {
          touched += v != kUntouched;
        }
      }
      EXPECT_EQ(wrong, 0) << "round " << round << " box " << box;
      EXPECT_EQ(touched, 0) << "round " << round << " box " << box;
      // A window that may reach up to 9 cells beyond the domain on either side.
      Index<n> wlo, wext;
      for (int i = 0; i < n; ++i) {
        wlo[i] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(size[i] + 18)) - 9;
        wext[i] = 1 + static_cast<std::int64_t>(rng() % 20);
      }
      detail::Window<n> w;
      w.values.assign(3, 77);  // stale contents must not survive
      detail::fill_window<n>(image, wlo, wext, w);
      std::int64_t window_wrong = 0, cells = 1;
      for (int i = 0; i < n; ++i) cells *= wext[i];
      ASSERT_EQ(static_cast<std::int64_t>(w.values.size()), cells);
      for (std::int64_t k = 0; k < cells; ++k) {
        const Index<n> q = detail::unlinear<n>(k, wext);
        Index<n> p;
        for (int i = 0; i < n; ++i) p[i] = wlo[i] + q[i];
        window_wrong += w.at(p) != image.value(p);
      }
      EXPECT_EQ(window_wrong, 0) << "round " << round << " window " << box;
    }
  }
}

TEST(Grid, ReadBoxMatchesGet1D) {
  read_box_matches_get<1>(21, 300);
}
TEST(Grid, ReadBoxMatchesGet2D) {
  read_box_matches_get<2>(22, 150);
}
TEST(Grid, ReadBoxMatchesGet3D) {
  read_box_matches_get<3>(23, 80);
}
TEST(Grid, ReadBoxMatchesGet4D) {
  read_box_matches_get<4>(24, 14);
}

}  // namespace
}  // namespace cedar
