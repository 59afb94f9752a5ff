// SPEC §6.3, seed §7.3 and Alg 14: TIR → CDR with coarsening k is correct for every shape the TIR
// represents. TIRs are made with to_tir of analytic shapes (every primitive kind under random
// rigid motions and scales, some with tolerances) and of random CSG scenes; every coarse cell and
// a ring of surround cells is checked against the exact distance (check_cdr_exact) or, for CSG,
// the brute-force boundary sampler (check_cdr_weak), for several k, σ, δ and b, in 2-D and 3-D.
// Outputs are consistent (check_consistent); 1 and 2 threads agree bit for bit; the seed's
// Fig 7.2 set-up (the disk as a TIR at σ = ¼, 64² → CDR σ = 1, 16², m = 127, δ = 2) is produced and
// checked.

#include <gtest/gtest.h>

#include "cedar/error.hpp"
#include "cedar/properties.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

struct Tally {
  std::size_t images = 0, checked = 0, undecided = 0, loose = 0;
};

ConvertOptions threads(int count) {
  ConvertOptions o;
  o.exec.threads = count;
  return o;
}

// The checks every produced CDR must pass, whatever its source.
template <int n>
void check_consistent_and_threads(const Tir<n>& tir, int k, const Quant& q, const Cdr<n>& cdr,
                                  bool compare_threads) {
  const PropertyReport consistent = check_consistent<n>(cdr);
  EXPECT_EQ(consistent.violated, 0) << (consistent.worst.empty() ? "" : consistent.worst[0].what);
  EXPECT_EQ(consistent.undecided, 0);
  if (compare_threads) {
    EXPECT_TRUE(cdr == to_cdr<n>(tir, k, q, threads(2))) << "1 vs 2 threads";
  }
}

template <int n>
void check_primitives(std::uint64_t salt, const std::vector<double>& fine_sigmas, int rounds) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  Tally tally;
  const std::vector<int> bits = {2, 4, 8, 16};
  for (int round = 0; round < rounds; ++round) {
    for (const std::string& kind : image_kinds(n)) {
      const double sigma_f = fine_sigmas[rng() % fine_sigmas.size()];
      const int k = 1 + static_cast<int>(rng() % 5);
      const double sigma = sigma_f * k;
      const double delta = sigma * static_cast<double>(1 + rng() % 3) / (rng() % 2 ? 1 : 2);
      const Quant q = Quant::from_delta(delta, bits[rng() % bits.size()]);
      const bool tolerances = rng() % 4 == 0;
      const nlohmann::json scene = oracle::random_primitive_scene(n, kind, rng, true, tolerances);
      SCOPED_TRACE(scene.dump() + " sigma_f " + std::to_string(sigma_f) + " k " +
                   std::to_string(k) + " delta " + std::to_string(delta) + " m " +
                   std::to_string(q.m));
      const Shape<n> shape = shape_of<n>(scene);
      const Frame<n> fine = frame_for<n>(shape, sigma_f, delta + 2 * sigma);
      const Tir<n> tir = to_tir<n>(shape, fine);
      const Cdr<n> cdr = to_cdr<n>(tir, k, q, threads(1));
      ASSERT_TRUE(check_exact_centres<n>(cdr.frame));
      EXPECT_EQ(cdr.surround, q.m);
      // Correct for every shape the TIR represents: for a tolerance scene, for several members.
      for (int member = 0; member < (tolerances ? 3 : 1); ++member) {
        const oracle::Oracle exact(
            tolerances ? oracle::instantiate(scene["shape"], n, rng) : scene["shape"], n);
        const CheckReport r = check_cdr_exact<n>(cdr.frame, q, values_of<n>(cdr), exact);
        ASSERT_EQ(r.violated, 0u) << r.first;
        tally.checked += r.checked;
        tally.undecided += r.undecided;
        tally.loose += r.loose;
      }
      check_consistent_and_threads<n>(tir, k, q, cdr, round == 0);
      ++tally.images;
    }
  }
  EXPECT_GT(tally.checked, tally.images * 20);
  EXPECT_LE(tally.undecided * 1000, tally.checked);
  std::printf(
      "[ info ] n=%d: %zu CDRs, %zu claims checked, %zu undecided, %zu cells could gain a step "
      "(a TIR knows the shape only to σ_f)\n",
      n, tally.images, tally.checked, tally.undecided, tally.loose);
}

