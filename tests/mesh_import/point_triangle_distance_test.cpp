// docs/mesh_import.md "Plane bound": point_triangle_distance.hpp's plane_bound_squared against
// the exact squared distance (tests/oracles/mesh_oracle.hpp, GMP rationals), on seeded random
// triangles of the shapes whose plain-double directions are least accurate — slivers, needles,
// near-collinear and exactly collinear ones, tiny triangles far from the origin — and points
// chosen where a margin too small would show: on the triangle, on its vertices, next to its edge
// planes and its plane. Every corner of each box must be at least the bound away (a certified
// lower bound of d(B, T)²); and the bound must be tight (within 1e-9 of the coordinate scale)
// for points of well-shaped triangles whose nearest point lies inside the face, so that a bound
// of 0 cannot pass. The same for plain_lower_bound (the plane bound and the three vertex bounds),
// which must be tight for well-shaped triangles wherever the nearest point lies.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "cedar/interval.hpp"
#include "cedar/mesh.hpp"
#include "mesh_import/bvh.hpp"
#include "mesh_import/point_triangle_distance.hpp"
#include "oracles/mesh_oracle.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using oracle::Q;
using oracle::QPoint;

QPoint q_of(const Vec<3>& p) {
  return QPoint{Q(p[0]), Q(p[1]), Q(p[2])};
}

[[gnu::noinline]] double plain_of(const Vec<3>& lo, const Vec<3>& hi,
                                  const mesh_import::Triangle& t) {
  const RoundingScope scope(RoundingScope::Mode::upward);
  return mesh_import::plain_lower_bound(lo, hi, t, std::numeric_limits<double>::infinity());
}

[[gnu::noinline]] double bound_of(const Vec<3>& lo, const Vec<3>& hi,
                                  const mesh_import::Triangle& t) {
  const RoundingScope scope(RoundingScope::Mode::upward);
  return mesh_import::plane_bound_squared(lo, hi, t);
}

// The exact squared distance from p to T's plane (T not collinear).
Q plane_distance2(const QPoint& p, const QPoint& a, const QPoint& b, const QPoint& c) {
  const QPoint n = oracle::cross(oracle::sub(b, a), oracle::sub(c, a));
  const Q h = oracle::dot(n, oracle::sub(p, a));
  return h * h / oracle::dot(n, n);
}

