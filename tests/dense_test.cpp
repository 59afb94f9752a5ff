// include/cedar/dense.hpp: images to and from dense arrays (axis 0 fastest), checked against
// Grid::get cell by cell on random images of every dimension and kind, for any thread count;
// the grid built is canonical (equal tiles uniform), and bad input is refused with the cell named.

#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <vector>

#include "cedar/dense.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

/// Cell k of a dense array, axis 0 fastest (written out here, independently of src/core).
template <int n>
Index<n> cell_of(std::size_t k, const Index<n>& size) {
  Index<n> p;
  for (int i = 0; i < n; ++i) {
    p[i] = static_cast<std::int64_t>(k % static_cast<std::size_t>(size[i]));
    k /= static_cast<std::size_t>(size[i]);
  }
  return p;
}

template <int n>
void round_trip(std::uint64_t salt) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t uniform = 0, dense = 0;
  for (int trial = 0; trial < 6; ++trial) {
    Index<n> size;
    for (int i = 0; i < n; ++i)
      size[i] = 1 + static_cast<std::int64_t>(rng() % (n <= 2 ? 150 : 20));
    const Frame<n> frame = Frame<n>::make(0.5, Vec<n>{}, size);
    const Quant q = Quant::from_delta(1.0, 2 + static_cast<int>(rng() % 6));
    const auto count = static_cast<std::size_t>(frame.cell_count());
    // A half of equal values (so that uniform tiles occur) and a half of noise.
    std::vector<std::int32_t> values(count);
    std::uniform_int_distribution<std::int32_t> v(-q.m, q.m);
    for (std::size_t k = 0; k < count; ++k)
      values[k] = 2 * cell_of<n>(k, size)[0] < size[0] ? q.m : v(rng);
    const AnyImage any = image_from_dense<n>(ImageKind::cdr, frame, -q.m, q, values, "test",
                                             {.threads = trial % 2 ? 1 : 2});
    const Cdr<n>& cdr = std::get<Cdr<n>>(any);
    EXPECT_EQ(cdr.quant, q);
    EXPECT_EQ(cdr.surround, -q.m);
    for (std::size_t k = 0; k < count; ++k) {
      ASSERT_EQ(cdr.grid.get(cell_of<n>(k, size)), values[k]) << "cell " << k;
    }
    EXPECT_EQ(dense_values<n>(cdr, {.threads = 2}), values);
    EXPECT_EQ(dense_values<n>(cdr, {.threads = 1}), values);
    // Canonical: a tile is stored uniform exactly when its in-grid cells are all equal.
    std::vector<bool> tile_equal(static_cast<std::size_t>(cdr.grid.tile_count()), true);
    std::vector<std::int32_t> first(tile_equal.size(), 0);
    std::vector<bool> seen(tile_equal.size(), false);
    const Index<n> tiles = cdr.grid.tile_counts();
    const auto tile_number = [&](const Index<n>& p) {
      std::size_t t = 0;
      for (int i = n - 1; i >= 0; --i)
        t = t * static_cast<std::size_t>(tiles[i]) + static_cast<std::size_t>(p[i] / 8);
      return t;
    };
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t t = tile_number(cell_of<n>(k, size));
      if (!seen[t]) {
        seen[t] = true;
        first[t] = values[k];
      } else if (values[k] != first[t]) {
        tile_equal[t] = false;
      }
    }
    for (std::size_t t = 0; t < tile_equal.size(); ++t) {
      const Index<n> ti = cell_of<n>(t, tiles);
      ASSERT_EQ(cdr.grid.tile_uniform(ti), tile_equal[t]) << "tile " << t;
      (tile_equal[t] ? uniform : dense) += 1;
    }
  }
  EXPECT_GT(uniform, 0u) << "no uniform tile: the canonical check was vacuous";
  EXPECT_GT(dense, 0u) << "no dense tile: the values were not exercised";
}

TEST(Dense, RoundTrip1D) {
  round_trip<1>(401);
}
TEST(Dense, RoundTrip2D) {
  round_trip<2>(402);
}
TEST(Dense, RoundTrip3D) {
  round_trip<3>(403);
}
TEST(Dense, RoundTrip4D) {
  round_trip<4>(404);
}

TEST(Dense, UniformImageIsStoredUniform) {
  const Frame<3> frame = Frame<3>::make(1.0, Vec<3>{}, Index<3>{{70, 9, 65}});
  const std::vector<std::int32_t> values(static_cast<std::size_t>(frame.cell_count()), 1);
  const AnyImage any = image_from_dense<3>(ImageKind::tir, frame, 1, std::nullopt, values, "t");
  EXPECT_EQ(std::get<Tir<3>>(any).grid.dense_tiles(), 0);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Dense, BadInputNamesTheFieldAndTheCell) {
  const Frame<2> frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{3, 2}});
  std::vector<std::int32_t> values(6, 0);
  values[4] = 2;  // cell (1, 1)
  EXPECT_EQ(error_of([&] { image_from_dense<2>(ImageKind::tir, frame, 1, {}, values, "src"); }),
            "src: values: cell (1, 1) holds 2, outside the tir range -1..1");
  values[4] = 0;
  EXPECT_EQ(error_of([&] { image_from_dense<2>(ImageKind::bir, frame, -1, {}, values, "src"); }),
            "src: surround: must be 0 or 1 for a bir, got -1");
  EXPECT_EQ(error_of([&] { image_from_dense<2>(ImageKind::cdr, frame, 1, {}, values, "src"); }),
            "src: gamma, m: a cdr needs both");
  const Quant q = Quant::make(0.5, 3, 3);
  EXPECT_EQ(error_of([&] { image_from_dense<2>(ImageKind::cdr, frame, 2, q, values, "src"); }),
            "src: surround: must be -m or +m for a cdr (-3 or 3), got 2");
  values.pop_back();
  EXPECT_EQ(error_of([&] { image_from_dense<2>(ImageKind::cdr, frame, 3, q, values, "src"); }),
            "src: values: 5 values for 6 cells (3, 2)");
}

}  // namespace
}  // namespace cedar::test
