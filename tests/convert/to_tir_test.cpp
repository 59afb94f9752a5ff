// SPEC §4, seed Alg 9: IDR → TIR is conservative — a −1 (+1) cell lies wholly inside (outside).
// Checked at every cell's corners, centre and random points against the exact distance or the
// brute-force oracle; the seed's Fig 3.2 (σ ∈ {1, ½, ¼}) is produced and checked.

#include <gtest/gtest.h>

#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

template <int n>
void check_scenes(std::uint64_t salt, bool csg, std::size_t count, double spacing) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t decided = 0, cells = 0;
  const std::vector<std::string> kinds = image_kinds(n);
  for (std::size_t s = 0; s < count; ++s) {
    const nlohmann::json scene =
        csg ? rasterizable_csg_scene<n>(rng)
            : oracle::random_primitive_scene(n, kinds[s % kinds.size()], rng, true, s % 4 == 0);
    const Shape<n> shape = shape_of<n>(scene);
    const double sigma = s % 2 ? 0.5 : 0.25;
    const Frame<n> frame = frame_for<n>(shape, sigma, 2 * sigma);
    const Tir<n> tir = to_tir<n>(shape, frame);
    if (!csg) {
      EXPECT_EQ(tir.surround, 1);
    }
    // A tolerance scene must hold for every member: check one random member per scene here.
    const oracle::Oracle oracle(oracle::instantiate(scene["shape"], n, rng), n);
    const auto boundary =
        csg ? std::make_unique<oracle::BoundarySampler>(sampler_for<n>(oracle, frame, 1.0, spacing))
            : nullptr;
    const CheckReport r = check_tir<n>(frame, values_of<n>(tir), oracle, boundary.get(), rng);
    ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump();
    decided += r.checked;
    cells += static_cast<std::size_t>(frame.cell_count());
  }
  EXPECT_GT(decided * 2, cells) << "most cells should be decided";
}

// Issue 18, item 10: dyadic primitives put faces of boxes on cell faces and boundaries through
// cell centres and corners; a cell whose closed box touches the boundary there must not be ±1
// (check_tir tests points on the cell's faces against the exact distance, so a face lying on ∂A
// is seen). Counted, so the test fails if the generator stops producing such cells.
template <int n>
void check_dyadic(std::uint64_t salt, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t on_grid = 0, checked = 0;
  for (int round = 0; round < rounds; ++round)
    for (const char* kind : {"ball", "box", "rounded_box", "capsule"}) {
      const double sigma = round % 2 ? 0.5 : 0.25;
      const nlohmann::json scene = oracle::dyadic_primitive_scene(n, kind, rng, sigma, sigma / 8);
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> frame = frame_for<n>(shape, sigma, 2 * sigma);
      const Tir<n> tir = to_tir<n>(shape, frame);
      const oracle::Oracle exact(scene["shape"], n);
      const CheckReport r = check_tir<n>(frame, values_of<n>(tir), exact, nullptr, rng);
      ASSERT_EQ(r.violated, 0u) << r.first << "\n" << scene.dump();
      checked += r.checked;
      on_grid += count_on_grid<n>(frame, exact, sigma / 2);
    }
  EXPECT_GT(on_grid, 0u) << "no centre on or half a cell from the boundary";
  std::printf("[ info ] n=%d dyadic: %zu cells decided, %zu centres on the σ/2 grid of distances\n",
              n, checked, on_grid);
}

TEST(ToTir, DyadicBoundariesOnTheGrid2D) {
  check_dyadic<2>(13, static_cast<int>(cases(4, 40)));
}
TEST(ToTir, DyadicBoundariesOnTheGrid3D) {
  check_dyadic<3>(14, static_cast<int>(cases(1, 10)));
}

TEST(ToTir, ExactPrimitivesAreConservative2D) {
  check_scenes<2>(11, false, cases(40, 400), 0);
}
TEST(ToTir, ExactPrimitivesAreConservative3D) {
  check_scenes<3>(12, false, cases(8, 80), 0);
}
TEST(ToTir, CsgScenesAreConservative2D) {
  check_scenes<2>(13, true, cases(40, 400), 1.0 / 32);
}
TEST(ToTir, CsgScenesAreConservative3D) {
  check_scenes<3>(14, true, cases(10, 100), 0.125);
}

// The seed's Fig 3.2: the disk as TIRs at 1/σ ∈ {1, 2, 4}.
TEST(ToTir, SeedDiskFigure) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  auto rng = rng_for(15);
  for (const double sigma : {1.0, 0.5, 0.25}) {
    SCOPED_TRACE(sigma);
    const Frame<2> frame = frame_covering<2>(*scene.domain, sigma);
    const Tir<2> tir = to_tir<2>(scene.shape, frame);
    const CheckReport r = check_tir<2>(frame, values_of<2>(tir), exact, nullptr, rng);
    EXPECT_EQ(r.violated, 0u) << r.first;
    // Every cell the circle passes through is 0, and there is at least one of each value.
    std::map<std::int32_t, int> seen;
    for (std::int64_t y = 0; y < frame.size[1]; ++y)
      for (std::int64_t x = 0; x < frame.size[0]; ++x) ++seen[tir.value(Index<2>{{x, y}})];
    EXPECT_GT(seen[-1], 0);
    EXPECT_GT(seen[0], 0);
    EXPECT_GT(seen[1], 0);
  }
}

}  // namespace
}  // namespace cedar::test
