// Issue 14 (speed): the coarse estimate of the adaptive mesher's coarse start
// (src/mesh/coarse_start.cpp), against the exact signed distance of the test ball. The estimate
// certifies nothing (the adaptive mesher checks and certifies the mesh made from it,
// tests/mesh/adaptive_mesh_test.cpp), but a wrong estimate would make the coarse start useless:
// its frame, its signs away from the surface, its distances near it, and the clipping away from
// any change of sign are checked cell by cell.

#include "mesh/coarse_start.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "cedar/cdr.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_extract.hpp"
#include "mesh/mesh_fixtures.hpp"

namespace cedar::test {
namespace {

TEST(CoarseStart, EstimateAgainstExactDistance) {
  for (const auto& [res, bits] : {std::pair{2, 8}, {4, 8}, {4, 16}, {2, 4}}) {
    const Cdr<3> fine = test_ball(res, bits);
    const Mesh<3> plain = to_mesh<3>(fine);
    const double sigma = fine.frame.sigma, gamma = fine.quant.gamma;
    for (const int k : {2, 4}) {
      const std::string what = "1/sigma " + std::to_string(res) + " b " + std::to_string(bits) +
                               " k " + std::to_string(k);
      SCOPED_TRACE(what);
      const Cdr<3> est = mesh_detail::coarse_estimate(fine, plain.vertices, k, {});
      ASSERT_EQ(est.frame.sigma, k * sigma);
      ASSERT_TRUE(est.frame.origin == fine.frame.origin);
      for (int i = 0; i < 3; ++i) ASSERT_EQ(est.frame.size[i], (fine.frame.size[i] + k - 1) / k);
      const std::int32_t mc = est.quant.m;
      ASSERT_GE(mc * gamma, 4 * k * sigma) << "unclipped over every coarse Kuhn edge";
      ASSERT_EQ(est.surround, mc);  // the ball's exterior surround
      // Each coarse cell against the exact signed distance d of its centre (positive outside).
      const double slack = sigma / 2 + 2 * gamma;
      std::int64_t near = 0, beyond_delta = 0, bad_sign = 0, bad_distance = 0, far_clipped = 0;
      for (std::int64_t z = 0; z < est.frame.size[2]; ++z)
        for (std::int64_t y = 0; y < est.frame.size[1]; ++y)
          for (std::int64_t x = 0; x < est.frame.size[0]; ++x) {
            const Index<3> q{x, y, z};
            const Vec<3> c = est.frame.centre_point(q);
            const double d = std::hypot(c[0] - 8, c[1] - 8, c[2] - 8) - 5.0;
            const std::int32_t v = est.value(q);
            ASSERT_NE(v, 0);
            if (std::abs(d) > sigma && (v > 0) != (d > 0)) ++bad_sign;
            if (std::abs(v) < mc) {
              ++near;
              const double e = std::abs(v) * gamma;
              if (std::abs(e - std::abs(d)) > slack) ++bad_distance;
              if (std::abs(d) > fine.quant.delta() + sigma) ++beyond_delta;
            } else if (std::abs(d) < k * sigma / 2) {
              ++far_clipped;  // a centre this near the sphere has a neighbour across it
            }
          }
      EXPECT_EQ(bad_sign, 0);
      EXPECT_EQ(bad_distance, 0) << "|estimate − |d|| ≤ σ/2 + 2γ";
      EXPECT_EQ(far_clipped, 0);
      EXPECT_GT(near, 0);
      if (k == 4) {
        EXPECT_GT(beyond_delta, 0) << "distances beyond δ (BoundField::point) used";
      }
      std::printf("[ info ] %s: %lld cells with a distance, %lld of them beyond delta + sigma\n",
                  what.c_str(), static_cast<long long>(near), static_cast<long long>(beyond_delta));
    }
  }
}

TEST(CoarseStart, SameImageForAnyThreadCount) {
  const Cdr<3> fine = test_ball(4, 8);
  const Mesh<3> plain = to_mesh<3>(fine);
  const Cdr<3> a = mesh_detail::coarse_estimate(fine, plain.vertices, 4, {.threads = 1});
  const Cdr<3> b = mesh_detail::coarse_estimate(fine, plain.vertices, 4, {.threads = 2});
  EXPECT_TRUE(a == b);
}

}  // namespace
}  // namespace cedar::test
