// DESIGN "Core types": the sparse tiled grid against a dense reference array.

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "cedar/grid.hpp"
#include "support/test_support.hpp"

namespace cedar {
namespace {

template <int n>
std::int64_t linear(const Index<n>& p, const Index<n>& size) {
  std::int64_t k = 0;
  for (int i = n - 1; i >= 0; --i) k = k * size[i] + p[i];
  return k;
}

template <int n>
void check_against_dense(std::uint64_t salt, std::int64_t max_side, int width) {
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  for (int round = 0; round < 10; ++round) {
    Index<n> size;
    std::int64_t cells = 1;
    for (int i = 0; i < n; ++i) {
      size[i] = 1 + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(max_side));
      cells *= size[i];
    }
    const std::int32_t limit = width == 1 ? 127 : width == 2 ? 32767 : 2147483647;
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

}  // namespace
}  // namespace cedar
