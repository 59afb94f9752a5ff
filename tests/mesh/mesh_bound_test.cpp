// Issue 14, SPEC §3.2: the certificate of a mesh (src/mesh/mesh_bound.cpp, docs/mesh_bound.md).
//
// Oracles, none of which uses the code under test:
// * the exact distance to the boundary: the test ball's |‖q − c‖ − r| in long double, and the
//   MPFR Oracle::exact_distance of scenes that have one;
// * a brute-force ε(q) = max(d(q, int K), d(q, ext K)) over every ball of a window around q,
//   in long double, written here from SPEC §3.2 (its window grows until no farther ball could win);
// * the exact point–triangle distance in rational arithmetic (tests/oracles/mesh_oracle.hpp) for
//   the separation test;
// * Oracle::membership for scenes without an exact distance: a sample q is confirmed within ε of
//   ∂A when the nearest points of int K and ext K it finds by brute force have opposite
//   memberships and both lie within ε of q (the segment between them crosses ∂A).
// Sampled points of a triangle: its barycentric lattice of order 4 (15 points: vertices, edge
// points, interior) and two random interior points.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cedar/adaptive_mesh.hpp"
#include "cedar/convert.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_bound.hpp"
#include "cedar/mesh_extract.hpp"
#include "cedar/scene.hpp"
#include "convert/convert_fixtures.hpp"
#include "mesh/mesh_fixtures.hpp"
#include "oracles/mesh_oracle.hpp"
#include "oracles/scene_oracle.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using V3 = Vec<3>;

long double ball_distance(const V3& q) {
  long double s = 0;
  for (int i = 0; i < 3; ++i) s += (static_cast<long double>(q[i]) - 8.0L) * (q[i] - 8.0L);
  return std::fabs(std::sqrt(s) - 5.0L);
}

// ---- the brute-force ε ---------------------------------------------------------------------

struct Nearest {
  long double gap = INFINITY;  // d(q, that side's union of balls)
  V3 point{};                  // a point of the ball nearest q, just inside it
};

/// Brute force over every cell of a cube of cells around q (surround included), growing the cube
/// until the best gap of both sides is below the cube's clearance: SPEC §3.2 from scratch.
std::array<Nearest, 2> brute_nearest(const Cdr<3>& cdr, const V3& q) {
  const long double sigma = cdr.frame.sigma;
  const long double gamma = cdr.quant.gamma;
  const long double reach = gamma * (cdr.quant.m - 0.5L);
  std::array<std::int64_t, 3> k0;
  for (int i = 0; i < 3; ++i)
    k0[static_cast<std::size_t>(i)] =
        static_cast<std::int64_t>(std::floor((q[i] - cdr.frame.origin[i]) / cdr.frame.sigma));
  for (std::int64_t w = static_cast<std::int64_t>(std::ceil(reach / sigma)) + 2;; w *= 2) {
    std::array<Nearest, 2> best;
    for (std::int64_t z = k0[2] - w; z <= k0[2] + w; ++z)
      for (std::int64_t y = k0[1] - w; y <= k0[1] + w; ++y)
        for (std::int64_t x = k0[0] - w; x <= k0[0] + w; ++x) {
          const Index<3> p{{x, y, z}};
          const std::int32_t u = cdr.value(p);
          if (u == 0) continue;
          const long double r = gamma * (std::abs(static_cast<long double>(u)) - 0.5L);
          long double c[3], d2 = 0;
          for (int i = 0; i < 3; ++i) {
            c[i] = cdr.frame.origin[i] + sigma * (static_cast<long double>(p[i]) + 0.5L);
            d2 += (q[i] - c[i]) * (q[i] - c[i]);
          }
          const long double d = std::sqrt(d2);
          const long double gap = std::max(0.0L, d - r);
          Nearest& b = best[u > 0 ? 1 : 0];
          if (gap < b.gap) {
            b.gap = gap;
            const long double t = d > r ? r * (1 - 1e-9L) / d : 1.0L;  // q itself when inside
            for (int i = 0; i < 3; ++i) b.point[i] = static_cast<double>(c[i] + (q[i] - c[i]) * t);
          }
        }
    const long double clear = w * sigma - reach;
    if ((best[0].gap <= clear && best[1].gap <= clear) || w > 256) return best;
  }
}

long double brute_epsilon(const Cdr<3>& cdr, const V3& q) {
  const auto b = brute_nearest(cdr, q);
  return std::max(b[0].gap, b[1].gap);
}

/// The sample points of triangle abc (see the file comment).
std::vector<V3> samples(const V3& a, const V3& b, const V3& c, std::mt19937_64& rng) {
  std::vector<V3> out;
  constexpr int k = 4;
  const auto at = [&](double l0, double l1) {
    V3 p;
    for (int i = 0; i < 3; ++i) p[i] = a[i] * (1 - l0 - l1) + b[i] * l0 + c[i] * l1;
    return p;
  };
  for (int i = 0; i <= k; ++i)
    for (int j = 0; i + j <= k; ++j) out.push_back(at(double(i) / k, double(j) / k));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int r = 0; r < 2; ++r) {
    double l0 = unit(rng), l1 = unit(rng);
    if (l0 + l1 > 1) {
      l0 = 1 - l0;
      l1 = 1 - l1;
    }
    out.push_back(at(l0, l1));
  }
  return out;
}

std::array<V3, 3> corners(const Mesh<3>& mesh, std::size_t t) {
  const auto& s = mesh.simplices[t];
  return {mesh.vertices[s[0]], mesh.vertices[s[1]], mesh.vertices[s[2]]};
}

/// A bound per triangle, as a function (the real BoundField, or a planted broken one).
using TriangleBound = std::function<double(const V3&, const V3&, const V3&)>;

struct Violations {
  std::int64_t samples = 0;
  std::int64_t count = 0;
  std::string first;
};

/// Brute-force ε at the samples of every `stride`-th triangle against that triangle's bound.
Violations epsilon_violations(const Cdr<3>& cdr, const Mesh<3>& mesh, const TriangleBound& bound,
                              std::size_t stride, std::mt19937_64& rng) {
  Violations v;
  for (std::size_t t = 0; t < mesh.simplices.size(); t += stride) {
    const auto [a, b, c] = corners(mesh, t);
    const double e = bound(a, b, c);
    for (const V3& q : samples(a, b, c, rng)) {
      ++v.samples;
      const long double brute = brute_epsilon(cdr, q);
      if (brute > e + 1e-12L * (1 + e)) {
        if (v.count++ == 0) {
          std::ostringstream os;
          os.precision(17);
          os << "triangle " << t << ": ε(" << q[0] << ", " << q[1] << ", " << q[2]
             << ") = " << static_cast<double>(brute) << " > its bound " << e;
          v.first = os.str();
        }
      }
    }
  }
  return v;
}

// ---- the reverse side ε′ (docs/mesh_bound.md "The reverse side ε′") ------------------------
//
// Oracles: the exact rational point–triangle distance and the exact winding number of
// tests/oracles/mesh_oracle.hpp (a ray in a random generic direction: shares nothing with the
// library's axis-parallel perturbed crossings), exact sphere distances and the boundary sampler
// of tests/oracles (points within a rigorous e_q of ∂A).

::oracle::SoupMesh soup_of(const Mesh<3>& mesh) {
  ::oracle::SoupMesh s;
  for (const V3& v : mesh.vertices) s.vertices.push_back({v[0], v[1], v[2]});
  for (const auto& t : mesh.simplices) s.triangles.push_back({t[0], t[1], t[2]});
  return s;
}

::oracle::DPoint dpoint(const V3& p) {
  return {p[0], p[1], p[2]};
}

/// Exactly: d(p, M) ≤ r (r a double, exact as a rational).
bool within(const ::oracle::ExactMesh& m, const V3& p, double r) {
  const ::oracle::Q rq(r);
  return m.distance2_at_most(::oracle::to_q(dpoint(p)), dpoint(p), rq * rq, r);
}