TEST(PlaneBound, PlaneAndPlainBoundsAreBelowTheExactDistanceAndTight) {
  auto rng = rng_for(1413);
  SCOPED_TRACE(seed_note());
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  const double offsets[] = {0.0, 8.0, 1e3, 1e6};
  const double scales[] = {1e-6, 1e-3, 0.05, 1.0, 10.0};
  const double thin[] = {1e-2, 1e-5, 1e-9, 1e-13, 0.0};
  int tight_checks = 0, plain_tight_checks = 0, with_planes = 0, bounds_positive = 0;
  const std::size_t n = cases(600, 6000);
  for (std::size_t c = 0; c < n; ++c) {
    const int family = static_cast<int>(c % 4);  // well shaped, sliver, needle, near collinear
    const double offset = offsets[rng() % 4], scale = scales[rng() % 5];
    Vec<3> o{offset + u(rng), offset + u(rng), offset + u(rng)};
    std::array<Vec<3>, 3> v;
    for (auto& p : v)
      for (int i = 0; i < 3; ++i) p[i] = o[i] + scale * u(rng);
    if (family == 1 || family == 3) {
      // The third vertex at `thin` (relative) from the line of the first two: a sliver, or
      // (thin 0, up to rounding) a near-collinear triangle.
      const double s = unit(rng), e = family == 1 ? thin[rng() % 4] : thin[3 + rng() % 2];
      for (int i = 0; i < 3; ++i) v[2][i] = v[0][i] + s * (v[1][i] - v[0][i]) + e * scale * u(rng);
    } else if (family == 2) {
      for (int i = 0; i < 3; ++i) v[1][i] = v[0][i] + thin[rng() % 4] * scale * u(rng);
    }
    Mesh<3> mesh;
    mesh.vertices = {v[0], v[1], v[2]};
    mesh.simplices = {{0, 1, 2}};
    const mesh_import::Bvh bvh(mesh);
    const mesh_import::Triangle& t = bvh.triangles()[0];
    with_planes += t.planes ? 1 : 0;
    const QPoint a = q_of(v[0]), b = q_of(v[1]), cc = q_of(v[2]);
    const std::string what = "case " + std::to_string(c) + " family " + std::to_string(family) +
                             " offset " + std::to_string(offset) + " scale " +
                             std::to_string(scale);
    for (int j = 0; j < 24; ++j) {
      // A point on the triangle, a vertex, a point near its plane or an edge plane, or anywhere
      // within a few sizes of it.
      Vec<3> x;
      const double r1 = unit(rng), r2 = unit(rng);
      const double wa = 1 - std::sqrt(r1), wb = std::sqrt(r1) * (1 - r2), wc = std::sqrt(r1) * r2;
      for (int i = 0; i < 3; ++i) x[i] = wa * v[0][i] + wb * v[1][i] + wc * v[2][i];
      const int kind = j % 4;
      if (kind == 1) {
        x = v[static_cast<std::size_t>(rng() % 3)];
      } else if (kind == 2) {
        for (int i = 0; i < 3; ++i) x[i] += thin[rng() % 5] * scale * u(rng);
      } else if (kind == 3) {
        for (int i = 0; i < 3; ++i) x[i] += 3.0 * scale * u(rng);
      }
      // The box: a point, or the point and the next doubles up (a centre's enclosure).
      Vec<3> lo = x, hi = x;
      if (rng() % 2)
        for (int i = 0; i < 3; ++i) hi[i] = std::nextafter(x[i], 1e300);
      const double bound = bound_of(lo, hi, t);
      ASSERT_GE(bound, 0.0) << what;
      if (bound > 0.0) ++bounds_positive;
      Q least = -1;
      for (int corner = 0; corner < 8; ++corner) {
        const Vec<3> p{(corner & 1) ? hi[0] : lo[0], (corner & 2) ? hi[1] : lo[1],
                       (corner & 4) ? hi[2] : lo[2]};
        const Q d2 = oracle::triangle_distance2(q_of(p), a, b, cc);
        if (least < 0 || d2 < least) least = d2;
      }
      ASSERT_LE(Q(bound), least) << what << " point " << j << " (kind " << kind << ")";
      // The plain bound (planes and vertices): certified too, and tight wherever the nearest
      // point lies for well-shaped triangles.
      if (t.planes) {
        const double plain = plain_of(lo, hi, t);
        ASSERT_TRUE(plain <= 0.0 || Q(plain) * Q(plain) <= least)
            << what << " point " << j << " (kind " << kind << "): plain bound " << plain;
        if (family == 0) {
          const double d = std::sqrt(oracle::triangle_distance2(q_of(lo), a, b, cc).get_d());
          EXPECT_GE(plain, d - 1e-9 * (offset + 2.0 + scale)) << what << " point " << j;
          ++plain_tight_checks;
        }
      }
      // Tightness for well-shaped triangles when the nearest point lies inside the face.
      if (family == 0 && t.planes) {
        const QPoint p = q_of(lo);
        const Q d2 = oracle::triangle_distance2(p, a, b, cc);
        if (d2 == plane_distance2(p, a, b, cc)) {
          const double d = std::sqrt(d2.get_d());
          const double slack = 1e-9 * (offset + 2.0 + scale);
          EXPECT_GE(std::sqrt(bound), d - slack) << what << " point " << j;
          ++tight_checks;
        }
      }
    }
  }
  // The bound is not vacuous: most triangles have one, and many points get a positive bound.
  EXPECT_GT(with_planes, static_cast<int>(n / 2));
  EXPECT_GT(tight_checks, static_cast<int>(n));
  EXPECT_GT(plain_tight_checks, static_cast<int>(4 * n));
  EXPECT_GT(bounds_positive, static_cast<int>(4 * n));
}

TEST(PlaneBound, ExactlyCollinearAndDegenerateTrianglesHaveNone) {
  Mesh<3> mesh;
  mesh.vertices = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {1e-170, 0, 0}, {0, 1e-170, 0}};
  mesh.simplices = {{0, 1, 2}, {0, 3, 4}};
  const mesh_import::Bvh bvh(mesh);
  for (const auto& t : bvh.triangles()) {
    EXPECT_FALSE(t.planes);
    EXPECT_EQ(bound_of(Vec<3>{5, 5, 5}, Vec<3>{5, 5, 5}, t), 0.0);
  }
}

}  // namespace
}  // namespace cedar::test
