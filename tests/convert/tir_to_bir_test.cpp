// SPEC §6.6, seed §5.2: TIR → BIR by dilation. No zero is left and ±1 cells keep their class;
// the result equals a plain, whole-image implementation of the rounds (given the library's tie
// choices, which must be one of the two signs); it does not depend on the number of threads,
// depends on the seed only through ties; an all-zero image takes the surround's class.

#include <gtest/gtest.h>

#include <chrono>

#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

template <int n>
std::int64_t linear(const Frame<n>& f, const Index<n>& p) {
  std::int64_t k = 0;
  for (int i = n - 1; i >= 0; --i) k = k * f.size[i] + p[i];
  return k;
}

/// The rounds of SPEC §6.6 over the whole image, one cell at a time. Cells in P⁺ ∩ P⁻ take the
/// value `bir` gives them (the library's seeded choice); returns the number of such ties, and
/// counts the cells where `bir` differs from the rounds.
template <int n>
std::size_t reference_dilation(const Tir<n>& tir, const Bir<n>& bir, std::size_t& mismatches) {
  const Frame<n>& f = tir.frame;
  std::vector<std::int8_t> state(static_cast<std::size_t>(f.cell_count()));
  for_each_cell<n>(f, 0, [&](const Index<n>& p) {
    state[static_cast<std::size_t>(linear<n>(f, p))] = static_cast<std::int8_t>(tir.value(p));
  });
  const auto at = [&](const Index<n>& p) -> std::int32_t {
    return f.contains(p) ? state[static_cast<std::size_t>(linear<n>(f, p))] : tir.surround;
  };
  std::size_t ties = 0;
  while (true) {
    std::vector<std::pair<std::int64_t, std::int8_t>> changes;
    for_each_cell<n>(f, 0, [&](const Index<n>& p) {
      if (at(p) != 0) return;
      bool plus = false, minus = false;
      for (int i = 0; i < n; ++i) {
        for (const int side : {-1, 1}) {
          Index<n> q = p;
          q[i] += side;
          plus = plus || at(q) == 1;
          minus = minus || at(q) == -1;
        }
      }
      if (!plus && !minus) return;
      std::int8_t v = plus ? 1 : -1;
      if (plus && minus) {
        ++ties;
        v = bir.value(p) == 1 ? -1 : 1;
      }
      changes.emplace_back(linear<n>(f, p), v);
    });
    if (changes.empty()) break;
    for (const auto& [k, v] : changes) state[static_cast<std::size_t>(k)] = v;
  }
  mismatches = 0;
  for_each_cell<n>(f, 0, [&](const Index<n>& p) {
    std::int32_t v = at(p);
    if (v == 0) v = tir.surround < 0 ? -1 : 1;  // unreachable zeros: the surround's class
    if (bir.value(p) != (v < 0 ? 1 : 0)) ++mismatches;
  });
  return ties;
}

/// The BIR keeps every ±1 cell's class, has only 0/1, and the surround maps.
template <int n>
void check_classes(const Tir<n>& tir, const Bir<n>& bir) {
  ASSERT_EQ(bir.frame, tir.frame);
  ASSERT_EQ(bir.surround, tir.surround == -1 ? 1 : 0);
  std::size_t bad = 0;
  for_each_cell<n>(tir.frame, 0, [&](const Index<n>& p) {
    const std::int32_t t = tir.value(p), b = bir.value(p);
    if ((b != 0 && b != 1) || (t == -1 && b != 1) || (t == 1 && b != 0)) ++bad;
  });
  ASSERT_EQ(bad, 0u);
}

/// A random TIR: blobs of −1 and +1 in a sea of zeros (or the other way round), random size.
template <int n>
Tir<n> random_tir(std::mt19937_64& rng, std::int64_t max_side) {
  Index<n> size;
  for (int i = 0; i < n; ++i)
    size[i] = 1 + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(max_side));
  Tir<n> t;
  t.frame = Frame<n>::make(0.5, Vec<n>{}, size);
  t.surround = rng() % 2 ? 1 : -1;
  t.grid = Grid<n>(size, 1, 0);
  const int zero_percent = static_cast<int>(rng() % 100);
  for_each_cell<n>(t.frame, 0, [&](const Index<n>& p) {
    const int r = static_cast<int>(rng() % 100);
    if (r >= zero_percent) t.grid.set(p, r % 2 ? 1 : -1);
  });
  return t;
}

