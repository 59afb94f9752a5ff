// DESIGN "Core types", SPEC §2: the tape interpreter (point vs interval evaluation, batch vs
// single, independence from the caller's floating-point state) and tape pruning.

#include <gtest/gtest.h>

#include <bit>
#include <cfenv>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "cedar/scene.hpp"
#include "cedar/shape.hpp"
#include "oracles/random_scene.hpp"
#include "support/test_support.hpp"

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace cedar {
namespace {

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool same_bits(const Interval& a, const Interval& b) {
  return same_bits(a.lo, b.lo) && same_bits(a.hi, b.hi);
}

template <int n>
Shape<n> random_shape(std::mt19937_64& rng) {
  const nlohmann::json scene = oracle::random_csg_scene(n, rng, 2, 6);
  return parse_scene_as<n>(scene.dump(), "random scene " + scene.dump()).shape;
}

template <int n>
Vec<n> random_point(std::mt19937_64& rng, double lo = -1.0, double hi = 17.0) {
  std::uniform_real_distribution<double> u(lo, hi);
  Vec<n> p;
  for (int i = 0; i < n; ++i) p[i] = u(rng);
  return p;
}

template <int n>
IBox<n> random_box(std::mt19937_64& rng, double max_side) {
  std::uniform_real_distribution<double> side(0.0, max_side);
  const Vec<n> c = random_point<n>(rng);
  IBox<n> b;
  for (int i = 0; i < n; ++i) {
    const double s = side(rng);
    b[i] = Interval(c[i] - s / 2, c[i] + s / 2);
  }
  return b;
}

template <int n>
IBox<n> random_sub_box(const IBox<n>& outer, std::mt19937_64& rng) {
  IBox<n> b;
  for (int i = 0; i < n; ++i) {
    std::uniform_real_distribution<double> u(outer[i].lo, outer[i].hi);
    double x = u(rng), y = u(rng);
    if (rng() % 8 == 0) x = y;  // degenerate sides too
    b[i] = Interval(std::min(x, y), std::max(x, y));
  }
  return b;
}

template <int n>
Vec<n> random_point_in(const IBox<n>& box, std::mt19937_64& rng) {
  Vec<n> p;
  for (int i = 0; i < n; ++i)
    p[i] = std::uniform_real_distribution<double>(box[i].lo, box[i].hi)(rng);
  return p;
}

// The largest magnitude among a point's coordinates and the tape's parameters: the scale at
// which "ulps" of the result are counted (a result near 0 comes from cancelling terms of this
// size, so its rounding error is a few ulps of this, not of itself).
template <int n>
double magnitude(const Tape<n>& tape, const Vec<n>& p) {
  double m = 1.0;
  for (int i = 0; i < n; ++i) m = std::max(m, std::fabs(p[i]));
  for (double x : tape.point_params()) m = std::max(m, std::fabs(x));
  return m;
}
double ulp(double x) {
  return std::nextafter(std::fabs(x), INFINITY) - std::fabs(x);
}

// True when every parameter of the tape is a point. Rotation matrices, unit normals and axes are
// outward-rounded enclosures of irrational numbers, so a degenerate box evaluates to an interval
// as wide as those parameters make it, and its midpoint is no closer to the point value than
// that width allows.
template <int n>
bool point_parameters(const Tape<n>& tape) {
  for (const Interval& x : tape.interval_params()) {
    if (!x.is_point()) return false;
  }
  return true;
}

template <int n>
void check_point_vs_degenerate_box(std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  const std::size_t scenes = test::cases(300, 3000);
  double worst_ulps = 0.0, worst_ulps_interval_params = 0.0;
  std::size_t point_tapes = 0;
  for (std::size_t s = 0; s < scenes; ++s) {
    const Shape<n> shape = random_shape<n>(rng);
    const bool exact_params = point_parameters<n>(shape.tape());
    point_tapes += exact_params;
    for (int k = 0; k < 40; ++k) {
      const Vec<n> p = random_point<n>(rng);
      const double v = shape.eval(p);
      const Interval x = shape.eval(to_ibox<n>(p));
      // The round-to-nearest evaluation uses members of every parameter interval and rounds each
      // operation between the directed roundings, so it lies inside the interval evaluation.
      ASSERT_TRUE(contains(x, v)) << "point value " << v << " outside " << x << "\n"
                                  << shape.describe();
      const double u = std::fabs(v - mid(x)) / ulp(magnitude<n>(shape.tape(), p));
      if (!exact_params) {
        worst_ulps_interval_params = std::max(worst_ulps_interval_params, u);
        continue;
      }
      worst_ulps = std::max(worst_ulps, u);
      ASSERT_LE(u, 4.0) << "point " << v << " mid " << mid(x) << " of " << x << "\n"
                        << shape.describe();
    }
  }
  EXPECT_GT(point_tapes, scenes / 20)
      << "too few tapes with point parameters to test the 4-ulp bound";
  ::testing::Test::RecordProperty("worst_ulps", std::to_string(worst_ulps));
  std::printf(
      "[ info ] n=%d worst |point - mid| = %.3g ulps of the input magnitude over %zu tapes with "
      "point parameters; %.3g ulps with rotations or unit vectors\n",
      n, worst_ulps, point_tapes, worst_ulps_interval_params);
}

TEST(Tape, PointEvaluationIsTheMidOfTheDegenerateBox2D) {
  check_point_vs_degenerate_box<2>(11);
}
TEST(Tape, PointEvaluationIsTheMidOfTheDegenerateBox3D) {
  check_point_vs_degenerate_box<3>(12);
}

template <int n>
void check_prune(std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  std::size_t shortened = 0, total = 0;
  const std::size_t scenes = test::cases(300, 3000);
  for (std::size_t s = 0; s < scenes; ++s) {
    const Shape<n> shape = random_shape<n>(rng);
    for (int b = 0; b < 6; ++b) {
      const IBox<n> box = random_box<n>(rng, b < 3 ? 1.0 : 6.0);
      const Tape<n> pruned = shape.tape().prune(box);
      ASSERT_LE(pruned.size(), shape.tape().size());
      ++total;
      if (pruned.size() < shape.tape().size()) ++shortened;
      for (int k = 0; k < 20; ++k) {
        const IBox<n> sub = random_sub_box<n>(box, rng);
        const Interval want = shape.eval(sub), got = pruned.eval(sub);
        ASSERT_TRUE(same_bits(want, got)) << want << " vs pruned " << got << "\n"
                                          << shape.describe();
        const Vec<n> p = random_point_in<n>(box, rng);
        ASSERT_TRUE(same_bits(shape.eval(p), pruned.eval(p))) << shape.describe();
      }
    }
  }
  // The property above holds trivially if pruning never drops anything: require that it does.
  EXPECT_GT(shortened, total / 10)
      << "pruning shortened only " << shortened << " of " << total << " tapes";
  std::printf("[ info ] n=%d pruning shortened %zu of %zu tapes\n", n, shortened, total);
}

TEST(Tape, PrunedTapeIsBitIdenticalOnSubBoxes2D) {
  check_prune<2>(21);
}
TEST(Tape, PrunedTapeIsBitIdenticalOnSubBoxes3D) {
  check_prune<3>(22);
}

TEST(Tape, PruningKeepsOnlyTheNearbyBallOfAFarApartUnion) {
  std::vector<Shape<3>> balls;
  for (int i = 0; i < 8; ++i) balls.push_back(ball<3>(IBox<3>{{Interval(4.0 * i), 0.0, 0.0}}, 1.0));
  const Shape<3> shape = unite<3>(balls);
  EXPECT_EQ(shape.tape().size(), 1u + 8u + 7u);  // input, 8 balls, 7 minima
  const IBox<3> near_third{{Interval(7.5, 8.5), Interval(-0.5, 0.5), Interval(-0.5, 0.5)}};
  const Tape<3> pruned = shape.tape().prune(near_third);
  ASSERT_EQ(pruned.size(), 2u);
  EXPECT_EQ(pruned.instructions()[1].op, Op::ball);
  EXPECT_TRUE(same_bits(pruned.eval(near_third), shape.eval(near_third)));
  // A box between two balls keeps both of them and the minimum joining them.
  const IBox<3> between{{Interval(5.9, 6.1), Interval(-0.1, 0.1), Interval(-0.1, 0.1)}};
  EXPECT_EQ(shape.tape().prune(between).size(), 4u);
}

template <int n>
void check_batch(std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  for (int s = 0; s < 50; ++s) {
    const Shape<n> shape = random_shape<n>(rng);
    std::vector<IBox<n>> boxes;
    std::vector<Vec<n>> points;
    for (int k = 0; k < 64; ++k) {
      boxes.push_back(random_box<n>(rng, 2.0));
      points.push_back(random_point<n>(rng));
    }
    std::vector<Interval> xs(boxes.size());
    std::vector<double> vs(points.size());
    shape.tape().eval(std::span<const IBox<n>>(boxes), std::span<Interval>(xs));
    shape.tape().eval(std::span<const Vec<n>>(points), std::span<double>(vs));
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      ASSERT_TRUE(same_bits(xs[k], shape.eval(boxes[k])));
      ASSERT_TRUE(same_bits(vs[k], shape.eval(points[k])));
    }
  }
}
TEST(Tape, BatchEvaluationEqualsSingle2D) {
  check_batch<2>(31);
}
TEST(Tape, BatchEvaluationEqualsSingle3D) {
  check_batch<3>(32);
}

#if defined(__SSE2__)
// Evaluation must give the same bits whatever floating-point state the caller left behind
// (rounding mode; flush-to-zero and denormals-are-zero as set by -ffast-math code), and must
// hand that state back unchanged.
TEST(Tape, ResultsDoNotDependOnTheCallersFloatingPointState) {
  auto rng = test::rng_for(41);
  SCOPED_TRACE(test::seed_note());
  struct State {
    int round;
    unsigned extra_csr_bits;
    const char* name;
  };
  const State states[] = {{FE_DOWNWARD, 0, "downward"},
                          {FE_UPWARD, 0, "upward"},
                          {FE_TOWARDZERO, 0, "toward zero"},
                          {FE_TONEAREST, 0x8040u, "nearest + FTZ + DAZ"},
                          {FE_UPWARD, 0x8040u, "upward + FTZ + DAZ"}};
  for (int s = 0; s < 100; ++s) {
    const Shape<3> shape = random_shape<3>(rng);
    const IBox<3> box = random_box<3>(rng, 3.0);
    // Tiny boxes and points near 0 exercise subnormal intermediates.
    const IBox<3> tiny{{Interval(1e-310, 2e-310), Interval(-1e-309, 1e-309), Interval(0.0)}};
    const Vec<3> p = random_point<3>(rng);
    const Interval want = shape.eval(box), want_tiny = shape.eval(tiny);
    const double want_p = shape.eval(p);
    for (const State& st : states) {
      SCOPED_TRACE(st.name);
      std::fesetround(st.round);
      _mm_setcsr(_mm_getcsr() | st.extra_csr_bits);
      const unsigned csr_before = _mm_getcsr();
      const Interval got = shape.eval(box), got_tiny = shape.eval(tiny);
      const double got_p = shape.eval(p);
      const unsigned csr_after = _mm_getcsr();
      const int round_after = std::fegetround();
      _mm_setcsr(csr_before & ~0x8040u);
      std::fesetround(FE_TONEAREST);
      ASSERT_EQ(csr_after, csr_before) << "the evaluation changed the caller's MXCSR";
      ASSERT_EQ(round_after, st.round);
      ASSERT_TRUE(same_bits(got, want)) << got << " vs " << want;
      ASSERT_TRUE(same_bits(got_tiny, want_tiny)) << got_tiny << " vs " << want_tiny;
      ASSERT_TRUE(same_bits(got_p, want_p)) << got_p << " vs " << want_p;
    }
  }
}
#endif

}  // namespace
}  // namespace cedar
