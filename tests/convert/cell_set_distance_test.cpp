// SPEC §6.1: the cell-set distance kernel against a brute-force oracle (every coarse centre
// against every fine box near it, exact integers on the doubled lattice) on random 1-D to 4-D
// images — blobs, thin and diagonal lines, touching corners, noise, uniform images, surround of
// either class, sizes not multiples of k — for k = 1..5 and random clip distances.
//
// Tolerance: the squared distance S = D²/(σ_f/2)² must equal the oracle's exactly (clipped at
// S_clip, which must satisfy (σ_f/2)·√S_clip ≥ Dmax exactly); the certified lower bound of D it
// gives must never exceed the exact D (checked exactly in MPFR) and must be within 2^-50
// (relative) of min(D, Dmax). The coarse cells just outside the grid (the surround ring, which the
// conversions check) are compared too, and 1 and 2 threads must agree bit for bit.

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "cedar/error.hpp"
#include "convert/cell_images.hpp"
#include "convert/cell_set_distance.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using detail::CellSetDistance;
using detail::ValueClass;

struct Tally {
  std::size_t cases = 0, cells = 0, positive = 0, clipped = 0, between = 0, mixed_tiles = 0;
};

template <int n>
Tir<n> image_of(const DenseImage<n>& dense, double sigma, const Vec<n>& origin) {
  Tir<n> t;
  t.frame = Frame<n>::make(sigma, origin, dense.size);
  t.grid = grid_of<n>(dense, 1);
  t.surround = dense.surround;
  return t;
}

template <int n>
void check_case(const DenseImage<n>& dense, double sigma, ValueClass cls, int k, double dmax,
                Tally& tally, const std::string& what) {
  SCOPED_TRACE(what);
  Vec<n> origin;
  for (int i = 0; i < n; ++i) origin[i] = 0.25 * i - 1.0;
  const Tir<n> fine = image_of<n>(dense, sigma, origin);
  const CellSetDistance<n> kernel(fine, cls, k, dmax);
  const double h = sigma / 2;  // exact (σ is not subnormal here)
  const std::int64_t clip = kernel.clip();
  // The clip is certified (h·√S_clip ≥ Dmax) and not needlessly large.
  ASSERT_TRUE(square_at_most(dmax, h, clip)) << "S_clip " << clip;
  EXPECT_LT(static_cast<long double>(clip - 1) * h * h,
            static_cast<long double>(dmax) * dmax * (1 + 1e-12L))
      << "S_clip " << clip;

  const auto in_class = [&](std::int32_t v) { return cls.contains(v); };
  const std::int64_t reach = static_cast<std::int64_t>(std::ceil(dmax / sigma)) + 2;
  const auto expected = [&](const Index<n>& q) {
    return std::min(brute_force_squared<n>(dense, in_class, k, q, reach), clip);
  };
  std::map<std::int64_t, int> seen;

  // The whole grid, on 1 and 2 threads.
  const Grid<n> one = detail::cell_set_distance<n>(kernel, Exec{.threads = 1});
  const Grid<n> two = detail::cell_set_distance<n>(kernel, Exec{.threads = 2});
  ASSERT_TRUE(one == two) << "1 and 2 threads differ";
  Index<n> coarse = kernel.coarse_size();
  for (int i = 0; i < n; ++i) ASSERT_EQ(coarse[i], (dense.size[i] + k - 1) / k);
  ASSERT_EQ(one.size(), coarse);
  const Index<n> zero{};
  bool failed = false;
  for_box<n>(zero, coarse, [&](const Index<n>& q) {
    if (failed) return;
    const std::int64_t s = one.get(q), e = expected(q);
    ++tally.cells;
    tally.positive += s > 0;
    tally.clipped += s == clip;
    tally.between += s > 0 && s < clip;
    seen[s] = 1;
    if (s != e) {
      failed = true;
      std::string at;
      for (int i = 0; i < n; ++i) at += " " + std::to_string(q[i]);
      ADD_FAILURE() << "coarse cell" << at << ": S = " << s << ", brute force " << e;
    }
  });
  if (failed) return;

  // tile() on every tile that holds a grid or ring cell (−1 ≤ q ≤ N), and its kind.
  Index<n> tlo, thi;
  for (int i = 0; i < n; ++i) {
    tlo[i] = -1;
    thi[i] = coarse[i] / 8 + 1;
  }
  typename CellSetDistance<n>::Workspace ws;
  std::vector<std::int32_t> values(static_cast<std::size_t>(Grid<n>::kTileCells));
  for_box<n>(tlo, thi, [&](const Index<n>& t) {
    if (failed) return;
    kernel.tile(t, values, ws);
    const auto kind = kernel.tile_kind(t);
    tally.mixed_tiles += kind == CellSetDistance<n>::Kind::mixed;
    for (int cell = 0; cell < Grid<n>::kTileCells && !failed; ++cell) {
      Index<n> q;
      bool near = true;
      for (int i = 0; i < n; ++i) {
        q[i] = 8 * t[i] + ((cell >> (3 * i)) & 7);
        near = near && q[i] >= -1 && q[i] <= coarse[i];
      }
      const std::int64_t s = values[static_cast<std::size_t>(cell)];
      if (kind == CellSetDistance<n>::Kind::zero && s != 0) failed = true;
      if (kind == CellSetDistance<n>::Kind::clipped && s != clip) failed = true;
      if (failed) {
        ADD_FAILURE() << "tile kind contradicts its values at cell " << cell << ": S = " << s;
        return;
      }
      if (!near) continue;
      const std::int64_t e = expected(q);
      seen[s] = 1;
      if (s != e) {
        failed = true;
        std::string at;
        for (int i = 0; i < n; ++i) at += " " + std::to_string(q[i]);
        ADD_FAILURE() << "tile(): coarse cell" << at << ": S = " << s << ", brute force " << e;
      }
    }
  });
  if (failed) return;

  // The certified lower bound of D from S: never above the exact D, within 2^-50 of it.
  for (const auto& [s, unused] : seen) {
    double lower;
    {
      const RoundingScope scope(RoundingScope::Mode::upward);
      lower = kernel.lower_bound(s);
    }
    ASSERT_LE(lower, dmax);
    if (s >= clip) {
      EXPECT_EQ(lower, dmax);  // D ≥ h·√S_clip ≥ Dmax
      continue;
    }
    EXPECT_TRUE(square_at_most(lower, h, s))
        << "lower bound " << lower << " above h*sqrt(" << s << ")";
    const long double exact = std::min(static_cast<long double>(h) * std::sqrt((long double)s),
                                       static_cast<long double>(dmax));
    EXPECT_GE(static_cast<long double>(lower), exact * (1 - 0x1p-50L)) << "S = " << s;
  }
  ++tally.cases;
}

