// SPEC §6.5, seed Alg 15: CDR → TIR with refinement k. Whenever the CDR is correct for a shape
// (made by to_cdr from analytic primitives and CSG scenes), every −1 / +1 fine cell must lie
// inside / outside it: checked cell by cell against the exact distance or the brute-force
// oracle, in 2-D and 3-D, for several k, σ, δ and b; the TIR is proper (no face between −1 and
// +1); the seed's Fig 8.1 set-up is produced and checked; threads and shortcuts do not matter.

#include <gtest/gtest.h>

#include <chrono>

#include "convert/convert_fixtures.hpp"
#include "oracles/ball_union.hpp"

namespace cedar::test {
namespace {

/// Faces shared by a −1 and a +1 cell, over the domain and a ring of surround cells.
template <int n>
std::size_t opposite_faces(const Tir<n>& tir) {
  std::size_t count = 0;
  for_each_cell<n>(tir.frame, 1, [&](const Index<n>& p) {
    const std::int32_t a = tir.value(p);
    if (a == 0) return;
    for (int i = 0; i < n; ++i) {
      Index<n> q = p;
      ++q[i];
      if (a * tir.value(q) < 0) ++count;
    }
  });
  return count;
}

template <int n>
std::map<std::int32_t, std::int64_t> histogram(const Tir<n>& tir) {
  std::map<std::int32_t, std::int64_t> h;
  for_each_cell<n>(tir.frame, 0, [&](const Index<n>& p) { ++h[tir.value(p)]; });
  return h;
}

struct Totals {
  std::size_t decided = 0, cells = 0, images = 0;
};

template <int n>
void check_refinement(const Cdr<n>& cdr, int k, const oracle::Oracle& shape,
                      const oracle::BoundarySampler* boundary, std::mt19937_64& rng,
                      const std::string& what, Totals& totals) {
  const Tir<n> tir = to_tir<n>(cdr, k);
  ASSERT_EQ(tir.frame.sigma, cdr.frame.sigma / k) << what;
  ASSERT_EQ(tir.frame.origin, cdr.frame.origin) << what;
  for (int i = 0; i < n; ++i) ASSERT_EQ(tir.frame.size[i], k * cdr.frame.size[i]) << what;
  EXPECT_EQ(tir.surround, cdr.surround > 0 ? 1 : -1) << what;
  const CheckReport r = check_tir<n>(tir.frame, values_of<n>(tir), shape, boundary, rng);
  ASSERT_EQ(r.violated, 0u) << r.first << "\n" << what;
  ASSERT_EQ(opposite_faces<n>(tir), 0u) << what;
  const auto h = histogram<n>(tir);
  totals.decided += static_cast<std::size_t>(h.count(0) ? tir.frame.cell_count() - h.at(0)
                                                        : tir.frame.cell_count());
  totals.cells += static_cast<std::size_t>(tir.frame.cell_count());
  ++totals.images;
}

template <int n>
void check_primitives(std::uint64_t salt, const std::vector<double>& sigmas,
                      const std::vector<int>& ks) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  Totals totals;
  for (const std::string& kind : image_kinds(n)) {
    for (const double sigma : sigmas) {
      const double delta = sigma * static_cast<double>(1 + rng() % 3);
      const int bits = rng() % 2 ? 8 : 4;
      const int k = ks[rng() % ks.size()];
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, false);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, delta + 2 * sigma);
      const Cdr<n> cdr = to_cdr<n>(shape, frame, Quant::from_delta(delta, bits));
      const oracle::Oracle exact(scene["shape"], n);
      check_refinement<n>(cdr, k, exact, nullptr, rng,
                          scene.dump() + " sigma " + std::to_string(sigma) + " delta " +
                              std::to_string(delta) + " bits " + std::to_string(bits) + " k " +
                              std::to_string(k),
                          totals);
    }
  }
  // The refined TIR decides most cells (the band of zeros is about δ-independent and thin).
  EXPECT_GT(totals.decided * 10, totals.cells * 7) << totals.decided << " of " << totals.cells;
  std::printf("[ info ] n=%d: %zu images, %zu of %zu fine cells decided\n", n, totals.images,
              totals.decided, totals.cells);
}