TEST(TirToCdr, ExactPrimitivesAreCorrect2D) {
  check_primitives<2>(301, {0.5, 0.25, 0.125}, static_cast<int>(cases(15, 150)));
}
TEST(TirToCdr, ExactPrimitivesAreCorrect3D) {
  check_primitives<3>(302, {0.5, 0.25}, static_cast<int>(cases(2, 20)));
}

template <int n>
void check_csg(std::uint64_t salt, std::size_t scenes, double spacing) {
  auto rng = rng_for(salt);
  SCOPED_TRACE(seed_note());
  std::size_t checked = 0;
  for (std::size_t s = 0; s < scenes; ++s) {
    const nlohmann::json scene = rasterizable_csg_scene<n>(rng);
    SCOPED_TRACE(scene.dump());
    const Shape<n> shape = shape_of<n>(scene);
    const double sigma_f = s % 2 ? 0.25 : 0.125;
    const int k = 1 + static_cast<int>(s % 4);
    const double delta = 2 * sigma_f * k;
    const Quant q = Quant::from_delta(delta, s % 3 ? 8 : 4);
    const Frame<n> fine = frame_for<n>(shape, sigma_f, delta + 2 * sigma_f * k);
    const Tir<n> tir = to_tir<n>(shape, fine);
    const Cdr<n> cdr = to_cdr<n>(tir, k, q, threads(1));
    const oracle::Oracle weak(scene["shape"], n);
    const oracle::BoundarySampler boundary = sampler_for<n>(weak, cdr.frame, 2 * delta, spacing);
    const CheckReport r = check_cdr_weak<n>(cdr.frame, q, values_of<n>(cdr), boundary);
    ASSERT_EQ(r.violated, 0u) << r.first;
    checked += r.checked;
    check_consistent_and_threads<n>(tir, k, q, cdr, s < 3);
  }
  EXPECT_GT(checked, scenes * 10);
}

TEST(TirToCdr, CsgScenesAreCorrect2D) {
  check_csg<2>(303, cases(30, 300), 1.0 / 32);
}
TEST(TirToCdr, CsgScenesAreCorrect3D) {
  check_csg<3>(304, cases(6, 60), 0.125);
}

// The seed's Fig 7.2: the disk (radius 5 at (8, 8) in [0, 16]²) as a TIR at σ = ¼ (64²) → CDR with
// k = 4 (σ = 1, 16²), m = 127, δ = 2.
TEST(TirToCdr, SeedFigure7_2) {
  const auto scene = parse_scene_as<2>(kDiskScene, "disk");
  const oracle::Oracle exact(nlohmann::json::parse(kDiskScene)["shape"], 2);
  const Frame<2> fine = frame_covering<2>(*scene.domain, 0.25);
  ASSERT_EQ(fine.size, (Index<2>{{64, 64}}));
  const Tir<2> tir = to_tir<2>(scene.shape, fine);
  const Quant q = Quant::from_delta(2.0, 8);
  ASSERT_EQ(q.m, 127);
  const Cdr<2> cdr = to_cdr<2>(tir, 4, q);
  EXPECT_EQ(cdr.frame.sigma, 1.0);
  EXPECT_EQ(cdr.frame.size, (Index<2>{{16, 16}}));
  EXPECT_EQ(cdr.frame.origin, (Vec<2>{{0, 0}}));
  EXPECT_EQ(cdr.surround, 127);
  const CheckReport r = check_cdr_exact<2>(cdr.frame, q, values_of<2>(cdr), exact, 2);
  EXPECT_EQ(r.violated, 0u) << r.first;
  EXPECT_EQ(r.undecided, 0u);
  EXPECT_EQ(cdr.value(Index<2>{{8, 8}}), -127);  // the centre lies deep inside
  check_consistent_and_threads<2>(tir, 4, q, cdr, true);
  // Against the CDR made from the disk itself (tight): the same sign, never a larger magnitude.
  const Cdr<2> direct = to_cdr<2>(scene.shape, frame_covering<2>(*scene.domain, 1.0), q);
  std::size_t same = 0, zero = 0;
  for_each_cell<2>(cdr.frame, 0, [&](const Index<2>& p) {
    const std::int32_t u = cdr.value(p), v = direct.value(p);
    EXPECT_TRUE(u == 0 || (u > 0) == (v > 0)) << p[0] << " " << p[1];
    EXPECT_LE(std::abs(u), std::abs(v)) << p[0] << " " << p[1];
    same += u == v;
    zero += u == 0;
  });
  std::printf("[ info ] Fig 7.2: %zu of 256 cells as in the direct CDR, %zu zero, %zu loose\n",
              same, zero, r.loose);
}

