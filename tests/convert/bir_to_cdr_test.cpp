// SPEC §6.2, seed §7.2: BIR → CDR with coarsening k. The BIR defines its own shape A (the union of
// its closed 1-cells, surround cells included), so the exact distance from every coarse centre to
// ∂A is known by brute force: D to the closed 0-cells for a centre inside, to the 1-cells for one
// outside (exact integers on the doubled lattice; the claims are compared exactly in MPFR). Every
// coarse cell and two rings of surround cells are checked for correctness (each claim holds) and
// tightness (no |u| < m could grow by a step — a loose cell is allowed only when the exact
// distance lies within 1e-12 (relative) of the next threshold γ(|u| + ½), i.e. by rounding);
// outputs are consistent (check_consistent), and 1 and 2 threads agree bit for bit. A frame
// whose σ = k·σ_f is not a double (σ_f = 0.1) is checked against the real geometry in MPFR.

#include <gtest/gtest.h>

#include <mpfr.h>

#include <cmath>

#include "cedar/convert.hpp"
#include "cedar/error.hpp"
#include "cedar/properties.hpp"
#include "cedar/scene.hpp"
#include "convert/cell_images.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

struct Tally {
  std::size_t cases = 0, refused = 0, cells = 0, claims = 0, loose_by_rounding = 0;
  std::size_t consistency_undecided = 0, band = 0;
  std::string undecided_example;
  // Item 10 (dyadic cases): h and γ powers of two, so a perfect square s gives an exact bound
  // and no rounding excuses a loose cell there; centres on ∂A and distances on a threshold.
  bool exact_ties = false;
  std::size_t on_boundary = 0, on_threshold = 0;
};

template <int n>
Bir<n> bir_of(const DenseImage<n>& dense, double sigma, const Vec<n>& origin) {
  Bir<n> b;
  b.frame = Frame<n>::make(sigma, origin, dense.size);
  b.grid = grid_of<n>(dense, 1);
  b.surround = dense.surround;
  return b;
}

template <int n>
std::string where(const Index<n>& q) {
  std::string s = "coarse cell (";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + std::to_string(q[i]);
  return s + ")";
}