// Issue 18, item 10: CDRs of dyadic primitives, whose distances fall exactly on the quantisation
// thresholds (so rad(u) equals the distance: balls touching the boundary) and whose boundaries
// pass through centres; refined with even and odd k, fine corners then lie on the boundary too.
template <int n>
void check_dyadic(std::uint64_t salt, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  Totals totals;
  std::size_t on_threshold = 0;
  const double sigma = 0.5, gamma = 1.0 / 16;
  const Quant q = Quant::make(gamma, 15, 5);
  for (int round = 0; round < rounds; ++round)
    for (const char* kind : {"ball", "box", "rounded_box", "capsule"}) {
      const nlohmann::json scene = oracle::dyadic_primitive_scene(n, kind, rng, sigma, gamma);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, q.delta() + 2 * sigma);
      const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
      const oracle::Oracle exact(scene["shape"], n);
      const int k = 1 + static_cast<int>(rng() % 4);
      check_refinement<n>(cdr, k, exact, nullptr, rng, scene.dump() + " k " + std::to_string(k),
                          totals);
      on_threshold += count_on_grid<n>(frame, exact, gamma / 2);
    }
  EXPECT_GT(on_threshold, 0u);
  std::printf(
      "[ info ] n=%d dyadic: %zu images, %zu of %zu fine cells decided, %zu centres at "
      "multiples of γ/2\n",
      n, totals.images, totals.decided, totals.cells, on_threshold);
}

TEST(CdrToTir, DyadicBoundariesOnTheGrid2D) {
  check_dyadic<2>(103, static_cast<int>(cases(3, 30)));
}
// 1-D: the farthest end of a fine cell can be the nearest boundary point of a coarse centre, so
// a ball exactly as large as the distance touches ∂A at a fine cell's end (a cell inside the
// closed ball but not the open one: it must stay 0).
TEST(CdrToTir, DyadicBoundariesOnTheGrid1D) {
  check_dyadic<1>(105, static_cast<int>(cases(6, 60)));
}
TEST(CdrToTir, DyadicBoundariesOnTheGrid3D) {
  check_dyadic<3>(104, static_cast<int>(cases(1, 10)));
}