/// The closest point of triangle abc to p in long double (Ericson's regions): for reporting how
/// loose ε′ is only, never for a verdict.
long double approx_triangle_distance(const V3& pd, const V3& ad, const V3& bd, const V3& cd) {
  using L = long double;
  L p[3], a[3], b[3], c[3];
  for (int i = 0; i < 3; ++i) p[i] = pd[i], a[i] = ad[i], b[i] = bd[i], c[i] = cd[i];
  const auto dot = [](const L* x, const L* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
  L ab[3], ac[3], ap[3], q[3];
  for (int i = 0; i < 3; ++i) ab[i] = b[i] - a[i], ac[i] = c[i] - a[i], ap[i] = p[i] - a[i];
  const auto seg = [&](const L* u, const L* v) {
    L uv[3], up[3];
    for (int i = 0; i < 3; ++i) uv[i] = v[i] - u[i], up[i] = p[i] - u[i];
    const L len2 = dot(uv, uv);
    const L t = len2 > 0 ? std::clamp(dot(up, uv) / len2, L(0), L(1)) : L(0);
    L s = 0;
    for (int i = 0; i < 3; ++i) s += (u[i] + t * uv[i] - p[i]) * (u[i] + t * uv[i] - p[i]);
    return std::sqrt(s);
  };
  const L d00 = dot(ab, ab), d01 = dot(ab, ac), d11 = dot(ac, ac);
  const L den = d00 * d11 - d01 * d01;
  if (den > 0) {
    const L d20 = dot(ap, ab), d21 = dot(ap, ac);
    const L v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
    if (v >= 0 && w >= 0 && v + w <= 1) {
      L s = 0;
      for (int i = 0; i < 3; ++i)
        q[i] = a[i] + v * ab[i] + w * ac[i], s += (q[i] - p[i]) * (q[i] - p[i]);
      return std::sqrt(s);
    }
  }
  return std::min({seg(a, b), seg(b, c), seg(c, a)});
}

long double approx_mesh_distance(const Mesh<3>& mesh, const V3& p) {
  long double best = INFINITY;
  for (const auto& t : mesh.simplices)
    best = std::min(best, approx_triangle_distance(p, mesh.vertices[t[0]], mesh.vertices[t[1]],
                                                   mesh.vertices[t[2]]));
  return best;
}

/// Points on the test ball's sphere (centre (8, 8, 8), radius 5) in random directions, rounded to
/// doubles: each within 1e-13 of the sphere (checked).
std::vector<V3> sphere_points(std::mt19937_64& rng, int count) {
  std::normal_distribution<double> normal;
  std::vector<V3> out;
  while (static_cast<int>(out.size()) < count) {
    const double d[3] = {normal(rng), normal(rng), normal(rng)};
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(len > 1e-3)) continue;
    V3 x;
    for (int i = 0; i < 3; ++i) x[i] = 8.0 + 5.0 * d[i] / len;
    out.push_back(x);
  }
  return out;
}

/// Every sphere point x̃ has d(x̃, M) ≤ ε′ + 1e-12 exactly (x̃ is within 1e-13 of a point x of
/// ∂A, and d(x, M) ≤ ε′ is the claim); returns the largest approximate d(x̃, M) (for reports).
double check_sphere(const Mesh<3>& mesh, double reverse, std::mt19937_64& rng, int count) {
  const ::oracle::ExactMesh exact(soup_of(mesh));
  double worst = 0;
  for (const V3& x : sphere_points(rng, count)) {
    EXPECT_LE(ball_distance(x), 1e-13L);
    EXPECT_TRUE(within(exact, x, reverse + 1e-12))
        << "a point of the sphere (" << x[0] << ", " << x[1] << ", " << x[2]
        << ") farther than ε′ = " << reverse << " from the mesh";
    if (::testing::Test::HasFailure()) return worst;
    worst = std::max(worst, static_cast<double>(approx_mesh_distance(mesh, x)));
  }
  return worst;
}

/// About `count` of the boundary sampler's points q of the (instantiated) scene, each within a
/// rigorous e_q of a point x of ∂A: d(x, M) ≤ ε′ is the claim, so d(q, M) ≤ ε′ + e_q (+10⁻¹² for
/// the sum's rounding), decided exactly. Returns how many were checked.
std::int64_t boundary_within(const nlohmann::json& scene, const Cdr<3>& cdr, const Mesh<3>& mesh,
                             double reverse, std::size_t count) {
  const oracle::Oracle shape(scene["shape"], 3);
  const oracle::BoundarySampler boundary =
      sampler_for<3>(shape, cdr.frame, 0.0, cdr.frame.sigma / 2);
  const ::oracle::ExactMesh exact(soup_of(mesh));
  const auto xyz = boundary.point_coordinates();
  const auto err = boundary.point_errors();
  const std::size_t stride = std::max<std::size_t>(1, err.size() / count);
  std::int64_t checked = 0;
  for (std::size_t p = 0; p < err.size(); p += stride) {
    const V3 q{{xyz[3 * p], xyz[3 * p + 1], xyz[3 * p + 2]}};
    EXPECT_TRUE(within(exact, q, reverse + err[p] + 1e-12))
        << "boundary point (" << q[0] << ", " << q[1] << ", " << q[2] << ") farther than ε′ "
        << reverse;
    if (::testing::Test::HasFailure()) return checked;
    ++checked;
  }
  return checked;
}

// ---- the test ball ---------------------------------------------------------------------------

TEST(MeshBound, TestBallEveryPointWithinTheBound) {
  std::vector<int> resolutions{1, 2};
  if (full_run()) resolutions.insert(resolutions.end(), {4, 8, 16, 32});
  auto rng = rng_for(1401);
  SCOPED_TRACE(seed_note());
  for (const int res : resolutions) {
    for (const int bits : {4, 8, 16}) {
      const Cdr<3> cdr = test_ball(res, bits);
      const Mesh<3> mesh = to_mesh<3>(cdr);
      const MeshBound mb = mesh_bound(cdr, mesh);
      const std::string what = "1/sigma " + std::to_string(res) + " b " + std::to_string(bits);
      SCOPED_TRACE(what);
      ASSERT_EQ(mb.triangles, static_cast<std::int64_t>(mesh.simplices.size()));
      ASSERT_TRUE(std::isfinite(mb.hausdorff_bound));
      // Every sampled point of every triangle is within ε of the exact sphere.
      long double worst_sample = 0, worst_vertex = 0;
      for (std::size_t t = 0; t < mesh.simplices.size(); ++t) {
        const auto [a, b, c] = corners(mesh, t);
        for (const V3& q : samples(a, b, c, rng)) {
          const long double d = ball_distance(q);
          worst_sample = std::max(worst_sample, d);
          ASSERT_LE(d, mb.hausdorff_bound + 1e-12) << "triangle " << t;
        }
      }
      for (const V3& v : mesh.vertices) worst_vertex = std::max(worst_vertex, ball_distance(v));
      // Looseness. The certificate cannot know where in the uncertain region ∂K the surface
      // runs: ε is about 0.2σ + γ/2 wherever the mesh is (the gaps between balls of radius
      // ≤ δ = 2σ sampled σ apart), while the mesh's vertex error falls like σ² at b ≥ 8. So the
      // factor over the worst vertex grows as σ shrinks: measured 2.5–3.7 at 1/σ = 1, up to 47 at
      // 1/σ = 16, b = 16 (docs/mesh_bound.md has the table). What is asserted: the bound scales
      // with σ (≤ 0.6σ here, every b), and against the largest vertex ε (what the CDR certifies at
      // the vertices, exact up to rounding) the triangle term costs at most 2×.
      const BoundField field(cdr);
      double vertex_eps = 0;
      for (const V3& v : mesh.vertices) vertex_eps = std::max(vertex_eps, field.point(v));
      const double looseness = mb.hausdorff_bound / static_cast<double>(worst_vertex);
      const double interior = mb.hausdorff_bound / vertex_eps;
      std::printf(
          "[ info ] ball 1/sigma=%d b=%d: %zu triangles, bound %.6g (%.4g sigma), largest "
          "vertex eps %.6g (bound/that %.3f), worst vertex %.6g, worst sample %.6g, "
          "looseness %.3f, separates %d, min angle p1 %.2f\n",
          res, bits, mesh.simplices.size(), mb.hausdorff_bound, mb.hausdorff_bound * res,
          vertex_eps, interior, static_cast<double>(worst_vertex),
          static_cast<double>(worst_sample), looseness, mb.separates ? 1 : 0, mb.min_angle_p1);
      EXPECT_LE(mb.hausdorff_bound, 0.6 / res);
      EXPECT_GE(looseness, 1.0);
      EXPECT_GE(interior, 1.0);
      EXPECT_LE(interior, 2.0);
      // Per triangle: the brute-force ε at its samples never exceeds its own bound.
      const Violations v = epsilon_violations(
          cdr, mesh, [&](const V3& a, const V3& b, const V3& c) { return field.triangle(a, b, c); },
          std::max<std::size_t>(1, mesh.simplices.size() / 4000), rng);
      EXPECT_EQ(v.count, 0) << v.first;
      EXPECT_GT(v.samples, 0);
    }
  }
}

