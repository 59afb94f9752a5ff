// Issue 14: certified adaptive meshes (src/mesh/adaptive_mesh.cpp). Every adaptive mesh is
// checked by check_mesh with the exact self-intersection test, and its geometry against the exact
// shape: for the ball, the exact distance of sampled points of every triangle (vertices, edge
// midpoints, centroid, and points inside) is at most the certified bound; for CSG scenes (exact
// distances unavailable) a sampled point is within the bound when points of both certain
// memberships lie within that distance of it (a segment from inside to outside crosses ∂A).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include "cedar/adaptive_mesh.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_bound.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "convert/convert_fixtures.hpp"
#include "mesh/mesh_fixtures.hpp"

namespace cedar::test {
namespace {

/// Points of triangle t: the vertices, edge midpoints, centroid and the points of barycentric
/// coordinates (i, j, k)/4.
std::vector<Vec<3>> samples(const Mesh<3>& mesh, std::size_t t) {
  std::vector<Vec<3>> out;
  const auto& s = mesh.simplices[t];
  const auto& a = mesh.vertices[s[0]];
  const auto& b = mesh.vertices[s[1]];
  const auto& c = mesh.vertices[s[2]];
  const auto at = [&](double u, double v, double w) {
    Vec<3> p;
    for (int i = 0; i < 3; ++i) p[i] = u * a[i] + v * b[i] + w * c[i];
    out.push_back(p);
  };
  for (int i = 0; i <= 4; ++i)
    for (int j = 0; i + j <= 4; ++j) at(i / 4.0, j / 4.0, (4 - i - j) / 4.0);
  at(1 / 3.0, 1 / 3.0, 1 / 3.0);
  return out;
}

/// The mesh passes every check, self-intersections included; its enclosed volume is positive for
/// a bounded interior (exterior surround), negative for a complement (its normals point into the
/// bounded exterior), as for the plain mesh.
void expect_sound(const Mesh<3>& mesh, const std::string& what, bool bounded_interior = true) {
  SCOPED_TRACE(what);
  ASSERT_FALSE(mesh.simplices.empty());
  const MeshReport r = check_mesh<3>(mesh, {.self_intersections = true});
  const std::string problems = r.problems.empty() ? "" : r.problems.front();
  EXPECT_TRUE(r.closed()) << problems;
  EXPECT_TRUE(r.manifold()) << problems;
  EXPECT_EQ(r.misoriented_faces, 0) << problems;
  EXPECT_EQ(r.self_intersections, 0) << problems;
  EXPECT_EQ(r.degenerate, 0) << problems;
  if (bounded_interior) {
    EXPECT_GT(r.volume, 0) << problems;
  } else {
    EXPECT_LT(r.volume, 0) << problems;
  }
}

/// The smallest triangle angle's 1st percentile, in degrees (for the printout).
double min_angle_p1(const Mesh<3>& mesh) {
  std::vector<double> angles;
  for (const auto& s : mesh.simplices) {
    const auto& a = mesh.vertices[s[0]];
    const auto& b = mesh.vertices[s[1]];
    const auto& c = mesh.vertices[s[2]];
    double m = 180;
    for (int k = 0; k < 3; ++k) {
      const auto& p = k == 0 ? a : k == 1 ? b : c;
      const auto& q = k == 0 ? b : k == 1 ? c : a;
      const auto& r = k == 0 ? c : k == 1 ? a : b;
      double d = 0, lq = 0, lr = 0;
      for (int i = 0; i < 3; ++i) {
        d += (q[i] - p[i]) * (r[i] - p[i]);
        lq += (q[i] - p[i]) * (q[i] - p[i]);
        lr += (r[i] - p[i]) * (r[i] - p[i]);
      }
      m = std::min(
          m, std::acos(std::clamp(d / std::sqrt(lq * lr), -1.0, 1.0)) * 180 / std::numbers::pi);
    }
    angles.push_back(m);
  }
  std::sort(angles.begin(), angles.end());
  return angles.empty() ? 0.0 : angles[angles.size() / 100];
}

TEST(AdaptiveMesh, TestBallWithinTheBound) {
  // The adaptive meshing costs seconds per 10⁴ triangles (the certificate of every change): the
  // unit run keeps to 1/σ = 2, the long run adds 4, 8 and 16.
  std::vector<int> resolutions{2};
  if (full_run()) resolutions.insert(resolutions.end(), {4, 8, 16});
  for (const int res : resolutions) {
    for (const int bits : {8, 16}) {
      const std::string what = "1/sigma " + std::to_string(res) + " b " + std::to_string(bits);
      SCOPED_TRACE(what);
      const Cdr<3> cdr = test_ball(res, bits);
      const Mesh<3> plain = to_mesh<3>(cdr);
      AdaptiveStats stats;
      const Mesh<3> mesh = adaptive_mesh(cdr, {.adaptive = true}, &stats);
      expect_sound(mesh, what);
      EXPECT_EQ(check_mesh<3>(mesh).euler, 2);
      // The coarse start (docs/adaptive_mesh.md) is taken on the ball from 1/σ = 4 on, so that
      // these checks of the result cover the mesh it made too.
      if (res >= 4) {
        EXPECT_GT(stats.coarse_factor, 1);
      }
      EXPECT_LT(mesh.simplices.size(), plain.simplices.size());
      const MeshBound bound = mesh_bound(cdr, mesh);
      const double sigma = 1.0 / res;
      EXPECT_DOUBLE_EQ(stats.max_error, std::max(1.5 * stats.plain_bound, sigma / 4));
      EXPECT_LE(bound.hausdorff_bound, stats.max_error);
      // Every sampled point of every triangle: its exact distance to the sphere within the bound.
      double worst = 0, worst_vertex = 0;
      for (std::size_t t = 0; t < mesh.simplices.size(); ++t)
        for (const Vec<3>& p : samples(mesh, t)) {
          const double d =
              std::abs(std::hypot(p[0] - 8, p[1] - 8, p[2] - 8) - 5.0);  // exact up to rounding
          worst = std::max(worst, d);
        }
      for (const Vec<3>& p : mesh.vertices)
        worst_vertex =
            std::max(worst_vertex, std::abs(std::hypot(p[0] - 8, p[1] - 8, p[2] - 8) - 5.0));
      EXPECT_LE(worst, bound.hausdorff_bound * (1 + 1e-12));
      std::printf(
          "[ info ] ball 1/sigma=%d b=%d: plain %zu, adaptive %zu triangles (%.3f); E %.4g "
          "(plain bound %.4g), bound %.4g, worst sampled distance %.4g, worst vertex %.4g, "
          "min-angle p1 %.1f -> %.1f; coarse start k = %d\n",
          res, bits, plain.simplices.size(), mesh.simplices.size(),
          static_cast<double>(mesh.simplices.size()) / static_cast<double>(plain.simplices.size()),
          stats.max_error, stats.plain_bound, bound.hausdorff_bound, worst, worst_vertex,
          min_angle_p1(plain), min_angle_p1(mesh), stats.coarse_factor);
    }
  }
}

TEST(AdaptiveMesh, ExplicitMaxErrorIsKept) {
  const Cdr<3> cdr = test_ball(2, 8);
  const Mesh<3> plain = to_mesh<3>(cdr);
  const double plain_bound = mesh_bound(cdr, plain).hausdorff_bound;
  std::size_t previous = plain.simplices.size() + 1;
  for (const double factor : {1.5, 3.0, 6.0}) {
    const double e = factor * plain_bound;
    const Mesh<3> mesh = to_mesh<3>(cdr, {.adaptive = true, .max_error = e});
    expect_sound(mesh, "E " + std::to_string(e));
    EXPECT_LE(mesh_bound(cdr, mesh).hausdorff_bound, e);
    EXPECT_LT(mesh.simplices.size(), previous) << "a larger E allows fewer triangles";
    previous = mesh.simplices.size();
  }
}

TEST(AdaptiveMesh, TooSmallABoundChangesNothing) {
  // No change can keep a bound below every triangle's own: the gate must refuse them all.
  const Cdr<3> cdr = test_ball(1, 8);
  const Mesh<3> plain = to_mesh<3>(cdr);
  AdaptiveStats stats;
  const Mesh<3> mesh = adapt_mesh(cdr, plain, 1e-9, {}, &stats);
  EXPECT_EQ(stats.collapses + stats.flips + stats.relocations, 0);
  EXPECT_EQ(stats.coarse_factor, 1) << "the coarse start's mesh cannot be certified either";
  EXPECT_TRUE(mesh.vertices == plain.vertices);
  EXPECT_TRUE(mesh.simplices == plain.simplices);
}

TEST(AdaptiveMesh, BadMaxErrorIsRefused) {
  const Cdr<3> cdr = test_ball(1, 8);
  EXPECT_THROW(to_mesh<3>(cdr, {.adaptive = true, .max_error = -1}), Error);
  EXPECT_THROW(to_mesh<3>(cdr, {.adaptive = true, .max_error = std::nan("")}), Error);
}

/// d(p, ∂A) ≤ r is certain when points of both certain memberships lie within r of p: looked for
/// along the normal of the triangle through p, then along 98 directions.
bool within(const oracle::Oracle& shape, const Vec<3>& p, const std::array<double, 3>& normal,
            double r) {
  bool inside = false, outside = false;
  const auto probe = [&](const std::array<double, 3>& d, double t) {
    const std::array<double, 3> q{p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]};
    const int m = shape.membership(q);
    inside |= m < 0;
    outside |= m > 0;
  };
  probe({0, 0, 0}, 0);
  for (int k = 1; k <= 16 && !(inside && outside); ++k) {
    const double t = r * (1 - 1e-9) * k / 16;
    probe(normal, t);
    probe(normal, -t);
  }
  // Then along 98 directions (the 5×5×5 lattice's), at 32 radii each: thin walls are found.
  for (int dx = -2; dx <= 2; ++dx)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dz = -2; dz <= 2; ++dz) {
        if ((dx == 0 && dy == 0 && dz == 0) || std::gcd(std::gcd(dx, dy), dz) != 1) continue;
        const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
        for (int k = 1; k <= 32 && !(inside && outside); ++k)
          probe({dx / l, dy / l, dz / l}, r * (1 - 1e-9) * k / 32);
        if (inside && outside) return true;
      }
  return inside && outside;
}

