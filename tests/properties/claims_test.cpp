// SPEC §3.2: claims_at, the union-of-balls reading of a CDR at arbitrary points
// (src/properties/claims.cpp), against two independent oracles:
//  * brute force over all balls: every cell of a box that holds the domain, the points and a
//    margin of δ + 2σ (so every surround cell whose ball can reach a point), in long double —
//    on random images, consistent or not;
//  * exact distances: CDRs of balls, whose every claim must hold for ‖x − c‖ − r.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "cedar/claims.hpp"
#include "cedar/convert.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

template <int n>
Cdr<n> random_cdr(std::mt19937_64& rng, const Index<n>& size, double sigma, const Quant& q) {
  Cdr<n> c;
  Vec<n> origin;
  std::uniform_real_distribution<double> o(-3.0, 3.0);
  for (int i = 0; i < n; ++i) origin[i] = o(rng);
  c.frame = Frame<n>::make(sigma, origin, size);
  c.quant = q;
  c.surround = rng() % 2 ? q.m : -q.m;
  c.grid = Grid<n>(size, Grid<n>::width_for(q.m), c.surround);
  // Mostly one sign with a few of the other, so that both contradictions (NaN) and clean
  // answers occur; values 0 and ±m included.
  std::uniform_int_distribution<std::int32_t> value(-q.m, q.m);
  Index<n> p{};
  for (std::int64_t k = 0; k < c.frame.cell_count(); ++k) {
    std::int64_t rest = k;
    for (int i = 0; i < n; ++i) {
      p[i] = rest % size[i];
      rest /= size[i];
    }
    std::int32_t u = value(rng);
    if (rng() % 4 != 0) u = static_cast<std::int32_t>(std::abs(u)) * (c.surround > 0 ? 1 : -1);
    c.grid.set(p, u);
  }
  return c;
}

/// The oracle: max over every ball of a box of cells around the domain of rad(u) − ‖x − ċ(q)‖,
/// in long double, on each side.
/// The best bound on each side; −∞ when the image has no ball of that side.
template <int n>
struct Best {
  long double outside = -std::numeric_limits<long double>::infinity();
  long double inside = -std::numeric_limits<long double>::infinity();
};

template <int n>
Best<n> brute_force(const Cdr<n>& cdr, const Vec<n>& x, std::int64_t margin) {
  Best<n> best;
  Index<n> lo, hi, q;
  for (int i = 0; i < n; ++i) {
    lo[i] = -margin;
    hi[i] = cdr.frame.size[i] + margin;
  }
  q = lo;
  while (true) {
    const std::int32_t u = cdr.value(q);
    if (u != 0) {
      long double d2 = 0;
      for (int i = 0; i < n; ++i) {
        const long double c =
            static_cast<long double>(cdr.frame.origin[i]) +
            static_cast<long double>(cdr.frame.sigma) * (static_cast<long double>(q[i]) + 0.5L);
        d2 += (static_cast<long double>(x[i]) - c) * (static_cast<long double>(x[i]) - c);
      }
      const long double r = static_cast<long double>(cdr.quant.gamma) *
                            (std::abs(static_cast<long double>(u)) - 0.5L);
      const long double b = r - std::sqrt(d2);
      long double& side = u > 0 ? best.outside : best.inside;
      if (b > side) side = b;
    }
    int i = 0;
    for (; i < n; ++i) {
      if (++q[i] < hi[i]) break;
      q[i] = lo[i];
    }
    if (i == n) break;
  }
  return best;
}

template <int n>
void check_against_brute_force(std::uint64_t salt) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  int clean = 0, contradictions = 0;
  for (std::size_t trial = 0; trial < cases(6, 40); ++trial) {
    Index<n> size;
    std::uniform_int_distribution<std::int64_t> s(1, n == 2 ? 12 : 6);
    for (int i = 0; i < n; ++i) size[i] = s(rng);
    const double sigma = std::uniform_real_distribution<double>(0.3, 1.7)(rng);
    const int bits = 2 + static_cast<int>(rng() % 5);
    const double delta = sigma * std::uniform_real_distribution<double>(0.5, 3.5)(rng);
    const Quant q = Quant::from_delta(delta, bits);
    const Cdr<n> cdr = random_cdr<n>(rng, size, sigma, q);
    // Points over the domain grown by δ + σ; the oracle scans δ + 2σ beyond that.
    std::vector<Vec<n>> points(cases(300, 3000));
    for (Vec<n>& x : points) {
      for (int i = 0; i < n; ++i) {
        const double lo = cdr.frame.origin[i] - delta - sigma;
        const double hi =
            cdr.frame.origin[i] + sigma * static_cast<double>(size[i]) + delta + sigma;
        x[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
    }
    // A few points exactly at cell centres (where a ball's own radius is the answer).
    for (int k = 0; k < 20; ++k) {
      Index<n> p;
      for (int i = 0; i < n; ++i) p[i] = static_cast<std::int64_t>(rng() % size[i]);
      points.push_back(cdr.frame.centre_point(p));
    }
    const auto margin = static_cast<std::int64_t>(std::ceil(2 * delta / sigma)) + 4;
    const std::vector<double> got = claims_at<n>(cdr, points, {.exec = {.threads = 2}});
    const std::vector<double> got1 = claims_at<n>(cdr, points, {.exec = {.threads = 1}});
    ASSERT_EQ(got.size(), points.size());
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Best<n> b = brute_force<n>(cdr, points[k], margin);
      const double g = got[k];
      SCOPED_TRACE("trial " + std::to_string(trial) + " point " + std::to_string(k) +
                   " oracle outside " + std::to_string(static_cast<double>(b.outside)) +
                   " inside " + std::to_string(static_cast<double>(b.inside)) + " got " +
                   std::to_string(g));
      // Thread count changes nothing, NaN included.
      ASSERT_TRUE(std::isnan(g) ? std::isnan(got1[k]) : got1[k] == g);
      const double one = claim_at<n>(cdr, points[k]);
      ASSERT_TRUE(std::isnan(g) ? std::isnan(one) : one == g);
      // tol: far above the rounding of both computations. A certified bound may fall short of
      // the oracle's by rounding, never exceed it by more than the oracle's own rounding.
      constexpr long double tol = 1e-9L, above = 1e-13L;
      if (std::isnan(g)) {
        ASSERT_GT(b.outside, -tol);
        ASSERT_GT(b.inside, -tol);
        ++contradictions;
        continue;
      }
      ASSERT_FALSE(b.outside > tol && b.inside > tol) << "contradictory balls, but no NaN";
      if (g > 0) {
        ASSERT_LE(g, b.outside + above);
        ASSERT_GE(g, b.outside - tol);
        ASSERT_LE(b.inside, tol);
      } else if (g < 0) {
        ASSERT_LE(-g, b.inside + above);
        ASSERT_GE(-g, b.inside - tol);
        ASSERT_LE(b.outside, tol);
      } else {
        ASSERT_LE(b.outside, tol);  // 0 only where no ball certainly holds the point
        ASSERT_FALSE(std::signbit(g)) << "no claim is +0, not -0";
        ASSERT_LE(b.inside, tol);
      }
      if (g != 0) ++clean;
    }
  }
  EXPECT_GT(clean, 100);  // the comparisons were not all vacuous
  EXPECT_GT(contradictions, 0);
}