TEST(MeshBound, PointBoundAgainstBruteForce) {
  auto rng = rng_for(1402);
  SCOPED_TRACE(seed_note());
  for (const int bits : {4, 8, 16}) {
    const Cdr<3> cdr = test_ball(2, bits);
    const BoundField field(cdr);
    std::uniform_real_distribution<double> coord(-2.0, 18.0), near(-1.0, 1.0);
    for (int k = 0; k < 1000; ++k) {
      V3 p;
      if (k % 2 == 0) {
        for (int i = 0; i < 3; ++i) p[i] = coord(rng);
      } else {  // near the sphere
        V3 d;
        double s = 0;
        for (int i = 0; i < 3; ++i) {
          d[i] = near(rng);
          s += d[i] * d[i];
        }
        const double r = 5.0 + 0.3 * near(rng);
        for (int i = 0; i < 3; ++i) p[i] = 8.0 + r * d[i] / std::sqrt(s);
      }
      const long double brute = brute_epsilon(cdr, p);
      const double e = field.point(p);
      ASSERT_GE(e, brute - 1e-12L)
          << "b " << bits << " point " << p[0] << " " << p[1] << " " << p[2];
      // Exact up to rounding within kMaxReachCells cells (every point here is).
      ASSERT_LE(e, brute + 1e-9L) << "b " << bits;
      ASSERT_GE(e, ball_distance(p) - 1e-12L) << "the lemma: ε ≥ d(p, ∂A)";
    }
  }
}

// The decisions the adaptive mesher uses (point_within, triangle_within): a true answer is a
// certificate, checked against the brute-force ε at the samples; and they are not much more
// conservative than the bounds (a target a little above point() / triangle() is nearly always
// met: the decision searches the same kind of bound, stopping early).
TEST(MeshBound, DecisionsAgainstBruteForce) {
  auto rng = rng_for(1407);
  SCOPED_TRACE(seed_note());
  std::int64_t yes = 0, no = 0, missed = 0, tried = 0;
  for (const int bits : {4, 8, 16}) {
    const Cdr<3> cdr = test_ball(2, bits);
    const Mesh<3> mesh = to_mesh<3>(cdr);
    const BoundField field(cdr);
    std::normal_distribution<double> jitter(0.0, 0.15);
    std::uniform_real_distribution<double> target(0.02, 0.4);
    for (std::size_t t = 0; t < mesh.simplices.size(); t += 23) {
      auto [a, b, c] = corners(mesh, t);
      if (t % 3 == 1) {  // larger and moved: pieces nearest to different balls
        for (int i = 0; i < 3; ++i) {
          b[i] = a[i] + 3 * (b[i] - a[i]) + jitter(rng);
          c[i] = a[i] + 3 * (c[i] - a[i]) + jitter(rng);
        }
      }
      const double e = target(rng);
      SCOPED_TRACE("b " + std::to_string(bits) + " triangle " + std::to_string(t) + " e " +
                   std::to_string(e));
      // The point decision at the first vertex.
      const long double at_a = brute_epsilon(cdr, a);
      if (field.point_within(a, e)) {
        ASSERT_LE(at_a, e + 1e-12L);
      } else {
        ASSERT_GT(at_a, e - 1e-9L) << "point_within is exact up to rounding near the surface";
      }
      if (field.triangle_within(a, b, c, e)) {
        ++yes;
        for (const V3& q : samples(a, b, c, rng)) ASSERT_LE(brute_epsilon(cdr, q), e + 1e-12L);
      } else {
        ++no;
      }
      // Not loose: a target 1/64 above the triangle's own bound is met.
      const double own = field.triangle(a, b, c);
      ++tried;
      if (!field.triangle_within(a, b, c, own * (1 + 1.0 / 64) + cdr.quant.gamma)) ++missed;
    }
  }
  // triangles_within over a group (one gather for all) decides as the triangles one by one:
  // every ball within e of one of them is in the group's gather, met in the same order.
  {
    const Cdr<3> cdr = test_ball(2, 8);
    const Mesh<3> mesh = to_mesh<3>(cdr);
    const BoundField field(cdr);
    std::int64_t groups = 0, certified = 0;
    for (std::size_t t = 0; t + 6 < mesh.simplices.size(); t += 97) {
      const double e = 0.05 + 0.01 * static_cast<double>(t % 13);
      std::vector<std::array<V3, 3>> group;
      bool each = true;
      for (std::size_t k = 0; k < 6; ++k) {
        group.push_back(corners(mesh, t + k));
        each = each && field.triangle_within(group.back()[0], group.back()[1], group.back()[2], e);
      }
      ASSERT_EQ(field.triangles_within(group, e), each) << "triangles " << t << "..+5, e " << e;
      ++groups;
      certified += each ? 1 : 0;
    }
    EXPECT_GT(certified, 0);
    EXPECT_LT(certified, groups);
  }
  std::printf(
      "[ info ] triangle_within: %lld certified, %lld not; %lld of %lld missed their "
      "own bound + 1/64\n",
      static_cast<long long>(yes), static_cast<long long>(no), static_cast<long long>(missed),
      static_cast<long long>(tried));
  EXPECT_GT(yes, 0);
  EXPECT_GT(no, 0);
  EXPECT_LE(missed * 20, tried);
}

TEST(MeshBound, DisplacedVertexRaisesTheBound) {
  const int res = 2;
  const double sigma = 1.0 / res;
  const Cdr<3> cdr = test_ball(res, 8);
  Mesh<3> mesh = to_mesh<3>(cdr);
  const MeshBound before = mesh_bound(cdr, mesh);
  // The vertex farthest out, pushed 3σ further out along the radius.
  std::size_t pick = 0;
  long double farthest = -1;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    long double s = 0;
    for (int i = 0; i < 3; ++i) s += (mesh.vertices[v][i] - 8.0L) * (mesh.vertices[v][i] - 8.0L);
    if (std::sqrt(s) > farthest) {
      farthest = std::sqrt(s);
      pick = v;
    }
  }
  V3& v = mesh.vertices[pick];
  for (int i = 0; i < 3; ++i)
    v[i] = 8.0 + (v[i] - 8.0) * static_cast<double>((farthest + 3 * sigma) / farthest);
  const MeshBound after = mesh_bound(cdr, mesh);
  std::printf("[ info ] bound before %.6g, after pushing a vertex 3 sigma out %.6g (%.4g sigma)\n",
              before.hausdorff_bound, after.hausdorff_bound, after.hausdorff_bound / sigma);
  EXPECT_GE(after.hausdorff_bound, 3 * sigma);
  EXPECT_GE(after.hausdorff_bound, static_cast<double>(ball_distance(v)));
  EXPECT_LT(before.hausdorff_bound, sigma);
  EXPECT_FALSE(after.separates);
}

