// SPEC §6.3, seed §7.3 and Alg 14: TIR → CDR with coarsening k is correct for every shape the TIR
// represents. TIRs are made with to_tir of analytic shapes (every primitive kind under random
// rigid motions and scales, some with tolerances) and of random CSG scenes; every coarse cell and
// a ring of surround cells is checked against the exact distance (check_cdr_exact) or, for CSG,
// the brute-force boundary sampler (check_cdr_weak), for several k, σ, δ and b, in 2-D and 3-D.
// Outputs are consistent (check_consistent); 1 and 2 threads agree bit for bit; the seed's
// Fig 7.2 set-up (the disk as a TIR at σ = ¼, 64² → CDR σ = 1, 16², m = 127, δ = 2) is produced and
// checked.

#include <gtest/gtest.h>

#include "cedar/error.hpp"
#include "cedar/properties.hpp"
#include "convert/cell_images.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

struct Tally {
  std::size_t images = 0, checked = 0, undecided = 0, loose = 0;
};

ConvertOptions threads(int count) {
  ConvertOptions o;
  o.exec.threads = count;
  return o;
}

// The checks every produced CDR must pass, whatever its source.
template <int n>
void check_consistent_and_threads(const Tir<n>& tir, int k, const Quant& q, const Cdr<n>& cdr,
                                  bool compare_threads) {
  const PropertyReport consistent = check_consistent<n>(cdr);
  EXPECT_EQ(consistent.violated, 0) << (consistent.worst.empty() ? "" : consistent.worst[0].what);
  EXPECT_EQ(consistent.undecided, 0);
  if (compare_threads) {
    EXPECT_TRUE(cdr == to_cdr<n>(tir, k, q, threads(2))) << "1 vs 2 threads";
  }
}

template <int n>
void check_primitives(std::uint64_t salt, const std::vector<double>& fine_sigmas, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  Tally tally;
  const std::vector<int> bits = {2, 4, 8, 16};
  for (int round = 0; round < rounds; ++round) {
    for (const std::string& kind : image_kinds(n)) {
      const double sigma_f = fine_sigmas[rng() % fine_sigmas.size()];
      const int k = 1 + static_cast<int>(rng() % 5);
      const double sigma = sigma_f * k;
      const double delta = sigma * static_cast<double>(1 + rng() % 3) / (rng() % 2 ? 1 : 2);
      const Quant q = Quant::from_delta(delta, bits[rng() % bits.size()]);
      const bool tolerances = rng() % 4 == 0;
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, tolerances);
      SCOPED_TRACE(scene.dump() + " sigma_f " + std::to_string(sigma_f) + " k " +
                   std::to_string(k) + " delta " + std::to_string(delta) + " m " +
                   std::to_string(q.m));
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> fine = frame_for<n>(shape, sigma_f, delta + 2 * sigma);
      const Tir<n> tir = to_tir<n>(shape, fine);
      const Cdr<n> cdr = to_cdr<n>(tir, k, q, threads(1));
      ASSERT_TRUE(check_exact_centres<n>(cdr.frame));
      EXPECT_EQ(cdr.surround, q.m);
      // Correct for every shape the TIR represents: for a tolerance scene, for several members.
      for (int member = 0; member < (tolerances ? 3 : 1); ++member) {
        const oracle::Oracle exact(
            tolerances ? oracle::instantiate(scene["shape"], n, rng) : scene["shape"], n);
        const CheckReport r = check_cdr_exact<n>(cdr.frame, q, values_of<n>(cdr), exact);
        ASSERT_EQ(r.violated, 0u) << r.first;
        tally.checked += r.checked;
        tally.undecided += r.undecided;
        tally.loose += r.loose;
      }
      check_consistent_and_threads<n>(tir, k, q, cdr, round == 0);
      ++tally.images;
    }
  }
  EXPECT_GT(tally.checked, tally.images * 20);
  EXPECT_LE(tally.undecided * 1000, tally.checked);
  std::printf(
      "[ info ] n=%d: %zu CDRs, %zu claims checked, %zu undecided, %zu cells could gain a step "
      "(a TIR knows the shape only to σ_f)\n",
      n, tally.images, tally.checked, tally.undecided, tally.loose);
}