template <int n>
void check_random(std::uint64_t salt, std::size_t count, std::int64_t max_side) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t ties = 0;
  for (std::size_t s = 0; s < count; ++s) {
    const Tir<n> tir = random_tir<n>(rng, max_side);
    const std::uint64_t seed = rng();
    const Bir<n> bir = to_bir<n>(tir, {.seed = seed});
    check_classes<n>(tir, bir);
    std::size_t mismatches = 0;
    ties += reference_dilation<n>(tir, bir, mismatches);
    ASSERT_EQ(mismatches, 0u) << "image " << s;
  }
  EXPECT_GT(ties, 0u);
}

TEST(TirToBir, MatchesTheRounds1D) {
  check_random<1>(201, cases(200, 2000), 100);
}
TEST(TirToBir, MatchesTheRounds2D) {
  check_random<2>(202, cases(100, 1000), 40);
}
TEST(TirToBir, MatchesTheRounds3D) {
  check_random<3>(203, cases(30, 300), 20);
}
TEST(TirToBir, MatchesTheRounds4D) {
  check_random<4>(204, cases(6, 60), 10);
}

// TIRs of shapes (from the shape, and refined from a CDR): the band of zeros is dilated away.
template <int n>
void check_shapes(std::uint64_t salt, std::size_t count, double sigma) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  for (std::size_t s = 0; s < count; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<n>(rng);
    const Shape<n> shape = shape_of<n>(scene);
    const Frame<n> frame = frame_for<n>(shape, sigma, 3 * sigma);
    const Tir<n> direct = to_tir<n>(shape, frame);
    const Cdr<n> cdr = to_cdr<n>(shape, frame, Quant::from_delta(2 * sigma, 8));
    const Tir<n> refined = to_tir<n>(cdr, 2);
    for (const Tir<n>* tir : {&direct, &refined}) {
      const Bir<n> bir = to_bir<n>(*tir, {.seed = s});
      check_classes<n>(*tir, bir);
      std::size_t mismatches = 0;
      reference_dilation<n>(*tir, bir, mismatches);
      ASSERT_EQ(mismatches, 0u) << scene.dump();
    }
  }
}

TEST(TirToBir, ShapeTirs2D) {
  check_shapes<2>(205, cases(20, 200), 0.25);
}
TEST(TirToBir, ShapeTirs3D) {
  check_shapes<3>(206, cases(4, 40), 0.5);
}

/// Stripes −1, 0, +1, 0, … along axis 0: every zero touches both signs, a tie.
template <int n>
Tir<n> striped(const Index<n>& size) {
  Tir<n> t;
  t.frame = Frame<n>::make(1.0, Vec<n>{}, size);
  t.surround = 1;
  t.grid = Grid<n>(size, 1, 0);
  for_each_cell<n>(t.frame, 0, [&](const Index<n>& p) {
    const std::int64_t r = p[0] % 4;
    if (r == 0) t.grid.set(p, -1);
    if (r == 2) t.grid.set(p, 1);
  });
  return t;
}

ConvertOptions seeded(const ConvertOptions& options, std::uint64_t seed) {
  ConvertOptions o = options;
  o.seed = seed;
  return o;
}