TEST(MeshBound, PlantedBrokenBoundsAreCaught) {
  auto rng = rng_for(1403);
  SCOPED_TRACE(seed_note());
  const Cdr<3> cdr = test_ball(2, 8);
  const Mesh<3> mesh = to_mesh<3>(cdr);
  const BoundField field(cdr);
  const Violations good = epsilon_violations(
      cdr, mesh, [&](const V3& a, const V3& b, const V3& c) { return field.triangle(a, b, c); }, 3,
      rng);
  EXPECT_EQ(good.count, 0) << good.first;
  // The classic mistake: the vertices' bounds only, no term for the triangle's interior.
  const Violations vertices_only = epsilon_violations(
      cdr, mesh,
      [&](const V3& a, const V3& b, const V3& c) {
        return std::max(field.point(a), std::max(field.point(b), field.point(c)));
      },
      3, rng);
  std::printf("[ info ] vertices-only bound: %lld of %lld samples above it\n",
              static_cast<long long>(vertices_only.count),
              static_cast<long long>(vertices_only.samples));
  EXPECT_GT(vertices_only.count, 0) << "the oracle must see what a vertex-only bound misses";
  // A bound 10 % short.
  const Violations short_bound = epsilon_violations(
      cdr, mesh,
      [&](const V3& a, const V3& b, const V3& c) { return 0.9 * field.triangle(a, b, c); }, 3, rng);
  EXPECT_GT(short_bound.count, 0);
}

// ---- random CSG scenes and the examples --------------------------------------------------------

/// Every sample of every (stride-th) triangle: the brute-force ε below the triangle's bound and
/// the mesh's; and the distance to ∂A within it, by the exact distance where the scene has one,
/// else confirmed through the oracle's membership at the two nearest ball points.
void check_scene_mesh(const nlohmann::json& scene, const Cdr<3>& cdr, const Mesh<3>& mesh,
                      const MeshBound& mb, std::size_t stride, std::mt19937_64& rng,
                      std::int64_t& unconfirmed, std::int64_t& checked) {
  const oracle::Oracle shape(scene["shape"], 3);
  const bool exact = shape.has_exact_distance();
  const BoundField field(cdr);
  for (std::size_t t = 0; t < mesh.simplices.size(); t += stride) {
    const auto [a, b, c] = corners(mesh, t);
    const double e = field.triangle(a, b, c);
    ASSERT_LE(e, mb.hausdorff_bound) << "triangle " << t;
    for (const V3& q : samples(a, b, c, rng)) {
      const auto near = brute_nearest(cdr, q);
      const long double brute = std::max(near[0].gap, near[1].gap);
      ASSERT_LE(brute, e + 1e-12L * (1 + e)) << "triangle " << t << " ε at a sample";
      ++checked;
      if (exact) {
        const double p[3] = {q[0], q[1], q[2]};
        const oracle::Bracket d = shape.exact_distance(p);
        ASSERT_LE(std::min(std::fabs(d.lo), std::fabs(d.hi)), mb.hausdorff_bound)
            << "triangle " << t << ": a sample farther from ∂A than the bound";
      } else {
        const double y[3] = {near[0].point[0], near[0].point[1], near[0].point[2]};
        const double z[3] = {near[1].point[0], near[1].point[1], near[1].point[2]};
        // Interior ball points are inside, exterior ones outside (undecided: not confirmed).
        const int my = shape.membership(y), mz = shape.membership(z);
        ASSERT_NE(my, 1) << "an interior ball point is outside: the CDR is wrong";
        ASSERT_NE(mz, -1) << "an exterior ball point is inside: the CDR is wrong";
        if (my != -1 || mz != 1) ++unconfirmed;
      }
    }
  }
}

/// A random CSG scene (rasterizable_csg_scene), σ ∈ {1, ½}, b ∈ {4, 8, 16}, its CDR and plain
/// mesh: the draws of both random-scene tests (RandomCsgScenes, ReverseBoundOnRandomCsgScenes).
struct CsgCase {
  nlohmann::json scene;
  double sigma;
  int bits;
  Cdr<3> cdr;
  Mesh<3> mesh;
  std::string trace(std::int64_t k) const {
    return "scene " + std::to_string(k) + " sigma " + std::to_string(sigma) + " b " +
           std::to_string(bits) + ": " + scene.dump();
  }
};

template <class Rng>
CsgCase random_csg_case(Rng& rng) {
  CsgCase c;
  c.scene = rasterizable_csg_scene<3>(rng);
  c.sigma = (rng() % 2) ? 1.0 : 0.5;
  c.bits = std::array<int, 3>{4, 8, 16}[rng() % 3];
  c.cdr = cdr_of(c.scene, c.sigma, c.bits);
  c.mesh = to_mesh<3>(c.cdr);
  return c;
}

TEST(MeshBound, RandomCsgScenes) {
  auto rng = rng_for(1404);
  SCOPED_TRACE(seed_note());
  const auto count = static_cast<std::int64_t>(cases(50, 200));
  std::int64_t unconfirmed = 0, checked = 0, meshes = 0, separating = 0;
  double worst_sigmas = 0;
  // Scenes until `count` of them give a mesh (a shape may miss the lattice entirely).
  for (std::int64_t k = 0; meshes < count && k < 2 * count; ++k) {
    const CsgCase c = random_csg_case(rng);
    const auto& [scene, sigma, bits, cdr, mesh] = c;
    if (mesh.simplices.empty()) continue;
    SCOPED_TRACE(c.trace(k));
    const MeshBound mb = mesh_bound(cdr, mesh);
    ASSERT_TRUE(std::isfinite(mb.hausdorff_bound));
    ++meshes;
    separating += mb.separates ? 1 : 0;
    worst_sigmas = std::max(worst_sigmas, mb.hausdorff_bound / sigma);
    check_scene_mesh(scene, cdr, mesh, mb, std::max<std::size_t>(1, mesh.simplices.size() / 1500),
                     rng, unconfirmed, checked);
    if (::testing::Test::HasFailure()) return;
  }
  std::printf(
      "[ info ] %lld meshes, %lld separate; worst bound %.4g sigma; %lld samples, %lld "
      "not confirmed by membership (undecided points)\n",
      static_cast<long long>(meshes), static_cast<long long>(separating), worst_sigmas,
      static_cast<long long>(checked), static_cast<long long>(unconfirmed));
  EXPECT_EQ(meshes, count);
  EXPECT_LE(unconfirmed * 100, checked) << "membership should decide nearly every sample";
}

// Pass 2 skips the gather of a triangle whose vertices' own balls already bound it by the largest
// vertex ε (docs/mesh_bound.md "Cost"): such a triangle cannot raise the maximum. Recomputed from
// scratch on every triangle of the mesh — BoundField::triangle, its own gather and refinement,
// nothing kept from mesh_bound's passes — no triangle's bound exceeds mesh_bound's value, and the
// largest of them is not far below it (the value is a maximum over triangles, not a floor).
// The test ball at b = 4, 8, 16 and seeded random CSG scenes.
TEST(MeshBound, EveryTriangleFromScratchWithinTheBound) {
  auto rng = rng_for(1405);
  SCOPED_TRACE(seed_note());
  std::vector<std::pair<Cdr<3>, std::string>> images;
  for (const int bits : {4, 8, 16})
    images.emplace_back(test_ball(2, bits), "ball b " + std::to_string(bits));
  for (int k = 0; k < 6; ++k) {
    CsgCase c = random_csg_case(rng);
    images.emplace_back(std::move(c.cdr), c.trace(k));
  }
  for (const auto& [cdr, what] : images) {
    SCOPED_TRACE(what);
    const Mesh<3> mesh = to_mesh<3>(cdr);
    if (mesh.simplices.empty()) continue;
    const MeshBound mb = mesh_bound(cdr, mesh);
    const BoundField field(cdr);
    double largest = 0;
    for (std::size_t t = 0; t < mesh.simplices.size(); ++t) {
      const auto [a, b, c] = corners(mesh, t);
      const double own = field.triangle(a, b, c);
      ASSERT_LE(own, mb.hausdorff_bound) << "triangle " << t;
      largest = std::max(largest, own);
    }
    EXPECT_GE(largest * (1 + 1.0 / 16) + cdr.quant.gamma / 16, mb.hausdorff_bound);
  }
}

