// SPEC §2: procedural shapes as IDRs, checked against independent oracles (tests/oracles/, which
// read the scene JSON themselves):
//  (a) exact primitives under random rigid motions and uniform scales, with and without
//      tolerance parameters: the exact signed distance (MPFR) at the box corners and at 60 random
//      points of the box lies in the interval, for every member of the tolerances;
//  (b) weak operators on random CSG trees: wherever the interval certifies (lo > 0 or hi < 0),
//      the claim holds at sampled points against a brute-force boundary-distance oracle;
//  (c) certified bounding boxes: no point outside the box belongs to the shape;
//  (d) the one-sided bounds of the CSG and offset nodes (issue 18, item 5): where a node's exact
//      distance follows from its children's, it lies in the interval; a dilation of a convex
//      exact primitive is exact; children with tolerances, every member checked.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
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

// (d) -----------------------------------------------------------------------------------------
// shape.hpp's table and docs/decisions.md: union keeps *upper* (exact outside the union),
// intersection and difference keep *lower* (exact inside), complement swaps them, a dilation by
// r ≥ 0 of an upper child is upper (exact outside it), an erosion of a lower child is lower (exact
// inside it), and a dilation of a convex exact child is exact [seed Theorem 1]. These are more
// than the weak contract (b) checks: a node that shrank its interval where it claims no sign
// (hi lowered while hi > 0, lo raised while lo < 0) keeps the weak contract and breaks these.
// Where the exact distance follows from the children's exact ones (MPFR, tests/oracles) it is
// checked against the interval of boxes around the point:
//   outside a union (every child outside):      d = min dᵢ           (and −min dᵢ for its
//   complement) inside an intersection (every child inside): d = max dᵢ inside A∖B₁∖… (A inside,
//   every Bⱼ outside):   d = max(d_A, −d_Bⱼ) outside a dilation by r of a union:          d = min
//   dᵢ − r        (min dᵢ > r) inside an erosion by r of an intersection:   d = max dᵢ + r (max dᵢ
//   < −r) a dilation of one convex primitive:          the oracle's own exact distance, everywhere.
// A claim is refuted when the exact distance's bracket lies wholly outside the interval. The
// children are exact primitives under random motions and scales; a third of the trees carry
// tolerances, and then every point is checked against three random members of the whole tree.

