// SPEC §4 and §3.1, seed §7.1: IDR → CDR. Every cell's claim is checked against the exact
// distance (MPFR oracle) for the analytic primitives under random rigid motions and scales, and
// against the brute-force boundary sampler for CSG scenes; tightness (SPEC §5.2) is measured for
// exact shapes; the seed's disk figures 6.1–6.4 are produced and checked.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

template <int n>
void check_primitives(std::uint64_t salt, const std::vector<double>& sigmas) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t checked = 0, loose = 0, undecided = 0;
  for (const std::string& kind : image_kinds(n)) {
    for (const double sigma : sigmas) {
      for (const int bits : {2, 4, 8, 16}) {
        const double delta = sigma * static_cast<double>(1 + rng() % 3);
        const nlohmann::json scene =
            oracle::random_primitive_scene(n, kind, rng, /*transforms=*/true, /*intervals=*/false);
        const Shape<n> shape = shape_of<n>(scene);
        const Frame<n> frame = frame_for<n>(shape, sigma, delta + 2 * sigma);
        ASSERT_TRUE(check_exact_centres<n>(frame));
        const Quant q = Quant::from_delta(delta, bits);
        const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
        EXPECT_EQ(cdr.surround, q.m);  // primitives are bounded
        const oracle::Oracle exact(scene["shape"], n);
        const CheckReport r = check_cdr_exact<n>(frame, q, values_of<n>(cdr), exact);
        ASSERT_EQ(r.violated, 0u) << r.first << "\n"
                                  << scene.dump() << " sigma " << sigma << " bits " << bits;
        checked += r.checked;
        loose += r.loose;
        undecided += r.undecided;
      }
    }
  }
  // Tightness: a cell is loose only where its centre's interval straddles a rounding threshold.
  EXPECT_LE(loose * 1000, checked) << loose << " loose cells of " << checked;
  EXPECT_LE(undecided * 1000, checked);
  std::printf("[ info ] n=%d: %zu claims checked, %zu loose, %zu undecided\n", n, checked, loose,
              undecided);
}

TEST(ToCdr, ExactPrimitivesAreValidAndTight2D) {
  check_primitives<2>(1, {1.0, 0.5, 0.25});
}
TEST(ToCdr, ExactPrimitivesAreValidAndTight3D) {
  check_primitives<3>(2, {1.0, 0.5});
}
// Issue 18, item 4: 1-D and 4-D images against the same exact oracle.
TEST(ToCdr, ExactPrimitivesAreValidAndTight1D) {
  check_primitives<1>(7, {1.0, 0.5, 0.25});
}
TEST(ToCdr, ExactPrimitivesAreValidAndTight4D) {
  check_primitives<4>(8, {1.0});
}

// Issue 18, item 10: boundaries on the grid. Dyadic primitives put the boundary through cell
// centres (distance exactly 0: the cell must claim nothing) and distances exactly on the
// quantisation thresholds γ(u − ½) (the claim rad(u) then equals the distance: valid, and a step
// more is false). The test counts both kinds of cells, so a generator that stopped producing
// them would fail it.
template <int n>
void check_dyadic(std::uint64_t salt) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  const double sigma = 0.5, gamma = 1.0 / 16;
  const Quant q = Quant::make(gamma, 15, 5);
  std::size_t checked = 0, loose = 0, on_threshold = 0, through_centres = 0;
  for (const char* kind : {"ball", "box", "rounded_box", "capsule"}) {
    for (int rep = 0; rep < 3; ++rep) {
      const nlohmann::json scene = oracle::dyadic_primitive_scene(n, kind, rng, sigma, gamma);
      SCOPED_TRACE(scene.dump());
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, q.delta() + 2 * sigma);
      ASSERT_TRUE(check_exact_centres<n>(frame));
      const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
      const oracle::Oracle exact(scene["shape"], n);
      const CheckReport r = check_cdr_exact<n>(frame, q, values_of<n>(cdr), exact);
      ASSERT_EQ(r.violated, 0u) << r.first;
      checked += r.checked;
      loose += r.loose;
      for_each_cell<n>(frame, 0, [&](const Index<n>& p) {
        const oracle::Bracket d = exact.exact_distance(as_vector<n>(frame.centre_point(p)));
        if (d.lo != d.hi) return;
        if (d.lo == 0) {
          ++through_centres;
          EXPECT_EQ(cdr.value(p), 0) << cell_text<n>(p, frame.centre_point(p), cdr.value(p));
        }
        const double steps = std::fabs(d.lo) / (gamma / 2);  // exact: γ/2 is a power of two
        if (steps == std::floor(steps) && std::fmod(steps, 2.0) == 1.0 && steps < 2 * q.m)
          ++on_threshold;
      });
    }
  }
  EXPECT_GT(through_centres, 0u);
  EXPECT_GT(on_threshold, 0u);
  std::printf(
      "[ info ] n=%d dyadic: %zu claims, %zu loose, %zu centres on the boundary, %zu "
      "distances on a threshold\n",
      n, checked, loose, through_centres, on_threshold);
}