/// The sampled points of every step-th triangle are within(…, bound) of the exact boundary
/// (fails at the first that is not, naming it).
void expect_samples_within(const Mesh<3>& mesh, const oracle::Oracle& shape, double bound,
                           std::size_t step) {
  for (std::size_t t = 0; t < mesh.simplices.size(); t += step) {
    const Vec<3> n = simplex_normal<3>(mesh, t);
    const double l = std::hypot(n[0], n[1], n[2]);
    const std::array<double, 3> unit{n[0] / l, n[1] / l, n[2] / l};
    for (const Vec<3>& p : samples(mesh, t))
      ASSERT_TRUE(within(shape, p, unit, bound))
          << "triangle " << t << " point (" << p[0] << ", " << p[1] << ", " << p[2]
          << ") farther than the bound " << bound << " from the boundary";
  }
}

TEST(AdaptiveMesh, RandomCsgScenes) {
  auto rng = rng_for(1401);
  SCOPED_TRACE(seed_note());
  const std::size_t count = cases(6, 60);
  std::size_t reduced = 0, meshed = 0, coarse = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const nlohmann::json scene = rasterizable_csg_scene<3>(rng);
    const double sigma = (rng() % 2) ? 0.5 : 0.25;
    const int bits = (rng() % 2) ? 8 : 16;
    const Cdr<3> cdr = cdr_of(scene, sigma, bits);
    const std::string what = "scene " + std::to_string(k) + " sigma " + std::to_string(sigma) +
                             " b " + std::to_string(bits) + ": " + scene.dump();
    SCOPED_TRACE(what);
    const Mesh<3> plain = to_mesh<3>(cdr);
    if (plain.simplices.empty()) continue;
    AdaptiveStats stats;
    const Mesh<3> mesh = adaptive_mesh(cdr, {.adaptive = true}, &stats);
    ++meshed;
    coarse += stats.coarse_factor > 1;
    expect_sound(mesh, what, cdr.surround > 0);
    EXPECT_EQ(check_mesh<3>(mesh).euler, check_mesh<3>(plain).euler) << "topology kept";
    EXPECT_LE(mesh.simplices.size(), plain.simplices.size());
    reduced += mesh.simplices.size() < plain.simplices.size();
    const double bound = mesh_bound(cdr, mesh).hausdorff_bound;
    EXPECT_LE(bound, stats.max_error);
    // Sampled points of up to 200 triangles spread over the mesh.
    const oracle::Oracle shape(scene["shape"], 3);
    expect_samples_within(mesh, shape, bound,
                          std::max<std::size_t>(1, mesh.simplices.size() / 200));
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(meshed, 0u);
  EXPECT_GE(reduced * 4, meshed * 3) << "most meshes get fewer triangles";
  std::printf("[ info ] %zu of %zu scenes began from the coarse start\n", coarse, meshed);
}