template <int n>
void check_case(const DenseImage<n>& dense, double sigma, const Vec<n>& origin, int k,
                const Quant& q, Tally& tally, const std::string& what) {
  SCOPED_TRACE(what);
  const Bir<n> bir = bir_of<n>(dense, sigma, origin);
  const double h = sigma / 2;
  const std::int64_t reach =
      static_cast<std::int64_t>(std::ceil((q.delta() + q.gamma) / sigma)) + 2;
  const auto inside = [](std::int32_t v) { return v >= 1; };
  const auto outside = [](std::int32_t v) { return v <= 0; };
  // Exact state of a coarse centre: S to the 0-cells (> 0: inside A) and to the 1-cells.
  const auto state = [&](const Index<n>& c) {
    return std::make_pair(brute_force_squared<n>(dense, outside, k, c, reach),
                          brute_force_squared<n>(dense, inside, k, c, reach));
  };
  // The best magnitude the exact distance allows (kNoCell: farther than δ + γ, so m).
  const auto best = [&](std::int64_t s) -> std::int64_t {
    if (s == kNoCell) return q.m;
    std::int64_t j = 0;
    while (j < q.m && radius_at_most(q.gamma, j + 1, h, s)) ++j;
    return j;
  };

  ConvertOptions one, two;
  one.exec.threads = 1;
  two.exec.threads = 2;
  Cdr<n> cdr;
  try {
    cdr = to_cdr<n>(bir, k, q, one);
  } catch (const Error& e) {
    // Refused: the surround cannot be certified. Then some cell just outside the domain must be
    // within rad(m) of the other class (or within a rounding step of it).
    ASSERT_NE(std::string(e.what()).find("cannot certify the surround"), std::string::npos)
        << e.what();
    const std::int32_t m = q.m;
    Index<n> lo, hi, size;
    for (int i = 0; i < n; ++i) {
      size[i] = (dense.size[i] + k - 1) / k;
      lo[i] = -1;
      hi[i] = size[i] + 1;
    }
    bool justified = false;
    for_box<n>(lo, hi, [&](const Index<n>& c) {
      bool ring = false;
      for (int i = 0; i < n; ++i) ring = ring || c[i] == -1 || c[i] == size[i];
      if (!ring || justified) return;
      const auto [s0, s1] = state(c);
      const std::int64_t s = dense.surround == 1 ? s0 : s1;
      justified = s == 0 || best(s) < m || !radius_at_most(q.gamma, m, h, s) ||
                  static_cast<long double>(h) * std::sqrt((long double)s) <
                      static_cast<long double>(q.gamma) * (m - 0.5L) * (1 + 1e-12L);
    });
    EXPECT_TRUE(justified) << "refused without reason: " << e.what();
    ++tally.refused;
    return;
  }
  ASSERT_TRUE(cdr == to_cdr<n>(bir, k, q, two)) << "1 and 2 threads differ";
  EXPECT_EQ(cdr.frame.sigma, sigma * k);
  EXPECT_EQ(cdr.frame.origin, origin);
  for (int i = 0; i < n; ++i) ASSERT_EQ(cdr.frame.size[i], (dense.size[i] + k - 1) / k);
  EXPECT_EQ(cdr.surround, dense.surround == 1 ? -q.m : q.m);
  EXPECT_EQ(cdr.quant, q);

  Index<n> lo, hi;
  for (int i = 0; i < n; ++i) {
    lo[i] = -2;
    hi[i] = cdr.frame.size[i] + 2;
  }
  bool failed = false;
  for_box<n>(lo, hi, [&](const Index<n>& c) {
    if (failed) return;
    ++tally.cells;
    const std::int32_t u = cdr.value(c);
    const auto [s0, s1] = state(c);
    const int sign = s0 > 0 ? -1 : s1 > 0 ? 1 : 0;  // exact: inside, outside, on ∂A
    const std::int64_t s = sign < 0 ? s0 : s1;
    bool inside_domain = true;
    for (int i = 0; i < n; ++i)
      inside_domain = inside_domain && c[i] >= 0 && c[i] < cdr.frame.size[i];
    if (inside_domain && sign == 0) ++tally.on_boundary;
    if (inside_domain && sign != 0 && s != kNoCell && on_a_threshold(q.gamma, q.m, h, s))
      ++tally.on_threshold;
    if (u != 0) {
      ++tally.claims;
      tally.band += std::abs(u) < q.m;
      const bool ok = (u < 0 ? sign < 0 : sign > 0) &&
                      (s == kNoCell || radius_at_most(q.gamma, std::abs(u), h, s));
      if (!ok) {
        failed = true;
        ADD_FAILURE() << where<n>(c) << " value " << u << ": wrong claim (S to the 0-cells " << s0
                      << ", to the 1-cells " << s1 << ")";
        return;
      }
    }
    if (sign == 0 || std::abs(u) >= q.m) return;
    if (u != 0 && (u < 0) != (sign < 0)) return;                    // reported above
    const std::int64_t j = std::abs(u) + 1;                         // could u grow by one step?
    if (s != kNoCell && !radius_at_most(q.gamma, j, h, s)) return;  // tight
    // Loose: allowed only by rounding (D within 1e-12 of γ(j − ½)).
    const long double d =
        s == kNoCell ? 1e300L : static_cast<long double>(h) * std::sqrt((long double)s);
    const long double threshold = static_cast<long double>(q.gamma) * (j - 0.5L);
    if (d <= threshold * (1 + 1e-12L) && !(tally.exact_ties && exact_root(s) >= 0)) {
      ++tally.loose_by_rounding;
      return;
    }
    failed = true;
    ADD_FAILURE() << where<n>(c) << " value " << u << " is loose: the exact distance "
                  << static_cast<double>(d) << " allows " << sign * best(s);
  });
  if (failed) return;

  // Correct for A (checked exactly above) implies consistent (SPEC §5.1); check_consistent must
  // agree. It may answer undecided where a pair of claims touches exactly (tight claims of a BIR
  // often do) and γ is not a double multiple of σ: counted, not failed.
  const PropertyReport consistent = check_consistent<n>(cdr);
  EXPECT_EQ(consistent.violated, 0) << (consistent.worst.empty() ? "" : consistent.worst[0].what);
  tally.consistency_undecided += static_cast<std::size_t>(consistent.undecided);
  if (consistent.undecided > 0 && tally.undecided_example.empty() && !consistent.worst.empty())
    tally.undecided_example = what + ": " + consistent.worst[0].what;
  ++tally.cases;
}