TEST(ToCdr, DyadicBoundariesOnTheGrid2D) {
  check_dyadic<2>(11);
}
TEST(ToCdr, DyadicBoundariesOnTheGrid3D) {
  check_dyadic<3>(12);
}

template <int n>
void check_tolerances(std::uint64_t salt) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  for (const std::string& kind : image_kinds(n)) {
    const nlohmann::json scene =
        oracle::random_primitive_scene(n, kind, rng, true, /*intervals=*/true);
    const Shape<n> shape = shape_of<n>(scene);
    const double sigma = 0.5;
    const Frame<n> frame = frame_for<n>(shape, sigma, 3 * sigma);
    const Quant q = Quant::from_delta(2 * sigma, 8);
    const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
    // Valid for every member of the tolerances: checked against three of them.
    for (int member = 0; member < 3; ++member) {
      const oracle::Oracle exact(oracle::instantiate(scene["shape"], n, rng), n);
      const CheckReport r = check_cdr_exact<n>(frame, q, values_of<n>(cdr), exact);
      ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump();
    }
  }
}

TEST(ToCdr, ToleranceShapesAreValidForEveryMember2D) {
  check_tolerances<2>(3);
}
TEST(ToCdr, ToleranceShapesAreValidForEveryMember3D) {
  check_tolerances<3>(4);
}

template <int n>
void check_csg(std::uint64_t salt, std::size_t scenes, double spacing, double coarse = 1.0) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t checked = 0;
  for (std::size_t s = 0; s < scenes; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<n>(rng);
    const Shape<n> shape = shape_of<n>(scene);
    const double sigma = (s % 2 ? 0.5 : 0.25) * coarse;
    const double delta = 2 * sigma;
    const Frame<n> frame = frame_for<n>(shape, sigma, delta + 2 * sigma);
    const Quant q = Quant::from_delta(delta, s % 3 ? 8 : 4);
    const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
    const oracle::Oracle weak(scene["shape"], n);
    const oracle::BoundarySampler boundary = sampler_for<n>(weak, frame, 2 * delta, spacing);
    const CheckReport r = check_cdr_weak<n>(frame, q, values_of<n>(cdr), boundary);
    ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump();
    checked += r.checked;
  }
  EXPECT_GT(checked, scenes * 10);
}

// Issue 18, item 5: tolerances combined with CSG. Union, intersection and difference of 2–3
// primitives whose parameters are narrow intervals (random motions and scales): the image must
// hold for every member of the tree, checked for three random members each against their own
// boundary sampler (refutes_ball, check_cdr_weak).
template <int n>
void check_csg_tolerances(std::uint64_t salt, std::size_t scenes, double spacing) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  const auto kinds = image_kinds(n);
  std::size_t checked = 0;
  for (std::size_t s = 0; s < scenes; ++s) {
    nlohmann::json children = nlohmann::json::array();
    const std::size_t count = 2 + rng() % 2;
    for (std::size_t c = 0; c < count; ++c)
      children.push_back(
          oracle::random_primitive_scene(n, kinds[rng() % kinds.size()], rng, true, true)["shape"]);
    const char* op = s % 3 == 0 ? "union" : s % 3 == 1 ? "intersection" : "difference";
    nlohmann::json scene = {{"dimension", n}, {"shape", {{op, children}}}};
    SCOPED_TRACE(scene.dump());
    const Shape<n> shape = shape_of<n>(scene);
    if (shape.bounds().kind != Bounds<n>::Kind::bounded) continue;  // e.g. disjoint parts
    const double sigma = s % 2 ? 0.5 : 0.25;
    const Quant q = Quant::from_delta(2 * sigma, 8);
    const Frame<n> frame = frame_for<n>(shape, sigma, q.delta() + 2 * sigma);
    const Cdr<n> cdr = to_cdr<n>(shape, frame, q);
    for (int member = 0; member < 3; ++member) {
      const oracle::Oracle weak(oracle::instantiate(scene["shape"], n, rng), n);
      const oracle::BoundarySampler boundary = sampler_for<n>(weak, frame, 2 * q.delta(), spacing);
      const CheckReport r = check_cdr_weak<n>(frame, q, values_of<n>(cdr), boundary);
      ASSERT_EQ(r.violated, 0u) << r.first << "\nmember " << member;
      checked += r.checked;
    }
  }
  EXPECT_GT(checked, scenes * 10);
}