// The coarse start's repair (docs/adaptive_mesh.md "The coarse start"): a small machined part —
// a plate with a boss on it (a concave crease around the boss's foot, convex ones at every rim)
// and a hole through both — whose coarse mesh cuts across the creases, so some of its triangles
// are over E′ until their chords are split onto the plain mesh. The start is then coarse (the
// factor and the splits are reported), and the result is checked as every adaptive mesh is:
// sound, the plain mesh's topology, its bound recomputed from scratch on the finished mesh ≤ E,
// and sampled points of its triangles within that bound of the exact shape (the CSG oracle).
TEST(AdaptiveMesh, CoarseStartRepairedAtSharpEdges) {
  const nlohmann::json scene = nlohmann::json::parse(R"({"difference": [
      {"union": [{"box": {"center": [4, 4, 2], "half": [3, 3, 1]}},
                 {"cylinder": {"center": [4, 4, 3.5], "axis": [0, 0, 1], "radius": 2,
                               "half_length": 1.5}}]},
      {"cylinder": {"center": [4, 4, 3], "axis": [0, 0, 1], "radius": 0.8, "half_length": 3}}]})");
  const nlohmann::json shape_scene = {{"dimension", 3}, {"shape", scene}};
  const Cdr<3> cdr = cdr_of(shape_scene, 0.25, 8);
  const Mesh<3> plain = to_mesh<3>(cdr);
  AdaptiveStats stats;
  const Mesh<3> mesh = adaptive_mesh(cdr, {.adaptive = true}, &stats);
  std::printf(
      "[ info ] plain %zu, coarse start k = %d (%lld triangles, %lld splits), adaptive %zu "
      "triangles, min-angle p1 %.1f\n",
      plain.simplices.size(), stats.coarse_factor, static_cast<long long>(stats.coarse_triangles),
      static_cast<long long>(stats.coarse_splits), mesh.simplices.size(), min_angle_p1(mesh));
  EXPECT_GT(stats.coarse_factor, 1);
  EXPECT_GT(stats.coarse_splits, 0) << "the coarse mesh needed the repair";
  expect_sound(mesh, "part");
  EXPECT_EQ(check_mesh<3>(mesh).euler, check_mesh<3>(plain).euler) << "topology kept";
  EXPECT_LT(mesh.simplices.size(), plain.simplices.size());
  const double bound = mesh_bound(cdr, mesh).hausdorff_bound;
  EXPECT_LE(bound, stats.max_error);
  const oracle::Oracle shape(scene, 3);
  expect_samples_within(mesh, shape, bound, 1);
}