const std::vector<ValueClass>& classes() {
  static const std::vector<ValueClass> all = {
      {0, std::numeric_limits<std::int32_t>::max()},  // TIR: not inside
      {std::numeric_limits<std::int32_t>::min(), 0},  // TIR: not outside
      {1, 1},
      {-1, -1},
      {0, 0}};
  return all;
}

template <int n>
void random_cases(std::uint64_t salt, std::size_t count, std::int64_t max_side,
                  double max_dmax_cells, int max_k = 5) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  Tally tally;
  const std::vector<double> sigmas = {1.0, 0.5, 0.25, 0.1, 0.3};
  for (std::size_t c = 0; c < count; ++c) {
    const int k = 1 + static_cast<int>(c % static_cast<std::size_t>(max_k));
    Index<n> size;
    for (int i = 0; i < n; ++i) {
      size[i] = 1 + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(max_side));
    }
    const std::vector<std::int32_t> palette =
        rng() % 2 ? std::vector<std::int32_t>{0, 1} : std::vector<std::int32_t>{-1, 0, 1};
    const std::int32_t surround = palette[rng() % palette.size()];
    const DenseImage<n> dense = random_image<n>(rng, size, palette, surround, 0);
    const ValueClass cls = classes()[rng() % classes().size()];
    const double sigma = sigmas[rng() % sigmas.size()];
    const double cells = 0.05 + max_dmax_cells * static_cast<double>(rng() % 1000) / 1000.0;
    const double dmax = cells * sigma;
    std::string what = "case " + std::to_string(c) + ": k " + std::to_string(k) + " size";
    for (int i = 0; i < n; ++i) what += " " + std::to_string(size[i]);
    what += " class [" + std::to_string(cls.lo) + ", " + std::to_string(cls.hi) + "] surround " +
            std::to_string(surround) + " sigma " + std::to_string(sigma) + " dmax " +
            std::to_string(dmax);
    check_case<n>(dense, sigma, cls, k, dmax, tally, what);
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_EQ(tally.cases, count);
  EXPECT_GT(tally.between, 8 * count) << "the cases should not all be trivial";
  EXPECT_GT(tally.mixed_tiles, count / 2);
  std::printf(
      "[ info ] n=%d: %zu cases, %zu coarse cells (%zu with D > 0, %zu of them below the clip)\n",
      n, tally.cases, tally.cells, tally.positive, tally.between);
}