TEST(ToCdr, CsgWithTolerancesIsValidForEveryMember2D) {
  check_csg_tolerances<2>(15, cases(15, 150), 1.0 / 32);
}
TEST(ToCdr, CsgWithTolerancesIsValidForEveryMember3D) {
  check_csg_tolerances<3>(16, cases(2, 20), 0.25);
}

TEST(ToCdr, CsgScenesAreValid2D) {
  check_csg<2>(5, cases(60, 600), 1.0 / 32);
}
TEST(ToCdr, CsgScenesAreValid3D) {
  check_csg<3>(6, cases(15, 150), 0.125);
}
TEST(ToCdr, CsgScenesAreValid1D) {
  check_csg<1>(9, cases(60, 600), 1.0 / 64);
}
TEST(ToCdr, CsgScenesAreValid4D) {
  check_csg<4>(10, cases(2, 20), 1.5, 4.0);  // σ = 1 and 2, a coarse sampler: 4-D is costly
}

// The seed's Fig 6.1–6.3 (σ = δ ∈ {1, ½, ¼}, m = 127) and Fig 6.4 (σ = 1, δ = 2).
TEST(ToCdr, SeedDiskFigures) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  struct Figure {
    const char* name;
    double sigma, delta;
  };
  for (const Figure f : {Figure{"6.1", 1.0, 1.0}, Figure{"6.2", 0.5, 0.5},
                         Figure{"6.3", 0.25, 0.25}, Figure{"6.4", 1.0, 2.0}}) {
    SCOPED_TRACE(std::string("Fig ") + f.name);
    const Frame<2> frame = frame_covering<2>(*scene.domain, f.sigma);
    EXPECT_EQ(frame.size[0], static_cast<std::int64_t>(16 / f.sigma));
    const Quant q = Quant::from_delta(f.delta, 8);
    EXPECT_EQ(q.m, 127);
    const Cdr<2> cdr = to_cdr<2>(scene.shape, frame, q);
    const CheckReport r = check_cdr_exact<2>(frame, q, values_of<2>(cdr), exact);
    EXPECT_EQ(r.violated, 0u) << r.first;
    EXPECT_EQ(r.loose, 0u);
    // The centre cell lies deep inside: saturated.
    EXPECT_EQ(cdr.value(Index<2>{{frame.size[0] / 2, frame.size[1] / 2}}), -127);
  }
}

TEST(ToCdr, SurroundIsCertifiedOrRefused) {
  // A ball reaching the domain border: the outside cells cannot all be +m.
  const auto tight = parse_scene_as<2>(
      R"({"dimension": 2, "domain": {"min": [0, 0], "max": [10, 10]}, "shape": {"ball": {"center": [5, 5], "radius": 4.5}}})",
      "t");
  const Frame<2> frame = frame_covering<2>(*tight.domain, 0.5);
  try {
    (void)to_cdr<2>(tight.shape, frame, Quant::from_delta(1.0, 8));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(
        std::string(e.what()).find("cannot certify the value of the cells outside the domain"),
        std::string::npos)
        << e.what();
  }
  // The complement of a ball: the surround is inside, −m.
  const auto hole = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"complement": {"ball": {"center": [5, 5], "radius": 2}}}})",
      "t");
  const Frame<2> around = frame_around<2>(complement<2>(hole.shape), 0.5, 2.0);
  const Cdr<2> c = to_cdr<2>(hole.shape, around, Quant::from_delta(1.0, 8));
  EXPECT_EQ(c.surround, -127);
}

TEST(ToCdr, QuantizeRoundsDown) {
  const Quant q = Quant::make(0.25, 10, 5);
  EXPECT_EQ(quantize(Interval(0.0, 1.0), q), 0);    // sign unknown
  EXPECT_EQ(quantize(Interval(0.125, 0.2), q), 1);  // 0.125/0.25 + ½ = 1
  EXPECT_EQ(quantize(Interval(0.12499999, 0.2), q), 0);
  EXPECT_EQ(quantize(Interval(-0.4, -0.375), q), -2);  // 0.375/0.25 + ½ = 2
  EXPECT_EQ(quantize(Interval(100.0, 200.0), q), 10);  // clipped at m
  EXPECT_EQ(quantize(Interval::empty(), q), 0);
}

}  // namespace
}  // namespace cedar::test
