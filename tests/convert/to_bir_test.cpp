// SPEC §4, seed Alg 8: IDR → BIR by centre sampling. For exact shapes a 1-cell's centre is inside
// or on the boundary, a 0-cell's centre is not inside; the seed's Fig 3.1 is produced and checked.

#include <gtest/gtest.h>

#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

template <int n>
void check_primitives(std::uint64_t salt, std::size_t count) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  const std::vector<std::string> kinds = image_kinds(n);
  for (std::size_t s = 0; s < count; ++s) {
    const nlohmann::json scene =
        oracle::random_primitive_scene(n, kinds[s % kinds.size()], rng, true, false);
    const Shape<n> shape = shape_of<n>(scene);
    const Frame<n> frame = frame_for<n>(shape, s % 2 ? 0.5 : 0.25, 0.5);
    const Bir<n> bir = to_bir<n>(shape, frame);
    EXPECT_EQ(bir.surround, 0);
    const CheckReport r =
        check_bir_exact<n>(frame, values_of<n>(bir), oracle::Oracle(scene["shape"], n));
    ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump();
  }
}

// Issue 18, item 10: dyadic primitives put the boundary through cell centres (counted, so the
// test fails if the generator stops producing them). A 1-cell's centre must be inside or on the
// boundary, a 0-cell's not inside (check_bir_exact, exact distances); and a centre exactly on the
// boundary must be 1 for a ball, box or rounded box (B = 1 iff h̃(ċ).hi ≤ 0, and at these dyadic
// points their h̃ is exact: [0, 0]; a capsule's projection onto its axis is not dyadic, so its
// hi may round above 0) — check_bir_exact alone lets such a centre be 0 (not conservative).
template <int n>
void check_dyadic(std::uint64_t salt, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t through_centres = 0, decided_on_boundary = 0;
  for (int round = 0; round < rounds; ++round)
    for (const char* kind : {"ball", "box", "rounded_box", "capsule"}) {
      const double sigma = round % 2 ? 0.5 : 0.25;
      const nlohmann::json scene = oracle::dyadic_primitive_scene(n, kind, rng, sigma, sigma / 8);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, 0.5);
      const Bir<n> bir = to_bir<n>(shape, frame);
      const oracle::Oracle exact(scene["shape"], n);
      const CheckReport r = check_bir_exact<n>(frame, values_of<n>(bir), exact);
      ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump();
      for_each_cell<n>(frame, 0, [&](const Index<n>& p) {
        const oracle::Bracket d = exact.exact_distance(as_vector<n>(frame.centre_point(p)));
        if (d.lo != 0 || d.hi != 0) return;
        ++through_centres;
        if (std::string(kind) == "capsule") return;
        ++decided_on_boundary;
        EXPECT_EQ(bir.value(p), 1)
            << cell_text<n>(p, frame.centre_point(p), bir.value(p)) << ": on the boundary\n"
            << scene.dump();
      });
      if (::testing::Test::HasFailure()) return;
    }
  EXPECT_GT(decided_on_boundary, 0u);
  std::printf("[ info ] n=%d dyadic: %zu centres on the boundary (%zu not of a capsule: 1)\n", n,
              through_centres, decided_on_boundary);
}

TEST(ToBir, DyadicBoundariesOnTheGrid2D) {
  check_dyadic<2>(23, static_cast<int>(cases(4, 40)));
}
TEST(ToBir, DyadicBoundariesOnTheGrid3D) {
  check_dyadic<3>(24, static_cast<int>(cases(4, 10)));
}

TEST(ToBir, CentresDecideTheCells2D) {
  check_primitives<2>(21, cases(40, 400));
}
TEST(ToBir, CentresDecideTheCells3D) {
  check_primitives<3>(22, cases(14, 140));
}

// The seed's Fig 3.1: the disk as BIRs at 1/σ ∈ {1, 2, 4}; the 1-cells' area approaches π r².
TEST(ToBir, SeedDiskFigure) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  double previous_error = 1e9;
  for (const double sigma : {1.0, 0.5, 0.25}) {
    SCOPED_TRACE(sigma);
    const Frame<2> frame = frame_covering<2>(*scene.domain, sigma);
    const Bir<2> bir = to_bir<2>(scene.shape, frame);
    EXPECT_EQ(check_bir_exact<2>(frame, values_of<2>(bir), exact).violated, 0u);
    double area = 0;
    for (std::int64_t y = 0; y < frame.size[1]; ++y)
      for (std::int64_t x = 0; x < frame.size[0]; ++x)
        area += bir.value(Index<2>{{x, y}}) * sigma * sigma;
    const double error = std::fabs(area - 3.14159265358979 * 25);
    EXPECT_LT(error, previous_error * 1.01);
    previous_error = error;
  }
}

}  // namespace
}  // namespace cedar::test
