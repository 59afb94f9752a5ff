// SPEC §8 [seed Tables 10.1, 10.2]: the accuracy metrics against meshes computed by hand — a
// single triangle, a unit cube, an octahedron inscribed in the sphere — and the colour rules.

#include "accuracy_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cedar/error.hpp"

namespace cedar::experiments {
namespace {

constexpr double kDegrees = 180.0 / std::numbers::pi;

Mesh<3> triangle() {
  Mesh<3> m;
  m.vertices = {Vec<3>{{0, 0, 0}}, Vec<3>{{1, 0, 0}}, Vec<3>{{0, 1, 0}}};
  m.simplices = {{0, 1, 2}};  // normal +z
  return m;
}

/// [0,1]³, two outward triangles per face, each face split along a diagonal.
Mesh<3> unit_cube() {
  Mesh<3> m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(Vec<3>{{double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)}});
  // Faces as outward quads (a, b, c, d) counterclockwise seen from outside.
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.simplices.push_back({q[0], q[1], q[2]});
    m.simplices.push_back({q[0], q[2], q[3]});
  }
  return m;
}

Mesh<3> octahedron(double r, const Vec<3>& c) {
  Mesh<3> m;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double s : {r, -r}) {
      Vec<3> v = c;
      v[axis] += s;
      m.vertices.push_back(v);
    }
  }
  // +x 0, −x 1, +y 2, −y 3, +z 4, −z 5; each face (x, y, z) ordered counterclockwise from outside.
  for (const std::uint32_t x : {0u, 1u}) {
    for (const std::uint32_t y : {2u, 3u}) {
      for (const std::uint32_t z : {4u, 5u}) {
        const bool flip = (x == 1) ^ (y == 3) ^ (z == 5);
        m.simplices.push_back(flip ? Mesh<3>::Simplex{x, z, y} : Mesh<3>::Simplex{x, y, z});
      }
    }
  }
  return m;
}

TEST(AccuracyMetrics, SingleTriangle) {
  // Sphere below the triangle's centroid: the radial direction at the centroid is +z.
  const Sphere s{Vec<3>{{1.0 / 3, 1.0 / 3, -1.0}}, 1.0};
  const MeshMetrics m = measure(triangle(), s);
  const double e0 = std::sqrt(11.0 / 9) - 1, e1 = std::sqrt(14.0 / 9) - 1;  // by hand
  EXPECT_EQ(m.vertices, 3);
  EXPECT_EQ(m.triangles, 1);
  EXPECT_DOUBLE_EQ(m.area, 0.5);
  EXPECT_DOUBLE_EQ(m.vertex.maxn, 0.0);  // no vertex inside
  EXPECT_NEAR(m.vertex.maxp, e1, 1e-15);
  EXPECT_NEAR(m.vertex.avge, (e0 + 2 * e1) / 3, 1e-15);
  EXPECT_NEAR(m.vertex.rmse, std::sqrt((e0 * e0 + 2 * e1 * e1) / 3), 1e-15);
  EXPECT_NEAR(m.normal.mu, 0.0, 1e-12);
  EXPECT_NEAR(m.normal.alpha, 0.0, 1e-12);
  // Seen from above the sphere's centre to the side: 90 degrees.
  const MeshMetrics side = measure(triangle(), Sphere{Vec<3>{{0, 0, 0}}, 0.5});
  EXPECT_NEAR(side.normal.rmsn, 90.0, 1e-12);
  EXPECT_NEAR(side.vertex.maxn, 0.5, 1e-15);
  EXPECT_NEAR(side.vertex.maxp, 0.5, 1e-15);
  EXPECT_NEAR(side.vertex.avge, 0.5 / 3, 1e-15);
}

TEST(AccuracyMetrics, UnitCube) {
  const Sphere s{Vec<3>{{0.5, 0.5, 0.5}}, 0.5};
  const MeshMetrics m = measure(unit_cube(), s);
  const double e = std::sqrt(3.0) / 2 - 0.5;
  // Every triangle's centroid lies √2/6 from its face's centre, ½ above the cube's centre.
  const double angle = std::atan((std::sqrt(2.0) / 6) / 0.5) * kDegrees;
  EXPECT_EQ(m.vertices, 8);
  EXPECT_EQ(m.triangles, 12);
  EXPECT_NEAR(m.area, 6.0, 1e-14);
  EXPECT_DOUBLE_EQ(m.vertex.maxn, 0.0);
  EXPECT_NEAR(m.vertex.maxp, e, 1e-15);
  EXPECT_NEAR(m.vertex.avge, e, 1e-15);
  EXPECT_NEAR(m.vertex.rmse, e, 1e-15);
  EXPECT_NEAR(m.normal.mu, angle, 1e-12);
  EXPECT_NEAR(m.normal.alpha, angle, 1e-12);
  EXPECT_NEAR(m.normal.rmsn, angle, 1e-12);
  // A larger sphere puts every vertex inside it.
  const MeshMetrics big = measure(unit_cube(), Sphere{s.centre, 1.0});
  EXPECT_NEAR(big.vertex.maxn, 1.0 - std::sqrt(3.0) / 2, 1e-15);
  EXPECT_DOUBLE_EQ(big.vertex.maxp, 0.0);
  EXPECT_NEAR(big.vertex.avge, std::sqrt(3.0) / 2 - 1.0, 1e-15);
}