// Issue 18, item 5: correct for every shape the CDR represents, not only the one it was made
// of. The smallest such shape is the union of the CDR's open interior balls β(q), the largest the
// complement of the union of its open exterior balls (oracle::BallUnion, SPEC §3.2); so every
// −1 (+1) fine cell's closed box must lie in the union of the interior (exterior) open balls.
// Checked exactly (integer arithmetic, every coordinate a multiple of a power of two) at the 3ⁿ
// points of every ±1 closed box — corners, edge and face midpoints, centre — over the domain and
// one coarse ring of the surround. γ = 2σ_f with k = 4 makes the radii odd multiples of σ_f, so
// boxes whose farthest corner lies exactly on a ball's sphere occur ((3, 4, 5) in 2-D, (1, 2, 2)
// in 3-D): inside the closed ball, not the open one. A shape made of the CDR's balls is where
// such a corner matters; the shape the CDR was made of almost never has its boundary there.
// A fine cell whose whole coarse cell lies in that cell's own ball (of the fine cell's sign) is
// covered at once (exactly: the farthest corner of the coarse box is inside the ball); the others
// — the band — are tested point by point.
template <int n>
void check_extremes(std::uint64_t salt, int rounds, const std::vector<double>& sigmas) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t images = 0, claims = 0, points = 0, by_own_ball = 0;
  for (int round = 0; round < rounds; ++round)
    for (const std::string& kind : image_kinds(n)) {
      const double sigma = sigmas[static_cast<std::size_t>(round) % sigmas.size()];
      const int k = std::array{4, 4, 2, 1}[rng() % 4];
      const double sigma_f = sigma / k;
      const double gamma = rng() % 3 ? 2 * sigma_f : sigma / 8;
      const auto m = static_cast<std::int64_t>(std::ceil((2 + rng() % 2) * sigma / gamma));
      const Quant q = Quant::make(gamma, m, 8);
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, false);
      const std::string what = scene.dump() + " sigma " + std::to_string(sigma) + " k " +
                               std::to_string(k) + " gamma " + std::to_string(gamma) + " m " +
                               std::to_string(m);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, q.delta() + 2 * sigma);
      const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
      const Tir<n> tir = to_tir<n>(cdr, k);
      std::array<double, n> origin;
      for (int i = 0; i < n; ++i) origin[i] = frame.origin[i];
      const oracle::BallUnion<n> balls(
          [&](const std::array<std::int64_t, n>& c) {
            Index<n> p;
            for (int i = 0; i < n; ++i) p[i] = c[i];
            return cdr.value(p);
          },
          origin, sigma, gamma, q.m, std::min(sigma_f, gamma) / 2);
      std::string failure;
      for_each_cell<n>(tir.frame, k, [&](const Index<n>& p) {
        const std::int32_t t = tir.value(p);
        if (t == 0 || !failure.empty()) return;
        ++claims;
        std::array<std::int64_t, n> coarse;
        std::array<double, n> lo, hi;
        for (int i = 0; i < n; ++i) {
          coarse[i] = p[i] >= 0 ? p[i] / k : -((-p[i] + k - 1) / k);
          lo[i] = frame.origin[i] + sigma * static_cast<double>(coarse[i]);
          hi[i] = lo[i] + sigma;
        }
        Index<n> cq;
        for (int i = 0; i < n; ++i) cq[i] = coarse[i];
        if ((cdr.value(cq) < 0) == (t < 0) && balls.ball_holds_box(coarse, lo, hi)) {
          ++by_own_ball;
          return;
        }
        for (int j = 0; j < static_cast<int>(std::pow(3, n)); ++j) {
          std::array<double, n> x;
          for (int i = 0, rest = j; i < n; ++i, rest /= 3) {
            x[i] = frame.origin[i] +
                   sigma_f * (static_cast<double>(p[i]) + static_cast<double>(rest % 3) / 2);
          }
          ++points;
          if (balls.covered(x, t)) continue;
          failure = cell_text<n>(p, tir.frame.centre_point(p), t) + ": the point (";
          for (int i = 0; i < n; ++i) failure += (i ? ", " : "") + std::to_string(x[i]);
          failure += std::string(") of its closed box is in no open ") +
                     (t < 0 ? "interior" : "exterior") + " ball of the CDR";
          return;
        }
      });
      ASSERT_TRUE(failure.empty()) << failure << "\n" << what;
      ++images;
    }
  EXPECT_GT(claims, 0u);
  std::printf(
      "[ info ] n=%d: %zu TIRs against the extreme shapes of their CDRs, %zu +-1 fine cells "
      "(%zu inside their coarse cell's own ball), %zu points in the union of the balls of their "
      "sign\n",
      n, images, claims, by_own_ball, points);
}

TEST(CdrToTir, CorrectForTheExtremeShapesTheCdrRepresents2D) {
  check_extremes<2>(111, static_cast<int>(cases(3, 30)), {0.25, 0.5});
}
TEST(CdrToTir, CorrectForTheExtremeShapesTheCdrRepresents3D) {
  check_extremes<3>(112, static_cast<int>(cases(1, 10)), {0.5});
}

TEST(CdrToTir, ExactPrimitivesAreConservative2D) {
  check_primitives<2>(101, {1.0, 0.5, 0.25}, {1, 2, 3, 4, 5});
}
TEST(CdrToTir, ExactPrimitivesAreConservative3D) {
  check_primitives<3>(102, {1.0}, {1, 2});
}

template <int n>
void check_csg(std::uint64_t salt, std::size_t scenes, double spacing, const std::vector<int>& ks) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  Totals totals;
  for (std::size_t s = 0; s < scenes; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<n>(rng);
    const Shape<n> shape = shape_of<n>(scene);
    const double sigma = s % 2 ? 0.5 : 0.25;
    const double delta = sigma * static_cast<double>(1 + s % 3);
    const int k = ks[s % ks.size()];
    const Frame<n> frame = frame_for<n>(shape, sigma, delta + 2 * sigma);
    const Cdr<n> cdr = to_cdr<n>(shape, frame, Quant::from_delta(delta, s % 3 ? 8 : 4));
    const oracle::Oracle weak(scene["shape"], n);
    const oracle::BoundarySampler boundary = sampler_for<n>(weak, frame, 1.0, spacing);
    check_refinement<n>(cdr, k, weak, &boundary, rng, scene.dump() + " k " + std::to_string(k),
                        totals);
  }
  EXPECT_GT(totals.decided * 2, totals.cells);
}