TEST(AdaptiveMesh, Examples) {
  std::vector<const char*> names{"csg.json", "ball.json"};
  if (full_run()) names.push_back("bracket.json");  // 64 172 plain triangles: the long run
  for (const char* name : names) {
    const std::string path = std::string(CEDAR_SOURCE_DIR) + "/examples/" + name;
    const Scene<3> scene = std::get<Scene<3>>(load_scene(path));
    const double sigma = 0.5;
    const Quant q = Quant::from_delta(2 * sigma, 8);
    const Cdr<3> cdr = to_cdr<3>(scene.shape, cedar::frame_for<3>(scene, sigma, q), q);
    const Mesh<3> plain = to_mesh<3>(cdr);
    AdaptiveStats stats;
    const Mesh<3> mesh = adaptive_mesh(cdr, {.adaptive = true}, &stats);
    expect_sound(mesh, name);
    EXPECT_EQ(check_mesh<3>(mesh).euler, check_mesh<3>(plain).euler) << name;
    EXPECT_LT(mesh.simplices.size(), plain.simplices.size()) << name;
    EXPECT_LE(mesh_bound(cdr, mesh).hausdorff_bound, stats.max_error) << name;
    std::printf("[ info ] %s sigma %.3g: plain %zu, adaptive %zu triangles, min-angle p1 %.1f\n",
                name, sigma, plain.simplices.size(), mesh.simplices.size(), min_angle_p1(mesh));
  }
}