template <int n>
void random_cases(std::uint64_t salt, std::size_t count, std::int64_t max_side,
                  double max_delta_cells, int max_k = 5) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  Tally tally;
  const std::vector<double> sigmas = {1.0, 0.5, 0.25};
  const std::vector<int> bits = {3, 4, 8};
  for (std::size_t c = 0; c < count; ++c) {
    const int k = 1 + static_cast<int>(c % static_cast<std::size_t>(max_k));
    const double sigma = sigmas[rng() % sigmas.size()];
    Vec<n> origin;
    for (int i = 0; i < n; ++i)
      origin[i] = static_cast<double>(static_cast<int>(rng() % 33) - 16) / 8;
    // δ in coarse cells: ½ .. max.
    const double delta =
        sigma * k * (0.5 + (max_delta_cells - 0.5) * static_cast<double>(rng() % 8) / 7.0);
    const Quant q = Quant::from_delta(delta, bits[rng() % bits.size()]);
    const int margin = rng() % 5 == 0 ? 0 : static_cast<int>(std::ceil(delta / sigma)) + 1;
    Index<n> size;
    for (int i = 0; i < n; ++i) {
      size[i] =
          1 + 2 * margin + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(max_side));
    }
    const std::int32_t surround = static_cast<std::int32_t>(rng() % 2);
    const DenseImage<n> dense = random_image<n>(rng, size, {0, 1}, surround, margin);
    std::string what = "case " + std::to_string(c) + ": k " + std::to_string(k) + " size";
    for (int i = 0; i < n; ++i) what += " " + std::to_string(size[i]);
    what += " surround " + std::to_string(surround) + " sigma " + std::to_string(sigma) +
            " delta " + std::to_string(delta) + " m " + std::to_string(q.m) + " margin " +
            std::to_string(margin);
    check_case<n>(dense, sigma, origin, k, q, tally, what);
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_EQ(tally.cases + tally.refused, count);
  EXPECT_GT(tally.cases, count / 2);
  EXPECT_LE(tally.loose_by_rounding * 1000, tally.cells);
  EXPECT_GT(tally.band, 5 * count);
  std::printf(
      "[ info ] n=%d: %zu cases (%zu refused: surround not certifiable), %zu cells, %zu claims "
      "(%zu with |u| < m), %zu loose by rounding; check_consistent: %zu undecided%s%s\n",
      n, tally.cases, tally.refused, tally.cells, tally.claims, tally.band, tally.loose_by_rounding,
      tally.consistency_undecided, tally.undecided_example.empty() ? "" : ", e.g. ",
      tally.undecided_example.c_str());
}

// Issue 18, item 10: boundaries on the grid. A BIR's shape A is bounded by fine cell faces; with
// γ a power of two tied to σ_f, distances fall on the thresholds γ(j − ½) and centres on ∂A:
// odd k puts the coarse centres on fine centres, whose axis distances to faces are odd multiples
// of σ_f/2 (γ = σ_f: the thresholds); even k puts them on fine vertices, on ∂A where cells of both
// classes meet, with axis distances multiples of σ_f (γ = 2σ_f: the odd ones are thresholds).
// The bound of a perfect square s is then exact, so no rounding excuses a loose cell there, and
// a tie must give exactly the claim γ(u − ½) = D. Both kinds of cells are counted, so a
// generator that stopped producing them fails the test.
template <int n>
void dyadic_cases(std::uint64_t salt, std::size_t count, std::int64_t max_side, int max_m) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  Tally tally;
  tally.exact_ties = true;
  for (std::size_t c = 0; c < count; ++c) {
    const int k = 1 + static_cast<int>(c % 4);
    const double sigma = c % 3 == 0 ? 0.5 : 0.25;
    const double gamma = k % 2 ? sigma : 2 * sigma;
    const auto m = static_cast<std::int64_t>(2 + rng() % static_cast<std::uint64_t>(max_m - 1));
    const Quant q = Quant::make(gamma, m, 8);
    const int margin = static_cast<int>(std::ceil(q.delta() / sigma)) + 1;
    Vec<n> origin;
    for (int i = 0; i < n; ++i)
      origin[i] = static_cast<double>(static_cast<int>(rng() % 17) - 8) / 8;
    Index<n> size;
    for (int i = 0; i < n; ++i)
      size[i] =
          1 + 2 * margin + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(max_side));
    const std::int32_t surround = static_cast<std::int32_t>(rng() % 2);
    const DenseImage<n> dense = random_image<n>(rng, size, {0, 1}, surround, margin);
    std::string what = "dyadic case " + std::to_string(c) + ": k " + std::to_string(k) + " size";
    for (int i = 0; i < n; ++i) what += " " + std::to_string(size[i]);
    what += " surround " + std::to_string(surround) + " sigma " + std::to_string(sigma) +
            " gamma " + std::to_string(gamma) + " m " + std::to_string(q.m);
    check_case<n>(dense, sigma, origin, k, q, tally, what);
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_EQ(tally.cases + tally.refused, count);
  EXPECT_GT(tally.cases, count / 2);
  EXPECT_GT(tally.on_boundary, 0u) << "no coarse centre on the boundary";
  EXPECT_GT(tally.on_threshold, 0u) << "no distance on a threshold";
  std::printf(
      "[ info ] n=%d dyadic: %zu cases (%zu refused), %zu cells, %zu claims, %zu centres on the "
      "boundary, %zu distances on a threshold, %zu loose by rounding (never at a rational "
      "distance)\n",
      n, tally.cases, tally.refused, tally.cells, tally.claims, tally.on_boundary,
      tally.on_threshold, tally.loose_by_rounding);
}

