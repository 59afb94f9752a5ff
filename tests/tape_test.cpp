// DESIGN "Core types", SPEC §2: the tape interpreter (point vs interval evaluation, batch vs
// single, independence from the caller's floating-point state) and tape pruning.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cfenv>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "cedar/detail/tape_interpreter.hpp"
#include "cedar/scene.hpp"
#include "cedar/shape.hpp"
#include "oracles/random_scene.hpp"
#include "oracles/scene_oracle.hpp"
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

// The conversions evaluate batches with detail::IntervalKernel: kLanes boxes per run of the tape
// (run_lanes) and a tail either padded to a full batch or run box by box. Its results must be the
// single-box interpreter's (Tape::eval) bit for bit, for every batch length around the lane count.
// Not inlined: no arithmetic may cross the rounding-mode switch (as in the rasterizer).
template <int n>
[[gnu::noinline]] void kernel_batch(const Tape<n>& tape, std::span<const IBox<n>> boxes,
                                    std::span<Interval> out) {
  detail::IntervalKernel<n> kernel(tape.size());
  const RoundingScope scope(RoundingScope::Mode::upward);
  kernel(tape, boxes, out);
}

// Boxes of three kinds: points, small and large boxes.
template <int n>
std::vector<IBox<n>> mixed_boxes(std::mt19937_64& rng, std::size_t count) {
  std::vector<IBox<n>> boxes;
  for (std::size_t k = 0; k < count; ++k) {
    const double side = k % 3 == 0 ? 0.0 : k % 3 == 1 ? 0.25 : 4.0;
    boxes.push_back(random_box<n>(rng, side));
  }
  return boxes;
}

template <int n>
void check_kernel_batches(std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  constexpr std::size_t lanes = detail::IntervalKernel<n>::kLanes;
  const std::size_t lengths[] = {1,         2,         3,         lanes - 1,     lanes,
                                 lanes + 1, lanes + 2, lanes + 3, 2 * lanes + 5, 64};
  for (int s = 0; s < 80; ++s) {
    const Shape<n> shape = random_shape<n>(rng);
    for (const std::size_t count : lengths) {
      const std::vector<IBox<n>> boxes = mixed_boxes<n>(rng, count);
      std::vector<Interval> got(count, Interval::empty());
      kernel_batch<n>(shape.tape(), boxes, got);
      for (std::size_t k = 0; k < count; ++k) {
        const Interval want = shape.eval(boxes[k]);
        ASSERT_TRUE(same_bits(got[k], want))
            << "batch of " << count << ", box " << k << ": " << to_string(got[k]) << " vs "
            << to_string(want) << " single\ntape of " << shape.tape().size() << " instructions";
      }
    }
  }
}
TEST(Tape, KernelBatchesEqualSingleBoxEvaluation2D) {
  check_kernel_batches<2>(33);
}
TEST(Tape, KernelBatchesEqualSingleBoxEvaluation3D) {
  check_kernel_batches<3>(34);
}

// Independently of the interpreter: every exact primitive (random rigid motions and scales),
// evaluated by the kernel's batches, encloses the exact signed distance (MPFR, tests/oracles) at
// the corners and at random points of each box. The sabotaged build (round to nearest in the
// kernels) must fail this.
template <int n>
void check_kernel_batches_exact(std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  SCOPED_TRACE(test::seed_note());
  const std::size_t scenes = test::cases(400, 4000);
  std::size_t checked = 0;
  for (std::size_t t = 0; t < scenes; ++t) {
    const std::vector<std::string> kinds = oracle::primitive_kinds(n);
    const std::string& kind = kinds[t % kinds.size()];
    const nlohmann::json scene =
        oracle::random_primitive_scene(n, kind, rng, /*transforms=*/true, /*tolerances=*/false);
    const Shape<n> shape = parse_scene_as<n>(scene.dump(), "random primitive").shape;
    const oracle::Oracle exact(scene["shape"], n);
    ASSERT_TRUE(exact.has_exact_distance()) << scene.dump();
    std::vector<IBox<n>> boxes;
    for (std::size_t k = 0; k < 2 * detail::IntervalKernel<n>::kLanes + 3; ++k)
      boxes.push_back(random_box<n>(rng, k % 2 ? 0.1 : 2.0));
    std::vector<Interval> got(boxes.size());
    kernel_batch<n>(shape.tape(), boxes, got);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      for (int p = 0; p < (1 << n) + 8; ++p) {
        std::array<double, n> x;
        for (int i = 0; i < n; ++i) {
          const Interval& b = boxes[k][i];
          x[static_cast<std::size_t>(i)] =
              p < (1 << n) ? ((p >> i) & 1 ? b.hi : b.lo) : b.lo + u(rng) * (b.hi - b.lo);
          x[static_cast<std::size_t>(i)] = std::clamp(x[static_cast<std::size_t>(i)], b.lo, b.hi);
        }
        const oracle::Bracket d = exact.exact_distance(x);
        ASSERT_TRUE(got[k].lo <= d.lo && d.hi <= got[k].hi)
            << "exact distance [" << d.lo << ", " << d.hi << "] not in the interval "
            << to_string(got[k]) << " of box " << k << "\nscene " << scene.dump();
        ++checked;
      }
    }
  }
  ::testing::Test::RecordProperty("points_checked", std::to_string(checked));
}
TEST(Tape, KernelBatchesEncloseTheExactDistance2D) {
  check_kernel_batches_exact<2>(35);
}
TEST(Tape, KernelBatchesEncloseTheExactDistance3D) {
  check_kernel_batches_exact<3>(36);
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