TEST(MeshBound, Examples) {
  auto rng = rng_for(1405);
  SCOPED_TRACE(seed_note());
  for (const char* name : {"ball", "csg", "bracket", "tolerance"}) {
    const std::string path = std::string(CEDAR_SOURCE_DIR) + "/examples/" + name + ".json";
    std::ifstream in(path);
    ASSERT_TRUE(in) << path;
    std::stringstream text;
    text << in.rdbuf();
    nlohmann::json scene = nlohmann::json::parse(text.str());
    const Scene<3> s = parse_scene_as<3>(text.str(), path);
    const double sigma = 0.5;
    const Quant q = Quant::from_delta(2 * sigma, 8);
    const Cdr<3> cdr = to_cdr<3>(s.shape, frame_for<3>(s, sigma, q), q);
    const Mesh<3> mesh = to_mesh<3>(cdr);
    const MeshBound mb = mesh_bound(cdr, mesh);
    SCOPED_TRACE(name);
    std::printf(
        "[ info ] %s at sigma 0.5 b 8: %lld triangles, bound %.4g (%.3g sigma), "
        "separates %d, min angle p1 %.2f\n",
        name, static_cast<long long>(mb.triangles), mb.hausdorff_bound, mb.hausdorff_bound / sigma,
        mb.separates ? 1 : 0, mb.min_angle_p1);
    // The tolerance example's scalars are intervals: the oracle takes one member (the CDR is
    // correct for every member, so every member's boundary is within the bound).
    scene["shape"] = oracle::instantiate(scene["shape"], 3, rng);
    std::int64_t unconfirmed = 0, checked = 0;
    check_scene_mesh(scene, cdr, mesh, mb, std::max<std::size_t>(1, mesh.simplices.size() / 3000),
                     rng, unconfirmed, checked);
    EXPECT_LE(unconfirmed * 100, checked);
    // ε′: that member's boundary points within it of the mesh.
    ASSERT_TRUE(mb.hausdorff_bound_reverse.has_value());
    const std::int64_t points = boundary_within(scene, cdr, mesh, *mb.hausdorff_bound_reverse, 300);
    std::printf("[ info ] %s: eps' %.4g (%.3g sigma), %lld boundary points within it\n", name,
                *mb.hausdorff_bound_reverse, *mb.hausdorff_bound_reverse / sigma,
                static_cast<long long>(points));
  }
}

// ---- separation
// ----------------------------------------------------------------------------------

TEST(MeshBound, SeparationIsNeverClaimedWrongly) {
  auto rng = rng_for(1406);
  SCOPED_TRACE(seed_note());
  std::int64_t claimed = 0, refused = 0;
  for (const int bits : {4, 8, 16}) {
    const Cdr<3> cdr = test_ball(2, bits);
    const Mesh<3> mesh = to_mesh<3>(cdr);
    const BoundField field(cdr);
    std::normal_distribution<double> jitter(0.0, 0.05);
    for (std::size_t t = 0; t < mesh.simplices.size(); t += 17) {
      auto [a, b, c] = corners(mesh, t);
      if (t % 2) {  // moved a little, so that some meet balls
        for (V3* p : {&a, &b, &c})
          for (int i = 0; i < 3; ++i) (*p)[i] += jitter(rng);
      }
      if (!field.triangle_separates(a, b, c)) {
        ++refused;
        continue;
      }
      ++claimed;
      // Exactly: every ball of the cells near the triangle keeps its distance.
      const ::oracle::QPoint qa = ::oracle::to_q({a[0], a[1], a[2]}),
                             qb = ::oracle::to_q({b[0], b[1], b[2]}),
                             qc = ::oracle::to_q({c[0], c[1], c[2]});
      // Cells within 4 (> δ + the triangle's size, in cells of 0.5) of vertex a.
      const auto k0 = [&](int i) { return static_cast<std::int64_t>(std::floor(a[i] / 0.5)); };
      for (std::int64_t z = k0(2) - 5; z <= k0(2) + 5; ++z)
        for (std::int64_t y = k0(1) - 5; y <= k0(1) + 5; ++y)
          for (std::int64_t x = k0(0) - 5; x <= k0(0) + 5; ++x) {
            const Index<3> p{{x, y, z}};
            const double cx = 0.5 * (x + 0.5), cy = 0.5 * (y + 0.5), cz = 0.5 * (z + 0.5);
            // A ball meeting the triangle has its centre within δ + the triangle's diameter
            // (1 + 0.5·√3 < 2) of a; 2 leaves a margin far above any rounding here.
            if (std::hypot(cx - a[0], cy - a[1], cz - a[2]) > 2) continue;
            const std::int32_t u = cdr.value(p);
            if (u == 0) continue;
            const ::oracle::Q r =
                ::oracle::Q(cdr.quant.gamma) * (::oracle::Q(std::abs(u)) - ::oracle::Q(1, 2));
            const ::oracle::Q d2 =
                ::oracle::triangle_distance2(::oracle::to_q({cx, cy, cz}), qa, qb, qc);
            ASSERT_GE(d2, r * r) << "triangle " << t << " meets the ball of cell " << x << " " << y
                                 << " " << z << " but was said to separate";
          }
    }
  }
  std::printf("[ info ] separation: %lld claimed (all confirmed exactly), %lld refused\n",
              static_cast<long long>(claimed), static_cast<long long>(refused));
  EXPECT_GT(claimed, 0);
  EXPECT_GT(refused, 0);
}

// ---- quality measure, threads, bad input -------------------------------------------------------

TEST(MeshBound, MinAnglePercentileByNearestRank) {
  Mesh<3> mesh;
  const auto add = [&](double degrees) {
    const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
    const double t = degrees * M_PI / 180.0;
    // An isosceles triangle with apex angle `degrees` (its smallest angle when < 60°).
    mesh.vertices.push_back(V3{{0, 0, 0}});
    mesh.vertices.push_back(V3{{1, 0, 0}});
    mesh.vertices.push_back(V3{{std::cos(t), std::sin(t), 0}});
    mesh.simplices.push_back({base, base + 1, base + 2});
  };
  for (int k = 0; k < 199; ++k) add(60.0);
  add(10.0);
  // 200 triangles: the 1st percentile is the 2nd smallest (nearest rank ⌈0.01·200⌉ = 2).
  EXPECT_NEAR(min_angle_percentile(mesh), 60.0, 1e-9);
  add(20.0);
  add(30.0);  // 202 triangles: rank ⌈2.02⌉ = 3 → 30°
  EXPECT_NEAR(min_angle_percentile(mesh), 30.0, 1e-9);
  EXPECT_NEAR(min_angle_percentile(mesh, 0.0), 10.0, 1e-9);
  EXPECT_EQ(min_angle_percentile(Mesh<3>{}), 0.0);
}

/// The smallest angle of triangle (a, b, c) in degrees by the definition: the minimum over its
/// three corners (a non-finite one counts as 0), the angle written out independently of the
/// library.
double three_corner_smallest_angle(const V3& a, const V3& b, const V3& c) {
  const V3 p[3] = {a, b, c};
  double smallest = 180.0;
  for (int k = 0; k < 3; ++k) {
    const V3 &o = p[k], &x = p[(k + 1) % 3], &y = p[(k + 2) % 3];
    const double u0 = x[0] - o[0], u1 = x[1] - o[1], u2 = x[2] - o[2];
    const double w0 = y[0] - o[0], w1 = y[1] - o[1], w2 = y[2] - o[2];
    const double c0 = u1 * w2 - u2 * w1, c1 = u2 * w0 - u0 * w2, c2 = u0 * w1 - u1 * w0;
    const double angle =
        std::atan2(std::sqrt(c0 * c0 + c1 * c1 + c2 * c2), u0 * w0 + u1 * w1 + u2 * w2) *
        (180.0 / M_PI);
    smallest = std::min(smallest, std::isfinite(angle) ? angle : 0.0);
  }
  return smallest;
}