TEST(BirToCdr, DyadicBoundariesOnTheGrid1D) {
  dyadic_cases<1>(205, cases(100, 1000), 100, 8);
}
TEST(BirToCdr, DyadicBoundariesOnTheGrid2D) {
  dyadic_cases<2>(206, cases(40, 400), 40, 6);
}
TEST(BirToCdr, DyadicBoundariesOnTheGrid3D) {
  dyadic_cases<3>(207, cases(12, 120), 12, 3);
}

TEST(BirToCdr, CorrectAndTightForItsShape2D) {
  random_cases<2>(201, cases(60, 600), 60, 3);
}
TEST(BirToCdr, CorrectAndTightForItsShape3D) {
  random_cases<3>(202, cases(40, 400), 20, 2, 3);
}
TEST(BirToCdr, CorrectAndTightForItsShape1D) {
  random_cases<1>(203, cases(200, 2000), 200, 6);
}

// A BIR of the seed's disk (to_bir at σ = 1/8) → CDR at σ = ½, δ = 1: several chunks of fine
// cells, checked like the random images.
TEST(BirToCdr, SeedDisk) {
  const auto scene = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"ball": {"center": [8, 8], "radius": 5}}})", "disk");
  const Frame<2> frame = frame_covering<2>(Box<2>{{{0, 0}}, {{16, 16}}}, 0.0625);
  const Bir<2> bir = to_bir<2>(scene.shape, frame);
  DenseImage<2> dense;
  dense.size = frame.size;
  dense.surround = bir.surround;
  dense.values.resize(static_cast<std::size_t>(frame.cell_count()));
  for_box<2>(Index<2>{}, frame.size, [&](const Index<2>& p) {
    dense.values[static_cast<std::size_t>(dense.index(p))] = bir.grid.get(p);
  });
  Tally tally;
  check_case<2>(dense, 0.0625, Vec<2>{}, 4, Quant::from_delta(0.5, 8), tally, "disk, k 4");
  check_case<2>(dense, 0.0625, Vec<2>{}, 1, Quant::from_delta(0.25, 8), tally, "disk, k 1");
  EXPECT_EQ(tally.cases, 2u);
}

