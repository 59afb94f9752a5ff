// SPEC §2: procedural shapes as IDRs, checked against independent oracles (tests/oracles/, which
// read the scene JSON themselves):
//  (a) exact primitives under random rigid motions and uniform scales, with and without
//      tolerance parameters: the exact signed distance (MPFR) at the box corners and at 60 random
//      points of the box lies in the interval, for every member of the tolerances;
//  (b) weak operators on random CSG trees: wherever the interval certifies (lo > 0 or hi < 0),
//      the claim holds at sampled points against a brute-force boundary-distance oracle;
//  (c) certified bounding boxes: no point outside the box belongs to the shape.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "cedar/scene.hpp"
#include "oracles/random_scene.hpp"
#include "oracles/scene_oracle.hpp"
#include "support/test_support.hpp"

namespace cedar {
namespace {

template <int n>
Shape<n> parse(const nlohmann::json& scene) {
  return parse_scene_as<n>(scene.dump(), "random scene " + scene.dump()).shape;
}

// A box of random position and size near [0, 16]ⁿ; some sides degenerate.
template <int n>
IBox<n> random_box(std::mt19937_64& rng, double max_side) {
  std::uniform_real_distribution<double> pos(-1.0, 17.0), side(0.0, max_side);
  IBox<n> b;
  for (int i = 0; i < n; ++i) {
    const double lo = pos(rng);
    b[i] = rng() % 10 == 0 ? Interval(lo) : Interval(lo, lo + side(rng));
  }
  return b;
}

template <int n>
std::vector<std::array<double, n>> sample_points(const IBox<n>& box, int random_points,
                                                 std::mt19937_64& rng) {
  std::vector<std::array<double, n>> pts;
  for (int corner = 0; corner < (1 << n); ++corner) {
    std::array<double, n> p;
    for (int i = 0; i < n; ++i)
      p[static_cast<std::size_t>(i)] = (corner >> i & 1) ? box[i].hi : box[i].lo;
    pts.push_back(p);
  }
  for (int k = 0; k < random_points; ++k) {
    std::array<double, n> p;
    for (int i = 0; i < n; ++i) {
      p[static_cast<std::size_t>(i)] =
          std::uniform_real_distribution<double>(box[i].lo, box[i].hi)(rng);
    }
    pts.push_back(p);
  }
  return pts;
}

template <int n>
std::string where(const nlohmann::json& scene, const IBox<n>& box, const Interval& x) {
  std::string s = "scene " + scene.dump() + "\nbox";
  for (int i = 0; i < n; ++i) s += " " + to_string(box[i]);
  return s + "\ninterval " + to_string(x) + "\n" + test::seed_note();
}

// (a) -----------------------------------------------------------------------------------------

template <int n>
void check_exact_primitive(const std::string& kind, std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  const std::size_t boxes = test::cases(10000, 100000);
  std::size_t checked = 0;
  for (std::size_t b = 0; b < boxes; ++b) {
    const bool tolerances = b % 3 == 0;
    const nlohmann::json scene =
        oracle::random_primitive_scene(n, kind, rng, /*transforms=*/true, tolerances);
    const Shape<n> shape = parse<n>(scene);
    ASSERT_TRUE(shape.exact()) << scene.dump();
    const IBox<n> box = random_box<n>(rng, b % 2 ? 0.5 : 4.0);
    const Interval x = shape.eval(box);
    const auto points = sample_points<n>(box, 60, rng);
    // Tolerances: each point is checked against a random member of every parameter interval
    // (endpoints included), four members per box.
    std::vector<oracle::Oracle> members;
    for (int m = 0; m < (tolerances ? 4 : 1); ++m) {
      members.emplace_back(
          tolerances ? oracle::instantiate(scene["shape"], n, rng) : scene["shape"], n);
      ASSERT_TRUE(members.back().has_exact_distance());
    }
    for (std::size_t k = 0; k < points.size(); ++k) {
      const oracle::Bracket d = members[k % members.size()].exact_distance(points[k]);
      ASSERT_TRUE(x.lo <= d.lo && d.hi <= x.hi) << "exact distance [" << d.lo << ", " << d.hi
                                                << "] at point " << k << " not in the interval\n"
                                                << where<n>(scene, box, x);
      ++checked;
    }
  }
  ::testing::Test::RecordProperty("points_checked", std::to_string(checked));
}

class ExactPrimitive2D : public ::testing::TestWithParam<std::string> {};
class ExactPrimitive3D : public ::testing::TestWithParam<std::string> {};
TEST_P(ExactPrimitive2D, ExactDistanceLiesInTheInterval) {
  check_exact_primitive<2>(GetParam(), 100 + GetParam().size());
}
TEST_P(ExactPrimitive3D, ExactDistanceLiesInTheInterval) {
  check_exact_primitive<3>(GetParam(), 200 + GetParam().size());
}
std::string kind_name(const ::testing::TestParamInfo<std::string>& info) {
  return info.param;
}
INSTANTIATE_TEST_SUITE_P(Shape, ExactPrimitive2D, ::testing::ValuesIn(oracle::primitive_kinds(2)),
                         kind_name);
INSTANTIATE_TEST_SUITE_P(Shape, ExactPrimitive3D, ::testing::ValuesIn(oracle::primitive_kinds(3)),
                         kind_name);

// (b) -----------------------------------------------------------------------------------------

// A box whose centre lies within 1.5 of the boundary (where claims are tight and mistakes show),
// or anywhere when none is found quickly.
template <int n>
IBox<n> box_near_boundary(const oracle::BoundarySampler& boundary, std::mt19937_64& rng,
                          double max_side) {
  IBox<n> box = random_box<n>(rng, max_side);
  for (int tries = 0; tries < 50; ++tries) {
    std::array<double, n> c;
    for (int i = 0; i < n; ++i) c[static_cast<std::size_t>(i)] = mid(box[i]);
    if (boundary.upper_distance(c) < 1.5) break;
    box = random_box<n>(rng, max_side);
  }
  return box;
}

template <int n>
void check_weak_contract(std::uint64_t salt, double spacing) {
  auto rng = test::rng_for(salt);
  const std::size_t trees = test::cases(n == 2 ? 350 : 150, n == 2 ? 3500 : 1500);  // ≥ 500 in all
  std::size_t certified = 0, boxes = 0, points_checked = 0;
  std::vector<double> lo(n, -3.0), hi(n, 19.0);
  for (std::size_t t = 0; t < trees; ++t) {
    const nlohmann::json scene = oracle::random_csg_scene(n, rng, 2, 6);
    const Shape<n> shape = parse<n>(scene);
    const oracle::Oracle exact(scene["shape"], n);
    const oracle::BoundarySampler boundary(exact, n, lo, hi, spacing);
    for (int b = 0; b < 30; ++b, ++boxes) {
      const IBox<n> box = box_near_boundary<n>(boundary, rng, b % 2 ? 0.5 : 3.0);
      const Interval x = shape.eval(box);
      if (!(x.lo > 0.0 || x.hi < 0.0)) continue;
      ++certified;
      const int sign = x.lo > 0.0 ? +1 : -1;
      const double bound = sign > 0 ? x.lo : -x.hi;
      for (const auto& p : sample_points<n>(box, 20, rng)) {
        ASSERT_FALSE(boundary.refutes(p, sign, bound))
            << "claim " << (sign > 0 ? "outside" : "inside") << " at distance >= " << bound
            << " refuted: boundary within " << boundary.upper_distance(p) << ", membership "
            << exact.membership(p) << "\n"
            << where<n>(scene, box, x);
        ++points_checked;
      }
    }
  }
  // Not vacuous: a good share of the random boxes must have been certified.
  EXPECT_GT(certified, boxes / 5) << certified << " of " << boxes << " boxes certified";
  std::printf("[ info ] n=%d: %zu trees, %zu of %zu boxes certified, %zu points checked\n", n,
              trees, certified, boxes, points_checked);
}

TEST(Shape, WeakOperatorsKeepTheContract2D) {
  check_weak_contract<2>(301, 1.0 / 16);
}
TEST(Shape, WeakOperatorsKeepTheContract3D) {
  check_weak_contract<3>(302, 0.25);
}

// (c) -----------------------------------------------------------------------------------------

template <int n>
void check_bounds(std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  std::size_t outside_samples = 0;
  for (std::size_t t = 0; t < test::cases(300, 3000); ++t) {
    const nlohmann::json scene = oracle::random_csg_scene(n, rng, 2, 6);
    const Shape<n> shape = parse<n>(scene);
    const Bounds<n> bounds = shape.bounds();
    if (bounds.kind == Bounds<n>::Kind::unbounded) continue;
    const oracle::Oracle exact(scene["shape"], n);
    std::uniform_real_distribution<double> u(-8.0, 24.0);
    for (int k = 0; k < 400; ++k) {
      std::array<double, n> p;
      bool inside_box = bounds.kind == Bounds<n>::Kind::bounded;
      for (int i = 0; i < n; ++i) {
        p[static_cast<std::size_t>(i)] = u(rng);
        inside_box = inside_box && bounds.box.lo[i] <= p[static_cast<std::size_t>(i)] &&
                     p[static_cast<std::size_t>(i)] <= bounds.box.hi[i];
      }
      if (inside_box) continue;
      ++outside_samples;
      ASSERT_GE(exact.membership(p), 0) << "a point of the shape lies outside its bounds\n"
                                        << scene.dump();
    }
  }
  EXPECT_GT(outside_samples, 1000u);
}

TEST(Shape, BoundsEncloseTheShape2D) {
  check_bounds<2>(401);
}
TEST(Shape, BoundsEncloseTheShape3D) {
  check_bounds<3>(402);
}

}  // namespace
}  // namespace cedar