// Issue 18, item 10: TIRs of dyadic primitives (faces of boxes on fine cell faces, boundaries
// through fine centres and vertices), coarsened with even and odd k and γ = σ_f/2, so that the
// exact shape's distances fall on multiples of γ/2 (the thresholds among them); every claim
// against the exact distance. (The distances D to the cell sets themselves — odd multiples of
// σ_f/2 = γ here — are never thresholds with this γ; TirToCdr.ExtremeShapesExactly* ties those.)
template <int n>
void check_dyadic(std::uint64_t salt, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t checked = 0, on_threshold = 0;
  for (int round = 0; round < rounds; ++round)
    for (const char* kind : {"ball", "box", "rounded_box", "capsule"}) {
      const double sigma_f = round % 2 ? 0.5 : 0.25;
      const int k = 1 + static_cast<int>(rng() % 4);
      const Quant q = Quant::make(sigma_f / 2, 4 * k, 8);
      const nlohmann::json scene = oracle::dyadic_primitive_scene(n, kind, rng, sigma_f, q.gamma);
      SCOPED_TRACE(scene.dump() + " sigma_f " + std::to_string(sigma_f) + " k " +
                   std::to_string(k));
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> fine = frame_for<n>(shape, sigma_f, q.delta() + 2 * sigma_f * k);
      const Tir<n> tir = to_tir<n>(shape, fine);
      const Cdr<n> cdr = to_cdr<n>(tir, k, q, threads(1));
      const oracle::Oracle exact(scene["shape"], n);
      const CheckReport r = check_cdr_exact<n>(cdr.frame, q, values_of<n>(cdr), exact);
      ASSERT_EQ(r.violated, 0u) << r.first;
      checked += r.checked;
      // Coarse values exactly on a threshold: the distance bound D(c) itself is a multiple of
      // σ_f/2 = γ along an axis; count the coarse centres the exact distance puts there.
      on_threshold += count_on_grid<n>(cdr.frame, exact, q.gamma / 2);
    }
  EXPECT_GT(on_threshold, 0u);
  EXPECT_GT(checked, 0u);
  std::printf("[ info ] n=%d dyadic: %zu claims, %zu coarse centres at multiples of γ/2\n", n,
              checked, on_threshold);
}

TEST(TirToCdr, DyadicBoundariesOnTheGrid2D) {
  check_dyadic<2>(307, static_cast<int>(cases(3, 30)));
}
TEST(TirToCdr, DyadicBoundariesOnTheGrid3D) {
  check_dyadic<3>(308, static_cast<int>(cases(1, 10)));
}

TEST(TirToCdr, ExactPrimitivesAreCorrect2D) {
  check_primitives<2>(301, {0.5, 0.25, 0.125}, static_cast<int>(cases(15, 150)));
}
TEST(TirToCdr, ExactPrimitivesAreCorrect3D) {
  check_primitives<3>(302, {0.5, 0.25}, static_cast<int>(cases(2, 20)));
}

template <int n>
void check_csg(std::uint64_t salt, std::size_t scenes, double spacing) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t checked = 0;
  for (std::size_t s = 0; s < scenes; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<n>(rng);
    SCOPED_TRACE(scene.dump());
    const Shape<n> shape = shape_of<n>(scene);
    const double sigma_f = s % 2 ? 0.25 : 0.125;
    const int k = 1 + static_cast<int>(s % 4);
    const double delta = 2 * sigma_f * k;
    const Quant q = Quant::from_delta(delta, s % 3 ? 8 : 4);
    const Frame<n> fine = frame_for<n>(shape, sigma_f, delta + 2 * sigma_f * k);
    const Tir<n> tir = to_tir<n>(shape, fine);
    const Cdr<n> cdr = to_cdr<n>(tir, k, q, threads(1));
    const oracle::Oracle weak(scene["shape"], n);
    const oracle::BoundarySampler boundary = sampler_for<n>(weak, cdr.frame, 2 * delta, spacing);
    const CheckReport r = check_cdr_weak<n>(cdr.frame, q, values_of<n>(cdr), boundary);
    ASSERT_EQ(r.violated, 0u) << r.first;
    checked += r.checked;
    check_consistent_and_threads<n>(tir, k, q, cdr, s < 3);
  }
  EXPECT_GT(checked, scenes * 10);
}

TEST(TirToCdr, CsgScenesAreCorrect2D) {
  check_csg<2>(303, cases(30, 300), 1.0 / 32);
}
TEST(TirToCdr, CsgScenesAreCorrect3D) {
  check_csg<3>(304, cases(6, 60), 0.125);
}