TEST(CdrToTir, CsgScenesAreConservative2D) {
  check_csg<2>(103, cases(30, 300), 1.0 / 32, {1, 2, 3, 4});
}
TEST(CdrToTir, CsgScenesAreConservative3D) {
  check_csg<3>(104, cases(4, 40), 0.125, {1, 2});
}

// The seed's Fig 8.1: the disk as a CDR (σ = 1, 16², m = 127, δ = 2) refined by k = 4 to a TIR
// of σ = ¼, 64².
TEST(CdrToTir, SeedFigure81) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  const Frame<2> frame = frame_covering<2>(*scene.domain, 1.0);
  ASSERT_EQ(frame.size[0], 16);
  const Quant q = Quant::from_delta(2.0, 8);
  ASSERT_EQ(q.m, 127);
  const Cdr<2> cdr = to_cdr<2>(scene.shape, frame, q);
  const Tir<2> tir = to_tir<2>(cdr, 4);
  EXPECT_EQ(tir.frame.sigma, 0.25);
  EXPECT_EQ(tir.frame.size[0], 64);
  EXPECT_EQ(tir.frame.size[1], 64);
  EXPECT_EQ(tir.surround, 1);
  auto rng = rng_for(105);
  const CheckReport r = check_tir<2>(tir.frame, values_of<2>(tir), exact, nullptr, rng);
  EXPECT_EQ(r.violated, 0u) << r.first;
  EXPECT_EQ(opposite_faces<2>(tir), 0u);
  auto h = histogram<2>(tir);
  // Direct from the shape at the same resolution, for comparison: the CDR's uncertain band
  // (γ/2 + σ²/(8·rad(m)) ≈ 0.07 mm a side, SPEC §5.3) adds few zeros to the cells the circle
  // crosses.
  const Tir<2> direct = to_tir<2>(scene.shape, tir.frame);
  auto d = histogram<2>(direct);
  EXPECT_GT(h[-1], 0);
  EXPECT_GT(h[1], 0);
  EXPECT_GE(h[0], d[0]);
  EXPECT_LE(h[0], 2 * d[0]);
  std::printf("[ info ] Fig 8.1: -1: %lld, 0: %lld, +1: %lld (from the shape: 0: %lld)\n",
              static_cast<long long>(h[-1]), static_cast<long long>(h[0]),
              static_cast<long long>(h[1]), static_cast<long long>(d[0]));
  // Every cell the CDR decides, the shape decides too (the CDR knows less than the shape).
  for_each_cell<2>(tir.frame, 1, [&](const Index<2>& p) {
    if (tir.value(p) != 0) {
      EXPECT_EQ(tir.value(p), direct.value(p)) << p[0] << ", " << p[1];
    }
  });
}

template <int n>
void check_equivalence(std::uint64_t salt, std::size_t count, double sigma) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  for (std::size_t s = 0; s < count; ++s) {
    const nlohmann::json scene = n == 2 || n == 3
                                     ? rasterizable_csg_scene<n>(rng)
                                     : oracle::random_primitive_scene(n, "ball", rng, false, false);
    SCOPED_TRACE(scene.dump());
    const Shape<n> shape = shape_of<n>(scene);
    const double delta = sigma * static_cast<double>(1 + s % 3);
    const Frame<n> frame = frame_for<n>(shape, sigma, delta + 2 * sigma);
    const Cdr<n> cdr = to_cdr<n>(shape, frame, Quant::from_delta(delta, s % 2 ? 8 : 3));
    const int k = 1 + static_cast<int>(s % 4);
    ConvertOptions one, two, flat;
    one.exec.threads = 1;
    two.exec.threads = 2;
    flat.prune = false;
    const Tir<n> a = to_tir<n>(cdr, k, one);
    ASSERT_TRUE(a == to_tir<n>(cdr, k, two)) << "k " << k;
    ASSERT_TRUE(a == to_tir<n>(cdr, k, flat)) << "k " << k;
  }
}

