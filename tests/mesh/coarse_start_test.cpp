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
#include <random>
#include <string>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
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

// The repair's edge splits (mesh_detail::split_sagging_edges) on the test ball's plain mesh, for
// seeded random sets of triangles. With place() the identity the surface is the same point set:
// area and enclosed volume are unchanged (check_mesh's sums), and so are the checks and the Euler
// characteristic; the counts grow by one vertex and two triangles a split. With place() the
// radial projection onto the sphere every new vertex lies on the sphere, each at the midpoint of
// the edge whose midpoint moves farthest of its triangle (recomputed from the mesh before).
TEST(CoarseStart, EdgeSplitsKeepAClosedOrientedManifold) {
  auto rng = rng_for(1402);
  SCOPED_TRACE(seed_note());
  const Mesh<3> plain = to_mesh<3>(test_ball(1, 8));
  const MeshReport before = check_mesh<3>(plain);
  ASSERT_TRUE(before.ok());
  const auto on_sphere = [](const Vec<3>& p) {
    const double d = std::hypot(p[0] - 8, p[1] - 8, p[2] - 8);
    return Vec<3>{{8 + 5 * (p[0] - 8) / d, 8 + 5 * (p[1] - 8) / d, 8 + 5 * (p[2] - 8) / d}};
  };
  for (int trial = 0; trial < 8; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    std::vector<std::uint32_t> bad;
    const std::uint64_t one_in = 2 + rng() % 20;
    for (std::uint32_t t = 0; t < plain.simplices.size(); ++t)
      if (rng() % one_in == 0) bad.push_back(t);
    for (const bool project : {false, true}) {
      Mesh<3> mesh = plain;
      std::vector<char> fresh;
      const auto place = [&](const Vec<3>& p) { return project ? on_sphere(p) : p; };
      const std::int64_t splits = mesh_detail::split_sagging_edges(mesh, bad, place, fresh);
      ASSERT_GT(splits, 0);
      ASSERT_LE(splits, static_cast<std::int64_t>(bad.size()));
      ASSERT_EQ(mesh.vertices.size(), plain.vertices.size() + static_cast<std::size_t>(splits));
      ASSERT_EQ(mesh.simplices.size(),
                plain.simplices.size() + 2 * static_cast<std::size_t>(splits));
      ASSERT_EQ(fresh.size(), mesh.simplices.size());
      std::int64_t marked = 0;
      for (std::size_t t = 0; t < mesh.simplices.size(); ++t) {
        marked += fresh[t];
        if (t < plain.simplices.size() && !fresh[t]) {
          ASSERT_EQ(mesh.simplices[t], plain.simplices[t]) << "an unmarked triangle is unchanged";
        }
      }
      EXPECT_EQ(marked, 4 * splits) << "two replaced and two added a split";
      const MeshReport after = check_mesh<3>(mesh, {.self_intersections = !project});
      EXPECT_TRUE(after.closed() && after.manifold() && after.oriented()) << after.problems.size();
      EXPECT_EQ(after.degenerate, 0);
      EXPECT_EQ(after.euler, before.euler);
      if (!project) {
        EXPECT_EQ(after.self_intersections, 0);
        EXPECT_NEAR(after.area, before.area, 1e-12 * before.area);
        EXPECT_NEAR(after.volume, before.volume, 1e-12 * before.volume);
      }
      // Each new vertex: on the sphere when projected, and the placed midpoint of the edge of
      // largest move of a marked original triangle that contains both its neighbours there.
      for (std::size_t v = plain.vertices.size(); v < mesh.vertices.size(); ++v) {
        const Vec<3>& p = mesh.vertices[v];
        if (project) {
          EXPECT_NEAR(std::hypot(p[0] - 8, p[1] - 8, p[2] - 8), 5.0, 1e-12);
        }
        bool explained = false;
        for (const std::uint32_t t : bad) {
          const auto& tr = plain.simplices[t];
          double most = -1;
          Vec<3> best{};
          for (int i = 0; i < 3; ++i) {
            const Vec<3>& x = plain.vertices[tr[static_cast<std::size_t>(i)]];
            const Vec<3>& y = plain.vertices[tr[static_cast<std::size_t>((i + 1) % 3)]];
            const Vec<3> mid{{0.5 * (x[0] + y[0]), 0.5 * (x[1] + y[1]), 0.5 * (x[2] + y[2])}};
            const Vec<3> q = place(mid);
            const double moved = std::hypot(q[0] - mid[0], q[1] - mid[1], q[2] - mid[2]);
            if (moved > most) most = moved, best = q;
          }
          if (project ? best == p : false) explained = true;
          if (!project) {
            // The identity moves no midpoint: the longest edge's (ties to the first) is taken;
            // p then lies on an edge of t.
            for (int i = 0; i < 3 && !explained; ++i) {
              const Vec<3>& x = plain.vertices[tr[static_cast<std::size_t>(i)]];
              const Vec<3>& y = plain.vertices[tr[static_cast<std::size_t>((i + 1) % 3)]];
              explained =
                  p == Vec<3>{{0.5 * (x[0] + y[0]), 0.5 * (x[1] + y[1]), 0.5 * (x[2] + y[2])}};
            }
          }
          if (explained) break;
        }
        EXPECT_TRUE(explained) << "vertex " << v;
      }
    }
  }
}

// A placed point that is already a vertex is refused (a split there would stack triangles): with
// place() returning vertex 0's position no edge is split and the mesh is unchanged.
TEST(CoarseStart, EdgeSplitOntoAVertexIsRefused) {
  const Mesh<3> plain = to_mesh<3>(test_ball(1, 8));
  Mesh<3> mesh = plain;
  std::vector<std::uint32_t> all(plain.simplices.size());
  for (std::uint32_t t = 0; t < all.size(); ++t) all[t] = t;
  std::vector<char> fresh;
  const Vec<3> v0 = plain.vertices[0];
  EXPECT_EQ(mesh_detail::split_sagging_edges(
                mesh, all, [&](const Vec<3>&) { return v0; }, fresh),
            0);
  EXPECT_EQ(mesh.vertices, plain.vertices);
  EXPECT_EQ(mesh.simplices, plain.simplices);
}

}  // namespace
}  // namespace cedar::test