// Issue 18, item 5: correct for EVERY shape the TIR represents, not only the one it was made of.
// The two extreme shapes a (proper) TIR T represents — as close as they may come to the claims:
//   A_max = ⋃(−1 cells ⊕ ε) ∪ ⋃(0 cells ⊖ ε)      the interior as large as T allows,
//   A_min = (domain ⊖ ε) ∖ (⋃(+1 cells ⊕ ε) ∪ ⋃(0 cells ⊖ ε))   the interior as small,
// (ε = σ_f·2⁻²⁰; no −1 cell touches a +1 cell, so int T ⊆ int A and ext T ⊆ ext A for both) are
// built as shapes and the CDR is checked against them by check_correct (src/verify): the union
// is exact outside itself, so A_max decides every exterior claim — the boundary now lies at the
// far side of the 0 cells, where the TIR's own shape never had it — and A_min, a difference, is
// exact inside and decides every interior claim. No violation may appear.
template <int n>
Shape<n> box_of_cell(const Frame<n>& frame, const Index<n>& p, double half) {
  IBox<n> half_box;
  for (int i = 0; i < n; ++i) half_box[i] = Interval(half);
  return box<n>(frame.centre(p), half_box);
}

template <int n>
void check_adversarial(std::uint64_t salt, const std::vector<double>& fine_sigmas, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t images = 0, exterior_decided = 0, interior_decided = 0;
  for (int round = 0; round < rounds; ++round) {
    for (const std::string& kind : image_kinds(n)) {
      const double sigma_f = fine_sigmas[rng() % fine_sigmas.size()];
      const int k = 1 + static_cast<int>(rng() % 3);
      const double sigma = sigma_f * k;
      const Quant q = Quant::from_delta(sigma * static_cast<double>(1 + rng() % 3), 8);
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, false);
      SCOPED_TRACE(scene.dump() + " sigma_f " + std::to_string(sigma_f) + " k " +
                   std::to_string(k) + " m " + std::to_string(q.m));
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> fine = frame_for<n>(shape, sigma_f, q.delta() + 2 * sigma);
      const Tir<n> tir = to_tir<n>(shape, fine);
      ASSERT_EQ(tir.surround, 1);
      const Cdr<n> cdr = to_cdr<n>(tir, k, q, threads(1));
      const double eps = sigma_f * 0x1p-20;
      std::vector<Shape<n>> grown_in, grown_out;  // A_max's parts, the parts A_min leaves out
      for_each_cell<n>(fine, 0, [&](const Index<n>& p) {
        const std::int32_t t = tir.value(p);
        if (t == 0) {
          grown_in.push_back(box_of_cell<n>(fine, p, sigma_f / 2 - eps));
          grown_out.push_back(box_of_cell<n>(fine, p, sigma_f / 2 - eps));
        } else {
          (t < 0 ? grown_in : grown_out).push_back(box_of_cell<n>(fine, p, sigma_f / 2 + eps));
        }
      });
      std::int64_t positive = 0, negative = 0, coarse = 0;
      for_each_cell<n>(cdr.frame, 0, [&](const Index<n>& p) {
        ++coarse;
        const std::int32_t u = cdr.value(p);
        positive += u > 0;
        negative += u < 0;
      });
      // check_correct walks the whole union for every coarse cell: keep the images small.
      const auto work = static_cast<double>(coarse) *
                        static_cast<double>(std::max(grown_in.size(), grown_out.size()));
      if (work > 2e6) continue;
      ASSERT_FALSE(grown_in.empty());
      const Shape<n> a_max = unite<n>(grown_in);
      IBox<n> domain_centre, domain_half;
      for (int i = 0; i < n; ++i) {
        const double lo = fine.origin[i];
        const double hi = fine.origin[i] + static_cast<double>(fine.size[i]) * sigma_f;
        domain_centre[i] = Interval(lo / 2 + hi / 2);
        domain_half[i] = Interval(hi / 2 - lo / 2 - eps);
      }
      const Shape<n> a_min =
          difference<n>(box<n>(domain_centre, domain_half), {unite<n>(grown_out)});
      const PropertyReport big = check_correct<n>(cdr, a_max);
      const PropertyReport small = check_correct<n>(cdr, a_min);
      ASSERT_EQ(big.violated, 0) << "against A_max: " << big.worst.at(0).what;
      ASSERT_EQ(small.violated, 0) << "against A_min: " << small.worst.at(0).what;
      // Each extreme decides the claims of its exact side.
      EXPECT_GE(big.checked - big.undecided, positive) << "A_max decides every exterior claim";
      EXPECT_GE(small.checked - small.undecided, negative) << "A_min decides every interior claim";
      exterior_decided += static_cast<std::size_t>(big.checked - big.undecided);
      interior_decided += static_cast<std::size_t>(small.checked - small.undecided);
      ++images;
    }
  }
  EXPECT_GE(images, static_cast<std::size_t>(rounds) * image_kinds(n).size() / 2);
  std::printf(
      "[ info ] n=%d: %zu CDRs against their TIRs' extreme shapes, %zu exterior and %zu "
      "interior claims decided\n",
      n, images, exterior_decided, interior_decided);
}