TEST(ClaimsAt, MatchesBruteForceOverAllBalls2D) {
  check_against_brute_force<2>(301);
}
TEST(ClaimsAt, MatchesBruteForceOverAllBalls3D) {
  check_against_brute_force<3>(302);
}

template <int n>
void check_ball(std::uint64_t salt) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  for (int trial = 0; trial < 4; ++trial) {
    IBox<n> centre;
    Vec<n> c;
    for (int i = 0; i < n; ++i) {
      c[i] = std::uniform_real_distribution<double>(-2.0, 2.0)(rng);
      centre[i] = Interval(c[i]);
    }
    const double r = std::uniform_real_distribution<double>(1.5, 4.0)(rng);
    const Shape<n> shape = ball<n>(centre, r);
    const double sigma = std::uniform_real_distribution<double>(0.2, 0.6)(rng);
    const Quant q = Quant::from_delta(sigma * (2 + trial), 8);
    const Cdr<n> cdr = to_cdr<n>(shape, frame_around<n>(shape, sigma, q.delta() + 2 * sigma), q);
    std::vector<Vec<n>> points(cases(4000, 40000));
    for (Vec<n>& x : points)
      for (int i = 0; i < n; ++i)
        x[i] = c[i] + std::uniform_real_distribution<double>(-r - 6.0, r + 6.0)(rng);
    const std::vector<double> got = claims_at<n>(cdr, points);
    std::size_t far = 0, certified_far = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
      long double d2 = 0;
      for (int i = 0; i < n; ++i)
        d2 += (static_cast<long double>(points[k][i]) - c[i]) *
              (static_cast<long double>(points[k][i]) - c[i]);
      const long double exact = std::sqrt(d2) - r;
      ASSERT_FALSE(std::isnan(got[k])) << "a CDR made from a shape is consistent";
      if (got[k] > 0) {
        ASSERT_GE(exact, static_cast<long double>(got[k])) << "point " << k;
      } else if (got[k] < 0) {
        ASSERT_LE(exact, static_cast<long double>(got[k])) << "point " << k;
      }
      if (std::abs(exact) > sigma * std::sqrt(static_cast<double>(n)) + q.gamma) {
        ++far;
        if (got[k] != 0) ++certified_far;
      }
    }
    // Not vacuous: beyond a cell diagonal and a quantum from the sphere, the balls certify every
    // point (the nearest centre c is within σ√n/2 of x and claims rad ≥ d(c) − γ > ‖x − c‖).
    EXPECT_EQ(certified_far, far);
  }
}

TEST(ClaimsAt, EveryClaimHoldsForAnExactBall2D) {
  check_ball<2>(303);
}
TEST(ClaimsAt, EveryClaimHoldsForAnExactBall3D) {
  check_ball<3>(304);
}

TEST(ClaimsAt, RefusesPointsItCannotPlace) {
  Cdr<2> cdr;
  cdr.frame = Frame<2>::make(1.0, Vec<2>{}, Index<2>{{4, 4}});
  cdr.quant = Quant::from_delta(2.0, 4);
  cdr.surround = cdr.quant.m;
  cdr.grid = Grid<2>(cdr.frame.size, 1, cdr.surround);
  const std::vector<Vec<2>> bad = {Vec<2>{{1.0, 1.0}},
                                   Vec<2>{{std::numeric_limits<double>::quiet_NaN(), 0.0}}};
  try {
    (void)claims_at<2>(cdr, bad);
    FAIL() << "a NaN point was accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "claims_at: points[1][0]: must be finite");
  }
  EXPECT_THROW((void)claim_at<2>(cdr, Vec<2>{{1e300, 0.0}}), Error);
  // The surround alone (a uniform image) certifies every point of space at least rad(m) − σ√n/2.
  const double g = claim_at<2>(cdr, Vec<2>{{-1e6, 7e5}});
  EXPECT_GE(g, cdr.quant.rad(cdr.quant.m).lo - std::sqrt(2.0) / 2);
}

}  // namespace
}  // namespace cedar::test