// min_angle_percentile skips corners that cannot hold a triangle's smallest angle; the reference
// here takes the minimum over all three corners (the definition), with the angle written out
// independently. Random triangles of every shape — equilateral-ish, right isosceles (ties, as
// marching meshes have), needles, caps, near-degenerate and degenerate ones — must give the same
// double at every percentile, on 1 and 3 threads.
TEST(MeshBound, MinAnglePercentileIsTheThreeCornerMinimum) {
  auto rng = rng_for(1411);
  SCOPED_TRACE(seed_note());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto reference = three_corner_smallest_angle;
  Mesh<3> mesh;
  std::vector<double> expected;
  for (int t = 0; t < 60000; ++t) {
    const V3 a{{u(rng), u(rng), u(rng)}};
    V3 b{{u(rng), u(rng), u(rng)}}, c{{u(rng), u(rng), u(rng)}};
    const double s = std::pow(10.0, -12.0 * (u(rng) + 1.0) / 2.0);  // 1 .. 1e-12
    switch (t % 6) {
      case 0:  // arbitrary
        break;
      case 1:  // right isosceles on the lattice directions, scaled and moved (exact ties)
        b = V3{{a[0] + s, a[1], a[2]}};
        c = V3{{a[0], a[1] + s, a[2]}};
        break;
      case 2:  // a needle: c within s of b
        c = V3{{b[0] + s * u(rng), b[1] + s * u(rng), b[2] + s * u(rng)}};
        break;
      case 3:  // a cap: c within s of the segment's midpoint
        c = V3{{(a[0] + b[0]) / 2 + s * u(rng), (a[1] + b[1]) / 2 + s * u(rng),
                (a[2] + b[2]) / 2 + s * u(rng)}};
        break;
      case 4:  // nearly isosceles: two edges within a relative s
        c = V3{{b[0] * (1 + s * u(rng)), b[1], b[2]}};
        c = V3{{2 * a[0] - c[0], 2 * a[1] - c[1], c[2]}};
        break;
      default:  // degenerate: a repeated vertex or three collinear points
        if (t % 12 == 5) {
          c = b;
        } else {
          c = V3{{a[0] + 2 * (b[0] - a[0]), a[1] + 2 * (b[1] - a[1]), a[2] + 2 * (b[2] - a[2])}};
        }
    }
    const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), {a, b, c});
    mesh.simplices.push_back({base, base + 1, base + 2});
    expected.push_back(reference(a, b, c));
  }
  std::vector<double> sorted = expected;
  std::sort(sorted.begin(), sorted.end());
  for (const double percent : {0.0, 0.5, 1.0, 5.0, 16.7, 33.3, 50.0, 66.7, 83.3, 99.0, 100.0}) {
    auto rank =
        static_cast<std::size_t>(std::ceil(percent / 100.0 * static_cast<double>(sorted.size())));
    rank = std::clamp<std::size_t>(rank, 1, sorted.size());
    for (const int threads : {1, 3}) {
      const double got = min_angle_percentile(mesh, percent, Exec{.threads = threads});
      EXPECT_EQ(got, sorted[rank - 1]) << percent << " % on " << threads << " threads";
    }
  }
  // And triangle by triangle: a mesh of one triangle is its own every percentile.
  for (std::size_t t = 0; t < 3000; ++t) {
    Mesh<3> one;
    one.vertices = {mesh.vertices[3 * t], mesh.vertices[3 * t + 1], mesh.vertices[3 * t + 2]};
    one.simplices = {{0, 1, 2}};
    ASSERT_EQ(min_angle_percentile(one, 50.0), expected[t]) << "triangle " << t;
  }
}

// The selection (issue 19): angles kept as float keys, the rank's key found by two histogram
// passes, only that key's triangles resolved in double. The oracle is the definition: every
// triangle's three-corner smallest angle, sorted, the nearest rank taken. The meshes are built so
// that the float keys tie often while the doubles differ (families of triangles whose angles lie
// within a few double ulps, so within one float), with exact duplicates, invalid vertex indices
// (0°), and enough triangles for many pieces; every percentile on 1, 2 and 3 threads.
TEST(MeshBound, MinAnglePercentileSelectsTheNearestRankAcrossFloatTies) {
  auto rng = rng_for(1912);
  SCOPED_TRACE(seed_note());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int round = 0; round < 4; ++round) {
    Mesh<3> mesh;
    std::vector<double> expected;
    const auto add = [&](const V3& a, const V3& b, const V3& c) {
      const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
      mesh.vertices.insert(mesh.vertices.end(), {a, b, c});
      mesh.simplices.push_back({base, base + 1, base + 2});
      expected.push_back(three_corner_smallest_angle(a, b, c));
    };
    // A few families: an apex angle θ (degrees), each member's far vertex moved by a relative
    // 1e-13 .. 1e-9, so the members' angles differ in their last double bits only.
    const int families = 1 + round * 3;
    const int triangles = 40000 + 30000 * round;
    std::vector<double> apex(static_cast<std::size_t>(families));
    for (double& theta : apex) theta = 0.5 + 50.0 * u(rng);
    for (int t = 0; t < triangles; ++t) {
      const int kind = static_cast<int>(u(rng) * 10);
      const double theta = apex[static_cast<std::size_t>(t % families)] * M_PI / 180.0;
      const V3 o{{u(rng), u(rng), u(rng)}};
      if (kind < 6) {  // a family member, slightly moved
        const double e = std::pow(10.0, -13.0 + 4.0 * u(rng)) * (u(rng) - 0.5);
        add(o, V3{{o[0] + 1, o[1], o[2]}},
            V3{{o[0] + std::cos(theta) * (1 + e), o[1] + std::sin(theta), o[2]}});
      } else if (kind < 8) {  // the family's exact member (exact duplicates of the double)
        add(V3{{0, 0, 0}}, V3{{1, 0, 0}}, V3{{std::cos(theta), std::sin(theta), 0}});
      } else if (kind < 9) {  // anything
        add(o, V3{{u(rng), u(rng), u(rng)}}, V3{{u(rng), u(rng), u(rng)}});
      } else {  // a vertex index out of range: 0°
        const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
        mesh.vertices.insert(mesh.vertices.end(), {o, o});
        mesh.simplices.push_back({base, base + 1, 1u << 30});
        expected.push_back(0.0);
      }
    }
    std::sort(expected.begin(), expected.end());
    std::size_t distinct_in_a_float = 0;  // neighbours that share a float but not a double
    for (std::size_t k = 1; k < expected.size(); ++k) {
      distinct_in_a_float += expected[k] != expected[k - 1] &&
                             static_cast<float>(expected[k]) == static_cast<float>(expected[k - 1]);
    }
    ASSERT_GT(distinct_in_a_float, 100u) << "the mesh must exercise ties within one float";
    for (const double percent : {0.0, 0.1, 1.0, 9.0, 10.0, 10.5, 25.0, 50.0, 77.7, 99.9, 100.0}) {
      auto rank = static_cast<std::size_t>(
          std::ceil(percent / 100.0 * static_cast<double>(expected.size())));
      rank = std::clamp<std::size_t>(rank, 1, expected.size());
      for (const int threads : {1, 2, 3}) {
        const double got = min_angle_percentile(mesh, percent, Exec{.threads = threads});
        ASSERT_EQ(got, expected[rank - 1])
            << "round " << round << ", " << percent << " % on " << threads << " threads";
      }
    }
  }
}