// σ_f = 0.1, k = 3: σ = RN(0.3) ≠ 3·σ_f, so the coarse centres o + σ(q + ½) are not on the fine
// half-lattice; every claim is checked against the real geometry in MPFR (centre and boxes exact).
TEST(BirToCdr, InexactCoarseSigmaIsStillCorrect) {
  auto rng = rng_for(204);
  SCOPED_TRACE(seed_note());
  const double sigma = 0.1;
  const int k = 3;
  const Quant q = Quant::from_delta(0.6, 8);
  const Vec<2> origin{{0.3, -0.7}};
  std::size_t claims = 0;
  for (int c = 0; c < 4; ++c) {
    const DenseImage<2> dense =
        random_image<2>(rng, Index<2>{{31, 29}}, {0, 1}, c % 2, 7, c % 2 ? 0 : 3);
    const Cdr<2> cdr = to_cdr<2>(bir_of<2>(dense, sigma, origin), k, q);
    ASSERT_NE(cdr.frame.sigma / k, sigma);  // the case this test is about
    mpfr_t x, d, best, t, rad;
    for (mpfr_t* v : {&x, &d, &best, &t, &rad}) mpfr_init2(*v, 512);
    const std::int64_t reach = 12;
    for_box<2>(Index<2>{{-2, -2}}, Index<2>{{cdr.frame.size[0] + 2, cdr.frame.size[1] + 2}},
               [&](const Index<2>& p) {
                 const std::int32_t u = cdr.value(p);
                 if (u == 0) return;
                 ++claims;
                 // min over the cells of the other class of dist² (centre, closed box).
                 bool none = true;
                 Index<2> lo, hi;
                 for (int i = 0; i < 2; ++i) {
                   lo[i] = k * p[i] - reach;
                   hi[i] = k * (p[i] + 1) + reach;
                 }
                 for_box<2>(lo, hi, [&](const Index<2>& f) {
                   if ((dense.at(f) >= 1) == (u < 0)) return;  // same class as the claim
                   mpfr_set_ui(d, 0, MPFR_RNDN);
                   for (int i = 0; i < 2; ++i) {
                     mpfr_set_d(x, cdr.frame.sigma, MPFR_RNDN);  // centre o + σ(p + ½)
                     mpfr_mul_d(x, x, static_cast<double>(p[i]) + 0.5, MPFR_RNDN);
                     mpfr_add_d(x, x, origin[i], MPFR_RNDN);
                     // box [o + σ_f f, o + σ_f (f + 1)]
                     mpfr_set_d(t, sigma, MPFR_RNDN);
                     mpfr_mul_si(t, t, static_cast<long>(f[i]), MPFR_RNDN);
                     mpfr_add_d(t, t, origin[i], MPFR_RNDN);
                     mpfr_sub(t, t, x, MPFR_RNDN);  // lo − c
                     if (mpfr_sgn(t) > 0) {
                       mpfr_sqr(t, t, MPFR_RNDN);
                       mpfr_add(d, d, t, MPFR_RNDN);
                       continue;
                     }
                     mpfr_set_d(t, sigma, MPFR_RNDN);
                     mpfr_mul_si(t, t, static_cast<long>(f[i] + 1), MPFR_RNDN);
                     mpfr_add_d(t, t, origin[i], MPFR_RNDN);
                     mpfr_sub(t, x, t, MPFR_RNDN);  // c − hi
                     if (mpfr_sgn(t) > 0) {
                       mpfr_sqr(t, t, MPFR_RNDN);
                       mpfr_add(d, d, t, MPFR_RNDN);
                     }
                   }
                   if (none || mpfr_cmp(d, best) < 0) mpfr_set(best, d, MPFR_RNDN);
                   none = false;
                 });
                 if (none) return;  // farther than δ from the other class
                 mpfr_set_d(rad, q.gamma, MPFR_RNDN);
                 mpfr_mul_d(rad, rad, std::abs(u) - 0.5, MPFR_RNDN);
                 mpfr_sqr(rad, rad, MPFR_RNDN);
                 EXPECT_GT(mpfr_sgn(best), 0) << where<2>(p) << " value " << u << " on ∂A";
                 EXPECT_LE(mpfr_cmp(rad, best), 0) << where<2>(p) << " value " << u;
               });
    for (mpfr_t* v : {&x, &d, &best, &t, &rad}) mpfr_clear(*v);
    const PropertyReport consistent = check_consistent<2>(cdr);
    EXPECT_EQ(consistent.violated, 0);
  }
  EXPECT_GT(claims, 400u);
}

TEST(BirToCdr, RejectsBadInput) {
  DenseImage<2> dense;
  dense.size = Index<2>{{12, 10}};
  dense.values.assign(120, 0);
  dense.surround = 0;
  dense.values[5] = 1;  // a 1-cell on the border: the outside cells cannot all be +m
  const Bir<2> bir = bir_of<2>(dense, 0.5, Vec<2>{});
  const Quant q = Quant::from_delta(1.0, 8);
  const auto message = [&](int k) -> std::string {
    try {
      (void)to_cdr<2>(bir, k, q);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(0).find("coarsening factor k must be >= 1, got 0"), std::string::npos)
      << message(0);
  EXPECT_NE(message(-1).find("got -1"), std::string::npos);
  const std::string surround = message(2);
  EXPECT_NE(surround.find("(BIR -> CDR): cannot certify the surround value 127"), std::string::npos)
      << surround;
  // Away from the border it converts.
  dense.values[5] = 0;
  dense.values[5 * 12 + 6] = 1;
  const Cdr<2> cdr = to_cdr<2>(bir_of<2>(dense, 0.5, Vec<2>{}), 2, q);
  EXPECT_EQ(cdr.surround, 127);
  EXPECT_EQ(cdr.frame.size, (Index<2>{{6, 5}}));
}

}  // namespace
}  // namespace cedar::test