TEST(TirToCdr, ThreadsAgreeOnLargeImages) {
  const auto ball3 = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})", "ball");
  const Frame<3> fine3 = frame_covering<3>(Box<3>{{{0, 0, 0}}, {{16, 16, 16}}}, 0.125);
  const Tir<3> tir3 = to_tir<3>(ball3.shape, fine3);
  for (const int k : {1, 2}) {
    const Quant q = Quant::from_delta(2 * 0.125 * k, 8);
    const Cdr<3> a = to_cdr<3>(tir3, k, q, threads(1));
    EXPECT_GT(a.grid.chunk_count(), k == 1 ? 7 : 0);
    EXPECT_TRUE(a == to_cdr<3>(tir3, k, q, threads(2))) << "k " << k;
    EXPECT_TRUE(a == to_cdr<3>(tir3, k, q)) << "k " << k;
  }
  const auto disk = parse_scene_as<2>(kDiskScene, "disk");
  const Tir<2> tir2 = to_tir<2>(disk.shape, frame_covering<2>(*disk.domain, 1.0 / 32));
  for (const int k : {1, 3}) {
    const Quant q = Quant::from_delta(3.0 / 32 * k, 4);
    EXPECT_TRUE(to_cdr<2>(tir2, k, q, threads(1)) == to_cdr<2>(tir2, k, q, threads(2)));
  }
}

TEST(TirToCdr, RejectsBadInput) {
  const auto disk = parse_scene_as<2>(kDiskScene, "disk");
  const Tir<2> tir = to_tir<2>(disk.shape, frame_covering<2>(*disk.domain, 0.25));
  const Quant q = Quant::from_delta(1.0, 8);
  const auto message = [&](const Tir<2>& t, int k) -> std::string {
    try {
      (void)to_cdr<2>(t, k, q);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(tir, 0).find("(TIR -> CDR): the coarsening factor k must be >= 1, got 0"),
            std::string::npos)
      << message(tir, 0);
  Tir<2> unknown = tir;
  unknown.surround = 0;
  EXPECT_NE(message(unknown, 2).find("surround value 0 is neither certainly inside nor"),
            std::string::npos)
      << message(unknown, 2);
  // A disk reaching within 0.1 of the border: the TIR is fine, but the coarse cells just outside
  // the domain are closer than rad(m) to its boundary cells.
  const auto near = parse_scene_as<2>(
      R"({"dimension": 2, "shape": {"ball": {"center": [5, 5], "radius": 4.9}}})", "near");
  const Tir<2> tight = to_tir<2>(near.shape, frame_covering<2>(Box<2>{{{0, 0}}, {{10, 10}}}, 0.25));
  EXPECT_EQ(tight.surround, 1);
  EXPECT_NE(message(tight, 1).find("cannot certify the surround value 127"), std::string::npos)
      << message(tight, 1);
}

}  // namespace
}  // namespace cedar::test