TEST(CdrToTir, ThreadsAndShortcutsDoNotMatter1D) {
  check_equivalence<1>(106, 12, 1.0 / 16);
}
TEST(CdrToTir, ThreadsAndShortcutsDoNotMatter2D) {
  check_equivalence<2>(107, cases(16, 160), 0.25);
}
TEST(CdrToTir, ThreadsAndShortcutsDoNotMatter3D) {
  check_equivalence<3>(108, cases(6, 60), 0.5);
}
TEST(CdrToTir, ThreadsAndShortcutsDoNotMatter4D) {
  check_equivalence<4>(109, 2, 2.0);
}

TEST(CdrToTir, RejectsBadInput) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  Cdr<2> cdr =
      to_cdr<2>(scene.shape, frame_covering<2>(*scene.domain, 1.0), Quant::from_delta(2.0, 8));
  EXPECT_THROW((void)to_tir<2>(cdr, 0), Error);
  cdr.surround = 0;
  EXPECT_THROW((void)to_tir<2>(cdr, 2), Error);
}

// An interior surround (the complement of a ball) refines to −1 outside.
TEST(CdrToTir, InteriorSurround) {
  const auto hole = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"complement": {"ball": {"center": [5, 5], "radius": 2}}}})",
      "hole");
  const Frame<2> frame = frame_around<2>(complement<2>(hole.shape), 0.5, 2.0);
  const Cdr<2> cdr = to_cdr<2>(hole.shape, frame, Quant::from_delta(1.0, 8));
  ASSERT_EQ(cdr.surround, -127);
  const Tir<2> tir = to_tir<2>(cdr, 3);
  EXPECT_EQ(tir.surround, -1);
  auto rng = rng_for(110);
  const oracle::Oracle exact(
      nlohmann::json::parse(R"({"complement": {"ball": {"center": [5, 5], "radius": 2}}})"), 2);
  const CheckReport r = check_tir<2>(tir.frame, values_of<2>(tir), exact, nullptr, rng);
  EXPECT_EQ(r.violated, 0u) << r.first;
}

// Cell sizes and origins that are not dyadic (centres and fine edges are not doubles; σ/3 is
// rounded): still conservative, at the outer corners of the cells' enclosures.
TEST(CdrToTir, NonDyadicFrames) {
  auto rng = rng_for(111);
  for (int s = 0; s < 6; ++s) {
    const nlohmann::json scene = oracle::random_primitive_scene(2, "ball", rng, true, false);
    const Shape<2> shape = shape_of<2>(scene);
    const double sigma = s % 2 ? 0.3 : 0.7;
    Frame<2> frame = frame_for<2>(shape, sigma, 3 * sigma);
    frame.origin[0] -= 0.1;
    frame.origin[1] += 0.01;
    frame.size[0] += 1;
    const Cdr<2> cdr = to_cdr<2>(shape, frame, Quant::from_delta(2 * sigma, 8));
    const oracle::Oracle exact(scene["shape"], 2);
    for (const int k : {2, 3, 7}) {
      const Tir<2> tir = to_tir<2>(cdr, k);
      const CheckReport r = check_tir<2>(tir.frame, values_of<2>(tir), exact, nullptr, rng);
      ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump() << " k " << k;
      ASSERT_EQ(opposite_faces<2>(tir), 0u);
      ConvertOptions flat;
      flat.prune = false;
      ASSERT_TRUE(tir == to_tir<2>(cdr, k, flat));
    }
  }
}

// Cost follows the band: a 3-D ball refined to 256³ fine cells. Timed for information only.
TEST(CdrToTir, LargeBallFollowsTheBand) {
  const auto s = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 6}}})", "ball");
  const Frame<3> frame = frame_covering<3>(Box<3>{{{0, 0, 0}}, {{16, 16, 16}}}, 0.25);
  const Cdr<3> cdr = to_cdr<3>(s.shape, frame, Quant::from_delta(0.5, 8));
  const auto start = std::chrono::steady_clock::now();
  const Tir<3> tir = to_tir<3>(cdr, 4);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(tir.frame.size[0], 256);
  EXPECT_GT(tir.grid.uniform_tiles(), tir.grid.dense_tiles());
  std::printf("[ info ] 64^3 CDR -> 256^3 TIR: %.3f s, %lld dense tiles of %lld\n", seconds,
              static_cast<long long>(tir.grid.dense_tiles()),
              static_cast<long long>(tir.grid.tile_count()));
}

}  // namespace
}  // namespace cedar::test
