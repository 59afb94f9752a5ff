// SPEC §4 "Hierarchical pruning", DESIGN "Performance design": pruned and unpruned conversions
// agree bit for bit, and so do 1 and 2 threads, for all three kinds on random scenes in 1–4 D;
// pruning does less work; progress is reported.

#include <gtest/gtest.h>

#include <array>

#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

template <int n>
void check_equivalence(std::uint64_t salt, std::size_t count, double sigma) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  for (std::size_t s = 0; s < count; ++s) {
    const nlohmann::json scene = n <= 3
                                     ? rasterizable_csg_scene<n>(rng)
                                     : oracle::random_primitive_scene(n, "ball", rng, false, false);
    SCOPED_TRACE(scene.dump());
    const Shape<n> shape = shape_of<n>(scene);
    const Quant q = Quant::from_delta(2 * sigma, s % 2 ? 8 : 3);
    const Frame<n> frame = frame_for<n>(shape, sigma, q.delta() + 2 * sigma);
    ConvertOptions one, two, flat;
    one.exec.threads = 1;
    two.exec.threads = 2;
    flat.prune = false;
    const Converted<Cdr<n>> pruned = to_cdr_with_stats<n>(shape, frame, q, one);
    const Converted<Cdr<n>> unpruned = to_cdr_with_stats<n>(shape, frame, q, flat);
    const Cdr<n>& a = pruned.image;
    const ConvertStats &pruned_stats = pruned.stats, &flat_stats = unpruned.stats;
    ASSERT_TRUE(a == to_cdr<n>(shape, frame, q, two));
    for (const int threads : {3, 7}) {  // issue 18: counts that do not divide the chunks evenly
      ConvertOptions more;
      more.exec.threads = threads;
      ASSERT_TRUE(a == to_cdr<n>(shape, frame, q, more)) << threads << " threads";
    }
    ASSERT_TRUE(a == unpruned.image);
    EXPECT_LE(pruned_stats.cell_evaluations, flat_stats.cell_evaluations);
    EXPECT_EQ(flat_stats.cell_evaluations, frame.cell_count());
    const Tir<n> t = to_tir<n>(shape, frame, one);
    ASSERT_TRUE(t == to_tir<n>(shape, frame, two));
    ASSERT_TRUE(t == to_tir<n>(shape, frame, flat));
    const Bir<n> b = to_bir<n>(shape, frame, one);
    ASSERT_TRUE(b == to_bir<n>(shape, frame, two));
    ASSERT_TRUE(b == to_bir<n>(shape, frame, flat));
  }
}

TEST(Rasterize, PrunedEqualsUnprunedAndThreadsDoNotMatter1D) {
  check_equivalence<1>(31, 20, 1.0 / 64);
}
TEST(Rasterize, PrunedEqualsUnprunedAndThreadsDoNotMatter2D) {
  check_equivalence<2>(32, cases(40, 400), 0.125);
}
TEST(Rasterize, PrunedEqualsUnprunedAndThreadsDoNotMatter3D) {
  check_equivalence<3>(33, cases(12, 120), 0.25);
}
TEST(Rasterize, PrunedEqualsUnprunedAndThreadsDoNotMatter4D) {
  check_equivalence<4>(34, 3, 1.0);
}

// ConvertOptions::chunk_filter: three images computed with the filters k mod 3 = r hold, in each
// chunk, either exactly the unfiltered image's cells (their own chunks) or the surround (the
// others) — the split cedar-mpi and streaming writes rely on.
template <int n>
void check_chunk_filter(std::uint64_t salt, std::size_t count, double sigma) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  for (std::size_t s = 0; s < count; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<n>(rng);
    SCOPED_TRACE(scene.dump());
    const Shape<n> shape = shape_of<n>(scene);
    const Quant q = Quant::from_delta(2 * sigma, 6);
    const Frame<n> frame = frame_for<n>(shape, sigma, q.delta() + 2 * sigma);
    const Cdr<n> full = to_cdr<n>(shape, frame, q);
    std::array<Cdr<n>, 3> parts;
    for (std::int64_t r = 0; r < 3; ++r) {
      ConvertOptions options;
      options.exec.threads = 2;
      options.chunk_filter = [r](std::int64_t k) { return k % 3 == r; };
      parts[static_cast<std::size_t>(r)] = to_cdr<n>(shape, frame, q, options);
      ASSERT_EQ(parts[static_cast<std::size_t>(r)].surround, full.surround);
    }
    const Index<n> chunks = full.grid.chunk_counts();
    std::int64_t mismatches = 0;
    const Index<n> size = full.grid.size();
    std::int64_t cells = 1;
    for (int i = 0; i < n; ++i) cells *= size[i];
    for (std::int64_t cell = 0; cell < cells; ++cell) {
      Index<n> p;
      std::int64_t rest = cell, chunk = 0, stride = 1;  // Grid's chunk numbering, axis 0 fastest
      for (int i = 0; i < n; ++i) {
        p[i] = rest % size[i];
        rest /= size[i];
        chunk += stride * (p[i] / kChunkSide);
        stride *= chunks[i];
      }
      const std::int64_t owner = chunk % 3;
      for (std::int64_t r = 0; r < 3; ++r) {
        const std::int32_t want = r == owner ? full.grid.get(p) : full.surround;
        mismatches += parts[static_cast<std::size_t>(r)].grid.get(p) != want;
      }
    }
    ASSERT_EQ(mismatches, 0) << full.grid.chunk_count() << " chunks";
  }
}

TEST(Rasterize, ChunkFilterComputesExactlyTheChosenChunks2D) {
  check_chunk_filter<2>(35, cases(10, 100), 1.0 / 32);
}
TEST(Rasterize, ChunkFilterComputesExactlyTheChosenChunks3D) {
  check_chunk_filter<3>(36, cases(2, 20), 1.0 / 16);
}

TEST(Rasterize, PruningFollowsTheBoundaryNotTheVolume) {
  const auto s = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})", "ball");
  std::int64_t previous = 0;
  for (const double res : {8.0, 16.0}) {
    const Frame<3> frame = frame_covering<3>(Box<3>{{{0, 0, 0}}, {{16, 16, 16}}}, 1 / res);
    const ConvertStats stats =
        to_cdr_with_stats<3>(s.shape, frame, Quant::from_delta(2 / res, 8)).stats;
    // Cells evaluated grow like the surface (×4 per halving of σ), not the volume (×8).
    if (previous) {
      EXPECT_LT(stats.cell_evaluations, previous * 5);
    }
    previous = stats.cell_evaluations;
    EXPECT_LT(stats.cell_evaluations, frame.cell_count() / 4);
  }
}

TEST(Rasterize, ProgressReachesOne) {
  const auto s = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})", "ball");
  const Frame<3> frame = frame_covering<3>(Box<3>{{{0, 0, 0}}, {{16, 16, 16}}}, 1.0 / 16);
  std::vector<double> reports;
  ConvertOptions o;
  o.exec.progress = [&](double f) { reports.push_back(f); };
  (void)to_tir<3>(s.shape, frame, o);
  ASSERT_FALSE(reports.empty());
  EXPECT_EQ(reports.back(), 1.0);
  for (std::size_t k = 1; k < reports.size(); ++k) EXPECT_GE(reports[k], reports[k - 1]);
}

}  // namespace
}  // namespace cedar::test