// check_correct walks the whole union of cell boxes for every coarse cell, and 3-D images of the
// random primitives cost minutes that way; the 3-D test below decides the same claims exactly by
// brute force on the doubled lattice.
TEST(TirToCdr, CorrectForTheExtremeShapesTheTirRepresents2D) {
  check_adversarial<2>(305, {0.5, 0.25}, static_cast<int>(cases(2, 20)));
}

// The same extremes by exact distances (ε → 0): an interior claim u < 0 at a coarse centre c holds
// for A_min iff c is off the closed 0 and +1 cells and their distance D satisfies γ(|u| − ½) ≤ D
// (the nearest point of those cells is on ∂A_min, or arbitrarily near it); an exterior claim
// likewise with the −1 and 0 cells and A_max. On the doubled lattice D = (σ_f/2)·√S, S an
// integer (brute_force_squared, tests/convert/cell_images.hpp: every cell within reach, surround
// included), compared with the claim exactly (MPFR). These extremes are as near as the TIR
// allows, so the claims must also be tight for them: a |u| < m that could grow by a step (D ≥
// γ(|u| + ½)) fails unless D is within 1e-12 of that threshold (rounding) — the check the
// made-from shape cannot make (a TIR knows it only to σ_f). Two thirds of the cases tie D to the
// thresholds: γ = σ_f for odd k (coarse centres on fine centres, axis distances to the cells odd
// multiples of σ_f/2 = γ(j − ½)), γ = 2σ_f for even k (centres on fine vertices, axis distances
// multiples of σ_f, the odd ones γ(j − ½)); the bound of a perfect square S is then exact, no
// rounding excuses a loose cell there, and such cells are counted (the test fails without any).
// An over-claim at exact ties only (`quantiser_tie`) is caught here and by no test against the
// made-from shape, whose boundary lies inside the 0 cells, beyond D. Every coarse cell and two
// rings of surround cells.
template <int n>
void check_extremes_exactly(std::uint64_t salt, const std::vector<double>& fine_sigmas,
                            int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t images = 0, claims = 0, interior = 0, exterior = 0, by_rounding = 0, band = 0;
  std::size_t ties = 0;
  for (int round = 0; round < rounds; ++round) {
    for (const std::string& kind : image_kinds(n)) {
      const double sigma_f = fine_sigmas[rng() % fine_sigmas.size()];
      const int k = 1 + static_cast<int>(rng() % 3);
      const double sigma = sigma_f * k;
      const double delta = sigma * static_cast<double>(1 + rng() % 2);
      const bool dyadic = rng() % 3 != 0;
      const double tie_gamma = k % 2 ? sigma_f : 2 * sigma_f;
      const Quant q =
          dyadic
              ? Quant::make(tie_gamma, static_cast<std::int64_t>(std::ceil(delta / tie_gamma)), 8)
              : Quant::from_delta(delta, 8);
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, false);
      const std::string what = scene.dump() + " sigma_f " + std::to_string(sigma_f) + " k " +
                               std::to_string(k) + " m " + std::to_string(q.m);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> fine = frame_for<n>(shape, sigma_f, q.delta() + 2 * sigma);
      const Tir<n> tir = to_tir<n>(shape, fine);
      const Cdr<n> cdr = to_cdr<n>(tir, k, q, threads(1));
      DenseImage<n> dense;
      dense.size = fine.size;
      dense.surround = tir.surround;
      dense.values.resize(static_cast<std::size_t>(fine.cell_count()));
      for_each_cell<n>(fine, 0, [&](const Index<n>& p) {
        dense.values[static_cast<std::size_t>(dense.index(p))] = tir.value(p);
      });
      const double h = sigma_f / 2;
      const std::int64_t reach =
          static_cast<std::int64_t>(std::ceil((q.delta() + q.gamma) / sigma_f)) + 2;
      const auto not_interior = [](std::int32_t t) { return t >= 0; };
      const auto not_exterior = [](std::int32_t t) { return t <= 0; };
      std::string failure;
      for_each_cell<n>(cdr.frame, 2, [&](const Index<n>& c) {
        if (!failure.empty()) return;
        const std::int32_t u = cdr.value(c);
        const std::int64_t s_in = brute_force_squared<n>(dense, not_interior, k, c, reach);
        const std::int64_t s_out = brute_force_squared<n>(dense, not_exterior, k, c, reach);
        // The side c is on for both extremes: inside A_min (and A_max), outside both, or neither.
        const int side = s_in > 0 ? -1 : s_out > 0 ? 1 : 0;
        const std::int64_t s = side < 0 ? s_in : s_out;
        const std::int32_t a = std::abs(u);
        if (u != 0) {
          ++claims;
          (u < 0 ? interior : exterior) += 1;
          if ((u < 0 ? -1 : 1) != side || (s != kNoCell && !radius_at_most(q.gamma, a, h, s))) {
            failure = "coarse cell " + cell_text<n>(c, cdr.frame.centre_point(c), u) +
                      ": false for the extreme shape (S to the not-interior cells " +
                      std::to_string(s_in) + ", to the not-exterior cells " +
                      std::to_string(s_out) + ")";
            return;
          }
        }
        if (side == 0 || a >= q.m || s == kNoCell) {
          if (side != 0 && s == kNoCell && a < q.m && (u == 0 || (u < 0) == (side < 0)))
            failure = "coarse cell " + cell_text<n>(c, cdr.frame.centre_point(c), u) +
                      ": loose (no cell of the other side within reach)";
          return;
        }
        band += 1;
        if (dyadic && on_a_threshold(q.gamma, q.m, h, s)) ++ties;
        if (!radius_at_most(q.gamma, a + 1, h, s)) return;  // tight
        const long double d = static_cast<long double>(h) * std::sqrt(static_cast<long double>(s));
        if (d <= static_cast<long double>(q.gamma) * (a + 0.5L) * (1 + 1e-12L) &&
            !(dyadic && exact_root(s) >= 0)) {
          ++by_rounding;
          return;
        }
        failure = "coarse cell " + cell_text<n>(c, cdr.frame.centre_point(c), u) +
                  ": loose for the extreme shape (S " + std::to_string(s) + ")";
      });
      ASSERT_TRUE(failure.empty()) << failure << "\n" << what;
      ++images;
    }
  }
  EXPECT_GT(interior, 0u);
  EXPECT_GT(exterior, 0u);
  EXPECT_LE(by_rounding * 1000, band + 1000);
  EXPECT_GT(ties, 0u) << "no distance to the cell sets on a threshold";
  std::printf(
      "[ info ] n=%d: %zu CDRs against their TIRs' extreme shapes exactly: %zu claims (%zu "
      "interior, %zu exterior), %zu band cells tight (%zu by rounding only, %zu exactly on a "
      "threshold)\n",
      n, images, claims, interior, exterior, band, by_rounding, ties);
}