TEST(AccuracyMetrics, InscribedOctahedronHasNoError) {
  const Vec<3> c{{8, 8, 8}};
  const MeshMetrics m = measure(octahedron(5.0, c), Sphere{c, 5.0});
  EXPECT_EQ(m.vertices, 6);
  EXPECT_EQ(m.triangles, 8);
  EXPECT_NEAR(m.area, 4 * std::sqrt(3.0) * 25, 1e-12);
  EXPECT_NEAR(m.vertex.maxn, 0.0, 1e-14);
  EXPECT_NEAR(m.vertex.maxp, 0.0, 1e-14);
  EXPECT_NEAR(m.vertex.rmse, 0.0, 1e-14);
  EXPECT_NEAR(m.normal.alpha, 0.0, 1e-6);  // face normal ∥ centroid direction
  // Flipping one face makes its normal point inward: 180 degrees, and rmsn = √(180²/8).
  Mesh<3> flipped = octahedron(5.0, c);
  std::swap(flipped.simplices[0][1], flipped.simplices[0][2]);
  const MeshMetrics f = measure(flipped, Sphere{c, 5.0});
  EXPECT_NEAR(f.normal.alpha, 180.0, 1e-6);
  EXPECT_NEAR(f.normal.rmsn, std::sqrt(180.0 * 180.0 / 8), 1e-6);
}

TEST(AccuracyMetrics, UnusedVerticesDoNotCount) {
  Mesh<3> m = triangle();
  m.vertices.push_back(Vec<3>{{100, 100, 100}});  // far away, in no triangle
  const MeshMetrics r = measure(m, Sphere{Vec<3>{{1.0 / 3, 1.0 / 3, -1.0}}, 1.0});
  EXPECT_EQ(r.vertices, 3);
  EXPECT_LT(r.vertex.maxp, 1.0);
}

TEST(AccuracyMetrics, RejectsBadMeshes) {
  EXPECT_THROW(measure(Mesh<3>{}, Sphere{}), Error);
  Mesh<3> m = triangle();
  m.simplices.push_back({0, 1, 7});
  try {
    measure(m, Sphere{});
    FAIL() << "no error for a vertex index out of range";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("vertex index 7"), std::string::npos) << e.what();
  }
}

TEST(AccuracyMetrics, ColourRules) {
  const VertexErrors v{0.2, 0.4, 0, 0};
  EXPECT_EQ(vertex_error_colour(0.0, v), (Rgb{153, 153, 153}));  // gray
  EXPECT_EQ(vertex_error_colour(0.4, v), (Rgb{255, 0, 255}));    // magenta at maxp
  EXPECT_EQ(vertex_error_colour(-0.2, v), (Rgb{0, 204, 0}));     // green at maxn
  const Rgb half = vertex_error_colour(0.2, v);
  EXPECT_GT(half[0], 153);
  EXPECT_LT(half[0], 255);
  EXPECT_EQ(vertex_error_colour(9.0, v), (Rgb{255, 0, 255}));  // saturates
  const NormalErrors n{1.0, 5.0, 0};
  EXPECT_EQ(normal_error_colour(1.0, n), (Rgb{0, 255, 255}));  // cyan at µ
  EXPECT_EQ(normal_error_colour(5.0, n), (Rgb{255, 0, 0}));    // red at α
  EXPECT_EQ(normal_colour(Vec<3>{{1, 0, -1}}), (Rgb{255, 128, 0}));
  // coloured(): one colour per vertex; the normal rules carry the angle per triangle.
  const Mesh<3> c =
      coloured(unit_cube(), Sphere{Vec<3>{{0.5, 0.5, 0.5}}, 0.5}, ColourRule::normal_error);
  EXPECT_EQ(c.vertex_colours.size(), 8u);
  EXPECT_EQ(c.simplex_scalars.size(), 12u);
}

}  // namespace
}  // namespace cedar::experiments
