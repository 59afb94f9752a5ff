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