TEST(TirToCdr, ExtremeShapesExactly2D) {
  check_extremes_exactly<2>(309, {0.5, 0.25}, static_cast<int>(cases(2, 20)));
}
TEST(TirToCdr, ExtremeShapesExactly3D) {
  check_extremes_exactly<3>(310, {0.5}, static_cast<int>(cases(1, 6)));
}

// The seed's Fig 7.2: the disk (radius 5 at (8, 8) in [0, 16]²) as a TIR at σ = ¼ (64²) → CDR with
// k = 4 (σ = 1, 16²), m = 127, δ = 2.
TEST(TirToCdr, SeedFigure7_2) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  const Frame<2> fine = frame_covering<2>(*scene.domain, 0.25);
  ASSERT_EQ(fine.size, (Index<2>{{64, 64}}));
  const Tir<2> tir = to_tir<2>(scene.shape, fine);
  const Quant q = Quant::from_delta(2.0, 8);
  ASSERT_EQ(q.m, 127);
  const Cdr<2> cdr = to_cdr<2>(tir, 4, q);
  EXPECT_EQ(cdr.frame.sigma, 1.0);
  EXPECT_EQ(cdr.frame.size, (Index<2>{{16, 16}}));
  EXPECT_EQ(cdr.frame.origin, (Vec<2>{{0, 0}}));
  EXPECT_EQ(cdr.surround, 127);
  const CheckReport r = check_cdr_exact<2>(cdr.frame, q, values_of<2>(cdr), exact, 2);
  EXPECT_EQ(r.violated, 0u) << r.first;
  EXPECT_EQ(r.undecided, 0u);
  EXPECT_EQ(cdr.value(Index<2>{{8, 8}}), -127);  // the centre lies deep inside
  check_consistent_and_threads<2>(tir, 4, q, cdr, true);
  // Against the CDR made from the disk itself (tight): the same sign, never a larger magnitude.
  const Cdr<2> direct = to_cdr<2>(scene.shape, frame_covering<2>(*scene.domain, 1.0), q);
  std::size_t same = 0, zero = 0;
  for_each_cell<2>(cdr.frame, 0, [&](const Index<2>& p) {
    const std::int32_t u = cdr.value(p), v = direct.value(p);
    EXPECT_TRUE(u == 0 || (u > 0) == (v > 0)) << p[0] << " " << p[1];
    EXPECT_LE(std::abs(u), std::abs(v)) << p[0] << " " << p[1];
    same += u == v;
    zero += u == 0;
  });
  std::printf("[ info ] Fig 7.2: %zu of 256 cells as in the direct CDR, %zu zero, %zu loose\n",
              same, zero, r.loose);
}