TEST(CellSetDistance, MatchesBruteForce1D) {
  random_cases<1>(101, cases(200, 2000), 300, 30);
}
TEST(CellSetDistance, MatchesBruteForce2D) {
  random_cases<2>(102, cases(80, 800), 90, 8);
}
TEST(CellSetDistance, MatchesBruteForce3D) {
  random_cases<3>(103, cases(40, 400), 22, 6);
}
TEST(CellSetDistance, MatchesBruteForce4D) {
  random_cases<4>(104, cases(10, 100), 10, 4, 2);
}

// Images that span several chunks (so that the chunk-level decisions and the thread split are
// exercised), with blobs and lines of both classes.
TEST(CellSetDistance, SeveralChunks2D) {
  auto rng = rng_for(105);
  SCOPED_TRACE(seed_note());
  Tally tally;
  for (int c = 0; c < 6; ++c) {
    const int k = 1 + c % 3;
    const DenseImage<2> dense =
        random_image<2>(rng, Index<2>{{150 + c * 7, 131}}, {0, 1}, c % 2, 0, c % 2 ? 0 : 1);
    check_case<2>(dense, 0.5, ValueClass{1, 1}, k, 3.0, tally,
                  "several chunks " + std::to_string(c));
  }
}
TEST(CellSetDistance, SeveralChunks3D) {
  auto rng = rng_for(106);
  SCOPED_TRACE(seed_note());
  Tally tally;
  const DenseImage<3> dense = random_image<3>(rng, Index<3>{{70, 12, 9}}, {0, 1}, 0, 0, 0);
  check_case<3>(dense, 0.25, ValueClass{1, 1}, 1, 0.6, tally, "70 x 12 x 9");
  check_case<3>(dense, 0.25, ValueClass{0, 0}, 2, 0.9, tally, "70 x 12 x 9, k 2");
}

// Blocks too large for kMaxBlockCells are split into sub-blocks of 4, 2 or 1 coarse cells.
TEST(CellSetDistance, SubBlocks) {
  auto rng = rng_for(107);
  SCOPED_TRACE(seed_note());
  Tally tally;
  {
    const DenseImage<4> dense = random_image<4>(rng, Index<4>{{23, 9, 7, 6}}, {0, 1}, 1, 0, 0);
    const Tir<4> fine = image_of<4>(dense, 1.0, Vec<4>{});
    EXPECT_EQ(CellSetDistance<4>(fine, ValueClass{0, 0}, 5, 3.0).block_side(), 4);
    check_case<4>(dense, 1.0, ValueClass{0, 0}, 5, 3.0, tally, "4-D, k 5");
  }
  {
    const DenseImage<2> dense = random_image<2>(rng, Index<2>{{700, 650}}, {0, 1}, 0, 0, 0);
    const Tir<2> fine = image_of<2>(dense, 1.0, Vec<2>{});
    EXPECT_EQ(CellSetDistance<2>(fine, ValueClass{1, 1}, 300, 2.0).block_side(), 4);
    check_case<2>(dense, 1.0, ValueClass{1, 1}, 300, 2.0, tally, "2-D, k 300");
  }
}

TEST(CellSetDistance, RejectsBadArguments) {
  DenseImage<2> dense;
  dense.size = Index<2>{{4, 4}};
  dense.values.assign(16, 0);
  const Tir<2> fine = image_of<2>(dense, 1.0, Vec<2>{});
  const auto message = [&](int k, double dmax) -> std::string {
    try {
      (void)CellSetDistance<2>(fine, ValueClass{0, 0}, k, dmax);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(0, 1.0).find("coarsening factor k must be >= 1, got 0"), std::string::npos);
  EXPECT_NE(message(-3, 1.0).find("got -3"), std::string::npos);
  EXPECT_NE(message(1, 0.0).find("clip distance must be finite and > 0"), std::string::npos);
  EXPECT_NE(message(1, std::nan("")).find("clip distance"), std::string::npos);
  EXPECT_NE(message(1, 1e7).find("limit of the band computation"), std::string::npos);
  EXPECT_NE(message(100000, 1.0).find("more than the"), std::string::npos) << message(100000, 1);
}

}  // namespace
}  // namespace cedar::test