enum class Composite {
  union_of,
  intersection,
  difference,
  complement_of_union,
  dilated_union,
  eroded_intersection,
  dilated_convex,
};
constexpr Composite kComposites[] = {
    Composite::union_of,       Composite::intersection,
    Composite::difference,     Composite::complement_of_union,
    Composite::dilated_union,  Composite::eroded_intersection,
    Composite::dilated_convex,
};
const char* composite_name(Composite c) {
  switch (c) {
    case Composite::union_of:
      return "union";
    case Composite::intersection:
      return "intersection";
    case Composite::difference:
      return "difference";
    case Composite::complement_of_union:
      return "complement of a union";
    case Composite::dilated_union:
      return "dilation of a union";
    case Composite::eroded_intersection:
      return "erosion of an intersection";
    case Composite::dilated_convex:
      return "dilation of a convex primitive";
  }
  return "?";
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// A primitive moved so that a deep interior point of it (the most interior of 300 samples, for
// the middle member of its tolerances) lands on `at`: the children of intersections overlap there.
template <int n>
nlohmann::json primitive_around(const std::string& kind, const std::array<double, n>& at,
                                bool tolerances, std::mt19937_64& rng) {
  nlohmann::json child =
      oracle::random_primitive_scene(n, kind, rng, /*transforms=*/true, tolerances)["shape"];
  std::mt19937_64 pick(rng());
  const oracle::Oracle o(oracle::instantiate(child, n, pick), n);
  std::array<double, n> best{}, q{};
  double depth = 0.0;
  for (int k = 0; k < 300; ++k) {
    for (int i = 0; i < n; ++i) q[static_cast<std::size_t>(i)] = uniform(rng, 0.0, 16.0);
    const double d = o.approx_distance(q);
    if (d < depth) {
      depth = d;
      best = q;
    }
  }
  if (depth == 0.0) return child;  // no interior point found: leave it where it is
  nlohmann::json by = nlohmann::json::array();
  for (int i = 0; i < n; ++i)
    by.push_back(at[static_cast<std::size_t>(i)] - best[static_cast<std::size_t>(i)]);
  return {{"translate", {{"by", by}, {"shape", std::move(child)}}}};
}

// The tree of one composite, its children exact primitives. `r` is the offset (a tolerance when
// `tolerances`).
template <int n>
nlohmann::json composite_tree(Composite c, const std::array<double, n>& centre, bool tolerances,
                              std::mt19937_64& rng) {
  const auto kinds = oracle::primitive_kinds(n);
  const auto any_kind = [&] { return kinds[rng() % kinds.size()]; };
  const int count = 2 + static_cast<int>(rng() % 2);
  nlohmann::json children = nlohmann::json::array();
  const auto scalar = [&](double x) -> nlohmann::json {
    if (!tolerances) return x;
    return nlohmann::json::array({x - 0.02, x + 0.02});
  };
  switch (c) {
    case Composite::union_of:
    case Composite::complement_of_union:
    case Composite::dilated_union: {
      for (int k = 0; k < count; ++k)
        children.push_back(
            oracle::random_primitive_scene(n, any_kind(), rng, true, tolerances)["shape"]);
      nlohmann::json u = {{"union", children}};
      if (c == Composite::complement_of_union) return {{"complement", u}};
      if (c == Composite::dilated_union)
        return {{"offset", {{"by", scalar(uniform(rng, 0.1, 1.5))}, {"shape", u}}}};
      return u;
    }
    case Composite::intersection:
    case Composite::eroded_intersection: {
      for (int k = 0; k < count; ++k)
        children.push_back(primitive_around<n>(any_kind(), centre, tolerances, rng));
      nlohmann::json x = {{"intersection", children}};
      if (c == Composite::eroded_intersection)
        return {{"offset", {{"by", scalar(-uniform(rng, 0.05, 0.5))}, {"shape", x}}}};
      return x;
    }
    case Composite::difference: {
      children.push_back(primitive_around<n>(any_kind(), centre, tolerances, rng));
      for (int k = 1; k < count; ++k)
        children.push_back(
            oracle::random_primitive_scene(n, any_kind(), rng, true, tolerances)["shape"]);
      return {{"difference", children}};
    }
    case Composite::dilated_convex: {
      std::string kind = any_kind();
      while (kind == "torus") kind = any_kind();
      return {
          {"offset",
           {{"by", scalar(uniform(rng, 0.05, 2.0))},
            {"shape", oracle::random_primitive_scene(n, kind, rng, true, tolerances)["shape"]}}}};
    }
  }
  return {};
}

// The exact signed distance of one member `tree` (instantiated) at p where the composite's
// children determine it, as a bracket [lo, hi]; false where they do not.
template <int n>
bool composite_distance(Composite c, const nlohmann::json& tree, const std::array<double, n>& p,
                        oracle::Bracket& out) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const auto distances = [&](const nlohmann::json& list) {
    std::vector<oracle::Bracket> d;
    for (const auto& child : list) d.push_back(oracle::Oracle(child, n).exact_distance(p));
    return d;
  };
  // a ± b rounded to nearest, widened by one ulp on each side (the error is at most half an ulp).
  const auto shifted = [](oracle::Bracket d, double by) {
    return oracle::Bracket{std::nextafter(d.lo + by, -kInf), std::nextafter(d.hi + by, kInf)};
  };
  const auto minimum = [](const std::vector<oracle::Bracket>& d) {
    oracle::Bracket m{kInf, kInf};
    for (const auto& x : d) m = {std::min(m.lo, x.lo), std::min(m.hi, x.hi)};
    return m;
  };
  const auto maximum = [](const std::vector<oracle::Bracket>& d) {
    oracle::Bracket m{-kInf, -kInf};
    for (const auto& x : d) m = {std::max(m.lo, x.lo), std::max(m.hi, x.hi)};
    return m;
  };
  switch (c) {
    case Composite::union_of:
    case Composite::complement_of_union: {
      const auto& list = c == Composite::union_of ? tree["union"] : tree["complement"]["union"];
      const oracle::Bracket m = minimum(distances(list));
      if (!(m.lo > 0.0)) return false;  // not certainly outside every child
      out = c == Composite::union_of ? m : oracle::Bracket{-m.hi, -m.lo};
      return true;
    }
    case Composite::dilated_union: {
      const double r = tree["offset"]["by"].get<double>();
      const oracle::Bracket m = minimum(distances(tree["offset"]["shape"]["union"]));
      if (!(m.lo > r)) return false;
      out = shifted(m, -r);
      return true;
    }
    case Composite::intersection: {
      const oracle::Bracket m = maximum(distances(tree["intersection"]));
      if (!(m.hi < 0.0)) return false;
      out = m;
      return true;
    }
    case Composite::eroded_intersection: {
      const double r = -tree["offset"]["by"].get<double>();
      const oracle::Bracket m = maximum(distances(tree["offset"]["shape"]["intersection"]));
      if (!(m.hi < -r)) return false;
      out = shifted(m, r);
      return true;
    }
    case Composite::difference: {
      const auto d = distances(tree["difference"]);
      if (!(d[0].hi < 0.0)) return false;
      oracle::Bracket m = d[0];
      for (std::size_t j = 1; j < d.size(); ++j) {
        if (!(d[j].lo > 0.0)) return false;
        m = {std::max(m.lo, -d[j].hi), std::max(m.hi, -d[j].lo)};
      }
      out = m;
      return true;
    }
    case Composite::dilated_convex:
      out = oracle::Oracle(tree, n).exact_distance(p);
      return true;
  }
  return false;
}