TEST(MeshBound, SameResultForAnyThreadCount) {
  const Cdr<3> cdr = test_ball(2, 8);
  const Mesh<3> mesh = to_mesh<3>(cdr);
  const MeshBound one = mesh_bound(cdr, mesh, Exec{.threads = 1});
  const MeshBound two = mesh_bound(cdr, mesh, Exec{.threads = 2});
  const MeshBound many = mesh_bound(cdr, mesh, Exec{.threads = 7});
  for (const MeshBound* m : {&two, &many}) {
    EXPECT_EQ(m->hausdorff_bound, one.hausdorff_bound);
    EXPECT_EQ(m->separates, one.separates);
    EXPECT_EQ(m->min_angle_p1, one.min_angle_p1);
    EXPECT_EQ(m->triangles, one.triangles);
    EXPECT_EQ(m->hausdorff_bound_reverse, one.hausdorff_bound_reverse);
  }
  EXPECT_TRUE(one.hausdorff_bound_reverse.has_value());
}

TEST(MeshBound, BadInputIsRefusedByName) {
  const Cdr<3> cdr = test_ball(1, 4);
  Mesh<3> mesh = to_mesh<3>(cdr);
  Mesh<3> bad = mesh;
  bad.simplices[3][1] = static_cast<std::uint32_t>(bad.vertices.size());
  try {
    (void)mesh_bound(cdr, bad);
    FAIL() << "an index out of range was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 3"), std::string::npos) << e.what();
  }
  bad = mesh;
  bad.vertices[bad.simplices[0][0]][1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)mesh_bound(cdr, bad), Error);
  const BoundField field(cdr);
  EXPECT_THROW((void)field.point(V3{{0, INFINITY, 0}}), Error);
  // An empty mesh: nothing to bound.
  const MeshBound none = mesh_bound(cdr, Mesh<3>{});
  EXPECT_EQ(none.triangles, 0);
  EXPECT_EQ(none.hausdorff_bound, 0.0);
  EXPECT_TRUE(none.separates);
  EXPECT_FALSE(none.hausdorff_bound_reverse.has_value());
}

/// A random cube image for the property tests: side³ cells of σ = 0.5 at `origin`, quantisation
/// (γ, m, 4 bits), a random surround ±m (one draw), then every cell's value from draw(), in index
/// order (axis 0 fastest).
template <class Rng, class Draw>
Cdr<3> random_cube_image(Rng& rng, std::int64_t side, std::int32_t m, double gamma,
                         const Vec<3>& origin, Draw&& draw) {
  Cdr<3> cdr;
  const Index<3> size{{side, side, side}};
  cdr.frame = Frame<3>::make(0.5, origin, size);
  cdr.quant = Quant::make(gamma, m, 4);
  cdr.surround = (rng() % 2 ? 1 : -1) * m;
  cdr.grid = Grid<3>(size, 1, cdr.surround);
  Index<3> q;
  for (q[2] = 0; q[2] < side; ++q[2])
    for (q[1] = 0; q[1] < side; ++q[1])
      for (q[0] = 0; q[0] < side; ++q[0]) cdr.grid.set(q, draw());
  return cdr;
}

TEST(MeshBound, ReversePlainMeshCentresLieOnTheirSide) {
  // The construction's claim (docs/mesh_bound.md): the plain mesh is the zero set of the
  // piecewise-linear interpolant of the centre values, so every centre with u < 0 has one winding
  // number and every centre with u ≥ 0 (zeros are sampled +γ/4) another — 0 on the surround's
  // side, ±1 on the other — checked exactly at the rounded centres of random images (thin walls,
  // point contacts, zeros; either surround) and the test ball.
  auto rng = rng_for(1414);
  SCOPED_TRACE(seed_note());
  std::vector<Cdr<3>> images;
  for (std::size_t k = 0; k < cases(30, 150); ++k) {
    const auto side = static_cast<std::int64_t>(3 + rng() % 5);
    const std::int32_t m = (rng() % 2) ? 2 : 5;
    images.push_back(random_cube_image(rng, side, m, 0.5 / m, Vec<3>{{0.25, -1.0, 3.0}}, [&] {
      return static_cast<std::int32_t>(rng() % static_cast<std::uint64_t>(2 * m + 1)) - m;
    }));
  }
  images.push_back(test_ball(1, 8));
  std::int64_t checked = 0;
  for (std::size_t k = 0; k < images.size(); ++k) {
    const Cdr<3>& cdr = images[k];
    MeshOptions options;
    options.allow_thin_band = true;
    const Mesh<3> mesh = to_mesh<3>(cdr, options);
    if (mesh.simplices.empty()) continue;
    const ::oracle::ExactMesh exact(soup_of(mesh));
    Index<3> q;
    for (q[2] = -1; q[2] <= cdr.frame.size[2]; ++q[2])
      for (q[1] = -1; q[1] <= cdr.frame.size[1]; ++q[1])
        for (q[0] = -1; q[0] <= cdr.frame.size[0]; ++q[0]) {
          V3 p;
          for (int i = 0; i < 3; ++i)
            p[i] = cdr.frame.origin[i] + cdr.frame.sigma * (static_cast<double>(q[i]) + 0.5);
          const auto w = exact.winding_number(::oracle::to_q(dpoint(p)), dpoint(p));
          ASSERT_TRUE(w.has_value()) << "image " << k << ": a centre lies on the mesh";
          const bool surround_side = (cdr.value(q) < 0) == (cdr.surround < 0);
          ASSERT_EQ(std::abs(*w), surround_side ? 0 : 1)
              << "image " << k << " cell (" << q[0] << ", " << q[1] << ", " << q[2] << ") value "
              << cdr.value(q) << " surround " << cdr.surround << " winding number " << *w;
          ++checked;
        }
  }
  std::printf("[ info ] %lld centres of %zu images on their side\n",
              static_cast<long long>(checked), images.size());
}

TEST(MeshBound, ReverseBoundOnTheTestBall) {
  auto rng = rng_for(1415);
  SCOPED_TRACE(seed_note());
  for (const int res : {1, 2, 4}) {
    for (const int bits : {4, 8, 16}) {
      const double sigma = 1.0 / res;
      const Cdr<3> cdr = test_ball(res, bits);
      for (const bool adaptive : {false, true}) {
        if (adaptive && res == 4 && bits != 8) continue;  // time: one adaptive case at 1/σ = 4
        MeshOptions options;
        options.adaptive = adaptive;
        const Mesh<3> mesh = to_mesh<3>(cdr, options);
        const MeshBound mb = mesh_bound(cdr, mesh);
        SCOPED_TRACE("1/sigma " + std::to_string(res) + " b " + std::to_string(bits) +
                     (adaptive ? " adaptive" : " plain"));
        ASSERT_TRUE(mb.hausdorff_bound_reverse.has_value());
        const double reverse = *mb.hausdorff_bound_reverse;
        const double worst = check_sphere(mesh, reverse, rng, res == 4 ? 150 : 300);
        if (::testing::Test::HasFailure()) return;
        std::printf(
            "[ info ] 1/sigma %d b %2d %-8s: eps' %.4g = %.3f sigma, worst sampled d(x, M) %.3g, "
            "eps' / worst %.1f\n",
            res, bits, adaptive ? "adaptive" : "plain", reverse, reverse / sigma, worst,
            reverse / worst);
        EXPECT_LT(reverse, 2 * sigma);
      }
    }
  }
}

TEST(MeshBound, ReverseBoundOnRandomCsgScenes) {
  auto rng = rng_for(1416);
  SCOPED_TRACE(seed_note());
  const auto count = static_cast<std::int64_t>(cases(50, 200));
  std::int64_t meshes = 0, points = 0, nulls = 0;
  double worst_sigmas = 0;
  for (std::int64_t k = 0; meshes < count && k < 2 * count; ++k) {
    const CsgCase c = random_csg_case(rng);
    const auto& [scene, sigma, bits, cdr, mesh] = c;
    if (mesh.simplices.empty()) continue;
    SCOPED_TRACE(c.trace(k));
    const std::optional<double> reverse = hausdorff_bound_reverse(cdr, mesh);
    ++meshes;
    if (!reverse) {
      ++nulls;  // an uncertain cell with no centre of another winding number within 4 cells
      continue;
    }
    worst_sigmas = std::max(worst_sigmas, *reverse / sigma);
    points += boundary_within(scene, cdr, mesh, *reverse, 200);
    if (::testing::Test::HasFailure()) return;
  }
  std::printf(
      "[ info ] %lld meshes (%lld with eps' null), %lld boundary points within eps'; worst eps' "
      "%.3g sigma\n",
      static_cast<long long>(meshes), static_cast<long long>(nulls), static_cast<long long>(points),
      worst_sigmas);
  EXPECT_EQ(meshes, count);
  EXPECT_LE(nulls * 10, meshes) << "eps' should be provable on nearly every scene";
}