TEST(TirToCdr, ThreadsAgreeOnLargeImages) {
  const auto ball3 = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})", "ball");
  const Frame<3> fine3 = frame_covering<3>(Box<3>{{{0, 0, 0}}, {{16, 16, 16}}}, 0.125);
  const Tir<3> tir3 = to_tir<3>(ball3.shape, fine3);
  for (const int k : {1, 2}) {
    const Quant q = Quant::from_delta(2 * 0.125 * k, 8);
    const Cdr<3> a = to_cdr<3>(tir3, k, q, threads(1));
    EXPECT_GT(a.grid.chunk_count(), k == 1 ? 7 : 0);
    EXPECT_TRUE(a == to_cdr<3>(tir3, k, q, threads(2))) << "k " << k;
    EXPECT_TRUE(a == to_cdr<3>(tir3, k, q)) << "k " << k;
  }
  const auto disk = parse_scene_as<2>(kDiskScene, "disk");
  const Tir<2> tir2 = to_tir<2>(disk.shape, frame_covering<2>(*disk.domain, 1.0 / 32));
  for (const int k : {1, 3}) {
    const Quant q = Quant::from_delta(3.0 / 32 * k, 4);
    EXPECT_TRUE(to_cdr<2>(tir2, k, q, threads(1)) == to_cdr<2>(tir2, k, q, threads(2)));
  }
}

TEST(TirToCdr, RejectsBadInput) {
  const auto disk = parse_scene_as<2>(kDiskScene, "disk");
  const Tir<2> tir = to_tir<2>(disk.shape, frame_covering<2>(*disk.domain, 0.25));
  const Quant q = Quant::from_delta(1.0, 8);
  const auto message = [&](const Tir<2>& t, int k) -> std::string {
    try {
      (void)to_cdr<2>(t, k, q);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(tir, 0).find("(TIR -> CDR): the coarsening factor k must be >= 1, got 0"),
            std::string::npos)
      << message(tir, 0);
  Tir<2> unknown = tir;
  unknown.surround = 0;
  EXPECT_NE(message(unknown, 2).find("surround value 0 is neither certainly inside nor"),
            std::string::npos)
      << message(unknown, 2);
  // A disk reaching within 0.1 of the border: the TIR is fine, but the coarse cells just outside
  // the domain are closer than rad(m) to its boundary cells.
  const auto near = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"ball": {"center": [5, 5], "radius": 4.9}}})", "near");
  const Tir<2> tight = to_tir<2>(near.shape, frame_covering<2>(Box<2>{{{0, 0}}, {{10, 10}}}, 0.25));
  EXPECT_EQ(tight.surround, 1);
  EXPECT_NE(message(tight, 1).find("cannot certify the surround value 127"), std::string::npos)
      << message(tight, 1);
}

}  // namespace
}  // namespace cedar::test