TEST(AdaptiveMesh, EnclosedVolumeConverges) {
  // Every point of the mesh lies within E of the sphere (the default E, σ/4 to σ/3 here), so the
  // volume error is at most that of the shell of width E, which falls like σ. Asserted: that
  // bound, and a smaller error at every halving of σ. Measured (b = 8): relative errors 7.6e-2,
  // 3.1e-2, 1.3e-2 at 1/σ = 1, 2, 4 — order about 1.3, where the plain mesh's is 2 (E, and so
  // the sag of the larger triangles, is proportional to σ: docs/adaptive_mesh.md, "Measured").
  const double exact = 4.0 / 3.0 * std::numbers::pi * 125.0;
  double previous = 1e300;
  std::vector<int> resolutions{1, 2, 4};
  if (full_run()) resolutions.push_back(8);
  for (const int res : resolutions) {
    const Cdr<3> cdr = test_ball(res, 8);
    AdaptiveStats stats;
    const Mesh<3> mesh = adaptive_mesh(cdr, {.adaptive = true}, &stats);
    const double e = std::abs(mesh_volume<3>(mesh) - exact);
    const double r = 5.0 + stats.max_error;
    const double shell = 4.0 / 3.0 * std::numbers::pi * r * r * r - exact;
    std::printf("[ info ] adaptive ball 1/sigma=%d: relative volume error %.3e (shell %.3e)\n", res,
                e / exact, shell / exact);
    EXPECT_LE(e, shell) << "1/sigma " << res;
    EXPECT_LT(e, previous) << "1/sigma " << res;
    previous = e;
  }
}

TEST(AdaptiveMesh, ThinSceneIsNotTurnedInsideOut) {
  // Scene 30 of RandomCsgScenes under seed 20261214: a thin CSG shape whose 464 plain triangles
  // the collapses took down to 4 of enclosed volume −0.053 (inside out, every normal within 60°
  // of the one it replaced, no self-intersection) before changes had to keep the volume's sign.
  const nlohmann::json scene = nlohmann::json::parse(
      R"({"dimension":3,"domain":{"max":[16,16,16],"min":[0,0,0]},"shape":{"difference":[{"difference":[{"box":{"center":[7.009149601665115,8.184312891928533,7.783275599285441],"half":[2.5756116082163736,1.6910295898701282,1.3496634514863968]}},{"box":{"center":[7.009149601665115,8.184312891928533,7.783275599285441],"half":[2.371317329165408,1.4867353108191628,1.1453691724354313]}}]},{"difference":[{"complement":{"union":[{"ball":{"center":[8.5,8.5,7.0],"radius":1.75}},{"ball":{"center":[8.5,5.75,7.0],"radius":1.0}}]}},{"translate":{"by":[7.141264303222678,8.862053169251721,8.634414342796504],"shape":{"rotate":{"axis":[0.10136706605248962,-1.3785284439030976,-0.4627207143695405],"degrees":135.0,"shape":{"translate":{"by":[-7.141264303222678,-8.862053169251721,-8.634414342796504],"shape":{"union":[{"translate":{"by":[4.722743549184687,7.575820250195784,10.85678664483349],"shape":{"rotate":{"axis":[0.0,1.0,0.0],"degrees":60.0,"shape":{"rounded_box":{"center":[0.0,0.0,0.0],"half":[1.6921747862932048,2.0961976068504415,1.0497436316813429],"radius":0.7264897341634676}}}}}},{"capsule":{"a":[7.999179217195828,8.364208373883507,9.316876678396174],"b":[8.390411697808092,7.031880987130616,9.239453153423955],"radius":0.4362858078107877}}]}}}}}}}]}]}})");
  const Cdr<3> cdr = cdr_of(scene, 0.5, 8);
  AdaptiveStats stats;
  const Mesh<3> mesh = adaptive_mesh(cdr, {.adaptive = true}, &stats);
  expect_sound(mesh, "thin scene");
  EXPECT_LE(mesh_bound(cdr, mesh).hausdorff_bound, stats.max_error);
}

TEST(AdaptiveMesh, SameBytesForAnyThreadCount) {
  auto rng = rng_for(1402);
  const std::vector<Cdr<3>> inputs{test_ball(2, 16),
                                   cdr_of(rasterizable_csg_scene<3>(rng), 0.5, 8)};
  for (const Cdr<3>& cdr : inputs) {
    const Mesh<3> a = to_mesh<3>(cdr, {.exec = {.threads = 1}, .adaptive = true});
    const Mesh<3> b = to_mesh<3>(cdr, {.exec = {.threads = 2}, .adaptive = true});
    ASSERT_EQ(a.vertices.size(), b.vertices.size());
    ASSERT_EQ(a.simplices.size(), b.simplices.size());
    EXPECT_EQ(std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(Vec<3>)),
              0);
    EXPECT_TRUE(a.simplices == b.simplices);
  }
}

TEST(AdaptiveMesh, CancelStops) {
  const Cdr<3> cdr = test_ball(2, 8);
  const Mesh<3> plain = to_mesh<3>(cdr);
  std::atomic<bool> stop{true};
  EXPECT_THROW(adapt_mesh(cdr, plain, cdr.frame.sigma, {.cancel = &stop}), Cancelled);
}

}  // namespace
}  // namespace cedar::test