template <int n>
void check_one_sided(std::uint64_t salt) {
  auto rng = test::rng_for(salt);
  const std::size_t trees = test::cases(n == 2 ? 20 : 10, 200);
  for (const Composite c : kComposites) {
    std::size_t checked = 0, points = 0;
    for (std::size_t t = 0; t < trees; ++t) {
      const bool tolerances = t % 3 == 0;
      std::array<double, n> centre;
      for (int i = 0; i < n; ++i) centre[static_cast<std::size_t>(i)] = uniform(rng, 6.0, 10.0);
      const nlohmann::json tree = composite_tree<n>(c, centre, tolerances, rng);
      nlohmann::json scene = {{"dimension", n}, {"shape", tree}};
      scene["domain"] = {{"min", std::vector<double>(n, 0.0)},
                         {"max", std::vector<double>(n, 16.0)}};
      const Shape<n> shape = parse<n>(scene);
      // The certification the table states (so the checks below test the claimed bounds).
      const Node& root = shape.root();
      switch (c) {
        case Composite::union_of:
        case Composite::dilated_union:
          ASSERT_TRUE(root.upper) << scene.dump();
          break;
        case Composite::dilated_convex:
          ASSERT_TRUE(root.exact()) << scene.dump();
          break;
        default:
          ASSERT_TRUE(root.lower) << scene.dump();
      }
      std::vector<nlohmann::json> members;
      for (int m = 0; m < (tolerances ? 3 : 1); ++m)
        members.push_back(tolerances ? oracle::instantiate(tree, n, rng) : tree);
      for (int b = 0; b < 12; ++b) {
        IBox<n> box;
        const double side = b % 2 ? 0.5 : 3.0;
        // Around the overlap of an intersection's children, or anywhere near the scene.
        const bool inner = c == Composite::intersection || c == Composite::difference ||
                           c == Composite::eroded_intersection;
        const double reach = inner ? 2.5 : 7.0;
        for (int i = 0; i < n; ++i) {
          const double lo = centre[static_cast<std::size_t>(i)] + uniform(rng, -reach, reach - 1);
          box[i] = b % 5 == 0 ? Interval(lo) : Interval(lo, lo + uniform(rng, 0.0, side));
        }
        const Interval x = shape.eval(box);
        const auto pts = sample_points<n>(box, 16, rng);
        for (std::size_t k = 0; k < pts.size(); ++k, ++points) {
          const nlohmann::json& member = members[k % members.size()];
          oracle::Bracket d;
          if (!composite_distance<n>(c, member, pts[k], d)) continue;
          ++checked;
          ASSERT_FALSE(d.hi < x.lo || x.hi < d.lo)
              << composite_name(c) << ": exact distance [" << d.lo << ", " << d.hi << "] at point "
              << k << " not in the interval\nmember " << member.dump() << "\n"
              << where<n>(scene, box, x);
        }
      }
    }
    // Not vacuous: the exact side of every composite is reached often.
    EXPECT_GT(checked, points / 10) << composite_name(c) << ": " << checked << " of " << points;
    std::printf("[ info ] n=%d %s: %zu of %zu points on the exact side\n", n, composite_name(c),
                checked, points);
  }
}

TEST(Shape, OneSidedBoundsOfCsgAndOffsets2D) {
  check_one_sided<2>(501);
}
TEST(Shape, OneSidedBoundsOfCsgAndOffsets3D) {
  check_one_sided<3>(502);
}

}  // namespace
}  // namespace cedar