TEST(MeshBound, ReverseBoundCoversTheUncertainRegionOfRandomImages) {
  // The theorem is about every point of the uncertain region, not only ∂A of one shape: random
  // images (no shape behind them), random points in no ball (brute force), each within ε′ of the
  // mesh exactly.
  auto rng = rng_for(1417);
  SCOPED_TRACE(seed_note());
  std::int64_t images = 0, bounded = 0, points = 0;
  for (std::size_t k = 0; k < cases(30, 150); ++k) {
    const auto side = static_cast<std::int64_t>(3 + rng() % 6);
    // m = 4, γ = 0.25: rad(m) = 0.875 > (√3/2)σ.
    const Cdr<3> cdr = random_cube_image(rng, side, 4, 0.25, Vec<3>{{-0.75, 0.5, 2.0}}, [&] {
      return rng() % 16 == 0 ? (rng() % 2 ? 4 : -4) : static_cast<std::int32_t>(rng() % 5) - 2;
    });
    MeshOptions options;
    options.allow_thin_band = true;
    const Mesh<3> mesh = to_mesh<3>(cdr, options);
    if (mesh.simplices.empty()) continue;
    ++images;
    const std::optional<double> reverse = hausdorff_bound_reverse(cdr, mesh);
    if (!reverse) continue;
    ++bounded;
    const ::oracle::ExactMesh exact(soup_of(mesh));
    // Candidates: random points of the boxes of cells with |u| ≤ 1, where gaps are likely.
    std::vector<Index<3>> small;
    Index<3> q;
    for (q[2] = 0; q[2] < side; ++q[2])
      for (q[1] = 0; q[1] < side; ++q[1])
        for (q[0] = 0; q[0] < side; ++q[0])
          if (std::abs(cdr.value(q)) <= 1) small.push_back(q);
    if (small.empty()) continue;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int s = 0; s < 2000; ++s) {
      const Index<3>& c = small[rng() % small.size()];
      V3 x;
      for (int i = 0; i < 3; ++i)
        x[i] = cdr.frame.origin[i] + cdr.frame.sigma * (static_cast<double>(c[i]) + unit(rng));
      const auto near = brute_nearest(cdr, x);
      if (near[0].gap < 1e-9L || near[1].gap < 1e-9L) continue;  // in (or at) a ball
      ASSERT_TRUE(within(exact, x, *reverse))
          << "image " << k << ": an uncertain point (" << x[0] << ", " << x[1] << ", " << x[2]
          << ") farther than ε′ = " << *reverse << " from the mesh";
      ++points;
    }
  }
  std::printf("[ info ] %lld images with a mesh, %lld with eps', %lld uncertain points within\n",
              static_cast<long long>(images), static_cast<long long>(bounded),
              static_cast<long long>(points));
  // Null is right where a gap lies near no part of the mesh (a zero cell among positive ones:
  // a shape could have a speck there); the points checked must be many all the same.
  EXPECT_GE(bounded * 2, images);
  EXPECT_GT(points, 1000);
}

TEST(MeshBound, ReverseBoundSeesAMeshMovedInward) {
  // A cap of the plain mesh (within 25° of the +z pole, fading out by 45°) moved 3σ towards the
  // centre: the connectivity is unchanged, so the mesh stays closed, and the pole of the sphere is
  // now about 3σ from it.
  auto rng = rng_for(1418);
  SCOPED_TRACE(seed_note());
  const int res = 2;
  const double sigma = 1.0 / res;
  const Cdr<3> cdr = test_ball(res, 8);
  Mesh<3> mesh = to_mesh<3>(cdr);
  const std::optional<double> before = hausdorff_bound_reverse(cdr, mesh);
  ASSERT_TRUE(before.has_value());
  for (V3& v : mesh.vertices) {
    const double d[3] = {v[0] - 8, v[1] - 8, v[2] - 8};
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double angle = std::acos(std::clamp(d[2] / r, -1.0, 1.0)) * 180 / M_PI;
    const double w = std::clamp((45 - angle) / 20, 0.0, 1.0);
    const double scale = (r - 3 * sigma * w) / r;
    for (int i = 0; i < 3; ++i) v[i] = 8 + d[i] * scale;
  }
  const std::optional<double> after = hausdorff_bound_reverse(cdr, mesh);
  ASSERT_TRUE(after.has_value());
  const ::oracle::ExactMesh exact(soup_of(mesh));
  const V3 pole{{8, 8, 13}};
  const double shown = 2.9 * sigma;
  const ::oracle::Q s2 = ::oracle::Q(shown) * ::oracle::Q(shown);
  ASSERT_TRUE(exact.distance2_at_least(::oracle::to_q(dpoint(pole)), dpoint(pole), s2, shown))
      << "the sabotage did not move the mesh away from the pole";
  EXPECT_GE(*after, shown);
  const double worst = check_sphere(mesh, *after, rng, 300);
  std::printf(
      "[ info ] eps' before %.4g (%.3f sigma), after moving a cap 3 sigma in %.4g (%.3f "
      "sigma); worst sampled d(x, M) %.4g\n",
      *before, *before / sigma, *after, *after / sigma, worst);
  EXPECT_LT(*before, 2 * sigma);
}

TEST(MeshBound, ReverseBoundIsNullWhereUnproven) {
  const Cdr<3> cdr = test_ball(1, 8);
  const Mesh<3> mesh = to_mesh<3>(cdr);
  ASSERT_TRUE(hausdorff_bound_reverse(cdr, mesh).has_value());
  // An open mesh: no winding number.
  Mesh<3> open = mesh;
  open.simplices.pop_back();
  EXPECT_FALSE(hausdorff_bound_reverse(cdr, open).has_value());
  EXPECT_FALSE(mesh_bound(cdr, open).hausdorff_bound_reverse.has_value());
  // No mesh.
  EXPECT_FALSE(hausdorff_bound_reverse(cdr, Mesh<3>{}).has_value());
  // A closed mesh reaching more than 2^40 cells from the origin (rows not safely found).
  Mesh<3> far = mesh;
  far.vertices[far.simplices[0][0]][0] = 1e20;
  EXPECT_FALSE(hausdorff_bound_reverse(cdr, far).has_value());
  // An image of one sign: no uncertain cell, nothing to bound (whatever the mesh).
  Cdr<3> inside = cdr;
  inside.grid = Grid<3>(cdr.frame.size, cdr.grid.value_bytes(), -cdr.quant.m);
  inside.surround = -cdr.quant.m;
  EXPECT_FALSE(hausdorff_bound_reverse(inside, mesh).has_value());
  // A clip distance below the half-diagonal: the surround's balls leave gaps everywhere.
  const Scene<3> s = parse_scene_as<3>(kTestBall, "test ball");
  const Cdr<3> narrow =
      to_cdr<3>(s.shape, frame_covering<3>(*s.domain, 1.0), Quant::from_delta(0.8, 8));
  MeshOptions options;
  options.allow_thin_band = true;
  const Mesh<3> narrow_mesh = to_mesh<3>(narrow, options);
  ASSERT_FALSE(narrow_mesh.simplices.empty());
  EXPECT_FALSE(hausdorff_bound_reverse(narrow, narrow_mesh).has_value());
  // And not computed when not asked for.
  EXPECT_FALSE(mesh_bound(cdr, mesh, {}, false).hausdorff_bound_reverse.has_value());
}

}  // namespace
}  // namespace cedar::test