TEST(TirToBir, ThreadsDoNotMatterAndTheSeedDecidesTies) {
  ConvertOptions one, two;
  one.exec.threads = 1;
  two.exec.threads = 2;
  const Tir<2> ties = striped<2>(Index<2>{{150, 70}});
  const Bir<2> a = to_bir<2>(ties, seeded(one, 7));
  EXPECT_TRUE(a == to_bir<2>(ties, seeded(two, 7)));
  EXPECT_TRUE(a == to_bir<2>(ties, seeded(one, 7)));
  const Bir<2> b = to_bir<2>(ties, seeded(two, 8));
  EXPECT_FALSE(a == b);
  check_classes<2>(ties, a);
  check_classes<2>(ties, b);
  // Without ties the seed does not matter.
  auto rng = rng_for(207);
  for (int s = 0; s < 10; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<3>(rng);
    const Shape<3> shape = shape_of<3>(scene);
    const Tir<3> tir = to_tir<3>(shape, frame_for<3>(shape, 0.25, 0.75));
    const Bir<3> x = to_bir<3>(tir, seeded(one, 1));
    ASSERT_TRUE(x == to_bir<3>(tir, seeded(two, 1))) << scene.dump();
  }
  const Tir<3> ties3 = striped<3>(Index<3>{{70, 33, 20}});
  EXPECT_TRUE(to_bir<3>(ties3, seeded(one, 3)) == to_bir<3>(ties3, seeded(two, 3)));
  EXPECT_FALSE(to_bir<3>(ties3, seeded(one, 3)) == to_bir<3>(ties3, seeded(one, 4)));
}

TEST(TirToBir, AllZeroTakesTheSurroundsClass) {
  for (const std::int32_t surround : {-1, 1}) {
    Tir<2> t;
    t.frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{300, 130}});
    t.surround = surround;
    t.grid = Grid<2>(t.frame.size, 1, 0);
    const Bir<2> b = to_bir<2>(t);
    EXPECT_EQ(b.surround, surround < 0 ? 1 : 0);
    std::size_t other = 0;
    for_each_cell<2>(t.frame, 0, [&](const Index<2>& p) { other += b.value(p) != b.surround; });
    EXPECT_EQ(other, 0u);
    EXPECT_EQ(b.grid.dense_tiles(), 0);
  }
  // With no class at all (an invalid surround 0): exterior.
  Tir<3> t;
  t.frame = Frame<3>::make(1.0, Vec<3>{}, Index<3>{{9, 10, 11}});
  t.surround = 0;
  t.grid = Grid<3>(t.frame.size, 1, 0);
  const Bir<3> b = to_bir<3>(t);
  EXPECT_EQ(b.surround, 0);
  EXPECT_EQ(b.grid.get(Index<3>{{4, 5, 6}}), 0);
}

TEST(TirToBir, SmallHandExample) {
  Tir<1> t;
  t.frame = Frame<1>::make(1.0, Vec<1>{}, Index<1>{{5}});
  t.surround = 1;
  t.grid = Grid<1>(t.frame.size, 1, 0);
  t.grid.set(Index<1>{{0}}, -1);
  // −1 0 0 0 0 | +1: round 1 makes cell 1 −1 and cell 4 +1; round 2 cell 2 −1, cell 3 +1.
  const Bir<1> b = to_bir<1>(t);
  const std::vector<std::int32_t> expected = {1, 1, 1, 0, 0};
  for (std::int64_t x = 0; x < 5; ++x)
    EXPECT_EQ(b.value(Index<1>{{x}}), expected[static_cast<std::size_t>(x)]) << x;
}

// The work follows the band of zeros: a 3-D TIR of 384³ cells. Timed for information only.
TEST(TirToBir, LargeTirFollowsTheBand) {
  const auto s = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 6}}})", "ball");
  const Frame<3> frame = frame_covering<3>(Box<3>{{{0, 0, 0}}, {{16, 16, 16}}}, 1.0 / 24);
  const Cdr<3> cdr = to_cdr<3>(s.shape, frame_covering<3>(Box<3>{{{0, 0, 0}}, {{16, 16, 16}}}, 0.5),
                               Quant::from_delta(1.0, 8));
  const Tir<3> tir = to_tir<3>(cdr, 12);  // a thick band of zeros: the CDR's uncertainty
  ASSERT_EQ(tir.frame.size[0], frame.size[0]);
  const auto start = std::chrono::steady_clock::now();
  const Bir<3> bir = to_bir<3>(tir);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(bir.value(Index<3>{{192, 192, 192}}), 1);
  EXPECT_EQ(bir.value(Index<3>{{0, 0, 0}}), 0);
  std::printf("[ info ] 384^3 TIR (%lld dense tiles) -> BIR: %.3f s\n",
              static_cast<long long>(tir.grid.dense_tiles()), seconds);
}

}  // namespace
}  // namespace cedar::test
