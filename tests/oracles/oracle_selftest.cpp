// Self-test of the independent scene oracle (tests/oracles/): hand-computed distances,
// membership of CSG trees, the boundary sampler, and the random scene generators.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "oracles/random_scene.hpp"
#include "oracles/scene_oracle.hpp"
#include "support/image_checks.hpp"
#include "support/test_support.hpp"

namespace {

using cedar::oracle::BoundarySampler;
using cedar::oracle::Bracket;
using cedar::oracle::Oracle;
using json = nlohmann::json;
using P = std::vector<double>;

Oracle make(const char* text, int dim) {
  return Oracle(json::parse(text), dim);
}

bool adjacent(const Bracket& b) {
  return b.lo == b.hi || b.hi == std::nextafter(b.lo, std::numeric_limits<double>::infinity());
}

// The bracket is tight and contains `expected`, a value computed to ~1e-18 (long double) or
// exactly (a double); `slack` allows for the long double reference's own error.
void expect_distance(const Oracle& o, const P& p, long double expected, long double slack = 0) {
  const Bracket b = o.exact_distance(p);
  std::string where = "at (";
  for (double x : p) where += std::to_string(x) + " ";
  where += ")";
  EXPECT_TRUE(adjacent(b)) << where << " [" << b.lo << ", " << b.hi << "]";
  EXPECT_LE(static_cast<long double>(b.lo), expected + slack) << where;
  EXPECT_GE(static_cast<long double>(b.hi), expected - slack) << where;
}

constexpr long double kLd = 1e-18L;

std::string describe(const P& p, const Bracket& b) {
  char buf[200];
  std::string s = "at (";
  for (double x : p) {
    std::snprintf(buf, sizeof buf, "%.17g ", x);
    s += buf;
  }
  std::snprintf(buf, sizeof buf, ") bracket [%.17g, %.17g] in ", b.lo, b.hi);
  return s + buf;
}

TEST(oracleExact, Ball) {
  const Oracle o = make(R"({"ball": {"center": [1, 2, 3], "radius": 2}})", 3);
  EXPECT_TRUE(o.has_exact_distance());
  expect_distance(o, {1, 2, 3}, -2);
  expect_distance(o, {4, 2, 3}, 1);
  expect_distance(o, {1, 2, 3.5}, -1.5);
  expect_distance(o, {4, 6, 3}, 3);
  expect_distance(o, {1, 4, 3}, 0);
  expect_distance(o, {2, 3, 4}, std::sqrt(3.0L) - 2, kLd);
  const Bracket b = o.exact_distance(P{1, 4, 3});
  EXPECT_EQ(b.lo, 0.0);
  EXPECT_EQ(b.hi, 0.0);
  // 2-D, 1-D, 4-D.
  expect_distance(make(R"({"ball": {"center": [0, 0], "radius": 1}})", 2), {3, 4}, 4);
  expect_distance(make(R"({"ball": {"center": [5], "radius": 1}})", 1), {2}, 2);
  expect_distance(make(R"({"ball": {"center": [0, 0, 0, 0], "radius": 1}})", 4), {1, 1, 1, 1}, 1);
  // A point very close to the sphere: the difference-of-squares form stays accurate.
  const Oracle u = make(R"({"ball": {"center": [0, 0, 0], "radius": 1}})", 3);
  const Bracket near = u.exact_distance(P{1, 1e-10, 0});
  EXPECT_TRUE(adjacent(near));
  EXPECT_NEAR(near.lo, 0.5e-20, 1e-35);
}

TEST(oracleExact, Box) {
  const Oracle o = make(R"({"box": {"center": [0, 0, 0], "half": [1, 2, 3]}})", 3);
  expect_distance(o, {0, 0, 0}, -1);
  expect_distance(o, {0.5, 0, 0}, -0.5);
  expect_distance(o, {0, 1.9, 0}, -(2.0 - 1.9));  // 2 − 1.9 is exact in double
  expect_distance(o, {3, 0, 0}, 2);
  expect_distance(o, {3, 4, 0}, 2 * std::sqrt(2.0L), kLd);
  expect_distance(o, {3, 4, 6}, std::sqrt(17.0L), kLd);
  expect_distance(o, {1, 0, 0}, 0);                           // face
  expect_distance(o, {1, 2, 0}, 0);                           // edge
  expect_distance(o, {1, 2, 3}, 0);                           // corner
  expect_distance(o, {-1.5, 0.5, 0.5}, 0.5);                  // beside a face
  expect_distance(o, {-1.5, -2.5, 0}, std::sqrt(0.5L), kLd);  // beside an edge
  expect_distance(make(R"({"box": {"center": [2, 2], "half": [1, 1]}})", 2), {2, 2}, -1);
  expect_distance(make(R"({"box": {"center": [2], "half": [1]}})", 1), {5}, 2);
  // A flat box (half 0 on one axis) has no interior.
  const Oracle flat = make(R"({"box": {"center": [0, 0], "half": [1, 0]}})", 2);
  expect_distance(flat, {0, 0}, 0);
  expect_distance(flat, {0, 0.5}, 0.5);
}

TEST(oracleExact, RoundedBox) {
  const Oracle o =
      make(R"({"rounded_box": {"center": [0, 0, 0], "half": [1, 1, 1], "radius": 0.5}})", 3);
  expect_distance(o, {2, 0, 0}, 0.5);
  expect_distance(o, {2, 2, 0}, std::sqrt(2.0L) - 0.5L, kLd);
  expect_distance(o, {2, 2, 2}, std::sqrt(3.0L) - 0.5L, kLd);
  expect_distance(o, {0, 0, 0}, -1.5);
  expect_distance(o, {1.5, 0, 0}, 0);
  expect_distance(o, {0.5, 0.25, 0}, -1);
}

TEST(oracleExact, Capsule) {
  const Oracle o = make(R"({"capsule": {"a": [0, 0, 0], "b": [0, 0, 2], "radius": 0.5}})", 3);
  expect_distance(o, {1, 0, 1}, 0.5);
  expect_distance(o, {0, 0, 3}, 0.5);
  expect_distance(o, {0, 0, -1}, 0.5);
  expect_distance(o, {0, 0, 1}, -0.5);  // on the axis
  expect_distance(o, {0, 0, 0}, -0.5);  // an end point
  expect_distance(o, {1, 0, 3}, std::sqrt(2.0L) - 0.5L, kLd);
  expect_distance(o, {3, 4, -1}, std::sqrt(26.0L) - 0.5L, kLd);
  const Oracle o2 = make(R"({"capsule": {"a": [0, 0], "b": [4, 0], "radius": 1}})", 2);
  expect_distance(o2, {2, 3}, 2);
  expect_distance(o2, {-3, 4}, 4);
  expect_distance(o2, {6, 0}, 1);
  const Oracle o1 = make(R"({"capsule": {"a": [2], "b": [5], "radius": 1}})", 1);
  expect_distance(o1, {3.5}, -1);  // on the segment
  expect_distance(o1, {7}, 1);
  // a == b: a ball.
  const Oracle deg = make(R"({"capsule": {"a": [1, 1, 1], "b": [1, 1, 1], "radius": 1}})", 3);
  expect_distance(deg, {1, 1, 4}, 2);
  // An oblique segment.
  const Oracle ob = make(R"({"capsule": {"a": [0, 0, 0], "b": [3, 4, 0], "radius": 1}})", 3);
  expect_distance(ob, {4, -3, 0}, 4);   // perpendicular at a: 5 − 1
  expect_distance(ob, {6, 8, 0}, 4);    // beyond b along the axis
  expect_distance(ob, {1.5, 2, 2}, 1);  // above the middle
}

TEST(oracleExact, Cylinder) {
  for (const char* axis : {"[0, 0, 1]", "[0, 0, 5]", "[0, 0, -0.25]"}) {
    const std::string text = std::string(R"({"cylinder": {"center": [0, 0, 0], "axis": )") + axis +
                             R"(, "radius": 1, "half_length": 2}})";
    const Oracle o(json::parse(text), 3);
    SCOPED_TRACE(text);
    expect_distance(o, {0, 0, 0}, -1);      // on the axis
    expect_distance(o, {0, 0, 1.5}, -0.5);  // near a cap, on the axis
    expect_distance(o, {0.5, 0, 0}, -0.5);
    expect_distance(o, {2, 0, 0}, 1);
    expect_distance(o, {0, 0, 3}, 1);
    expect_distance(o, {2, 0, 3}, std::sqrt(2.0L), kLd);  // beyond the rim
    expect_distance(o, {1, 0, 2}, 0);                     // on the rim
    expect_distance(o, {0.6, 0.8, -3}, 1, 1e-16L);        // over a cap, inside the radius
  }
  const Oracle y = make(
      R"({"cylinder": {"center": [1, 1, 1], "axis": [0, 3, 0], "radius": 1, "half_length": 2}})",
      3);
  expect_distance(y, {1, 4, 1}, 1);
  expect_distance(y, {1, 1, 3}, 1);
  // Oblique axis (1, 1, 0)/√2: the point c + 3·u is 1 beyond the cap.
  const Oracle d = make(
      R"({"cylinder": {"center": [1, 1, 1], "axis": [1, 1, 0], "radius": 1, "half_length": 2}})",
      3);
  const long double s = 3 / std::sqrt(2.0L);
  EXPECT_NEAR(d.exact_distance(P{static_cast<double>(1 + s), static_cast<double>(1 + s), 1}).lo, 1,
              1e-15);
  expect_distance(d, {2, 0, 1}, std::sqrt(2.0L) - 1, 1e-16L);  // radial √2
}

TEST(oracleExact, Torus) {
  const Oracle o =
      make(R"({"torus": {"center": [0, 0, 0], "axis": [0, 0, 1], "major": 2, "minor": 0.5}})", 3);
  expect_distance(o, {2, 0, 0}, -0.5);
  expect_distance(o, {0, 0, 0}, 1.5);  // the centre, on the axis
  expect_distance(o, {0, 0, 1}, std::sqrt(5.0L) - 0.5L, kLd);
  expect_distance(o, {3, 0, 0}, 0.5);
  expect_distance(o, {2, 0, 1}, 0.5);
  expect_distance(o, {0, -2.5, 0}, 0);
  expect_distance(o, {0, 1.5, 0}, 0);
  const Oracle y =
      make(R"({"torus": {"center": [0, 0, 0], "axis": [0, 4, 0], "major": 2, "minor": 0.5}})", 3);
  expect_distance(y, {2, 0, 0}, -0.5);
  expect_distance(y, {0, 0, 2}, -0.5);
  expect_distance(y, {0, 2, 0}, std::sqrt(8.0L) - 0.5L, kLd);
  EXPECT_TRUE(y.has_exact_distance());
}

TEST(oracleExact, HalfSpace) {
  const Oracle o = make(R"({"half_space": {"normal": [0, 0, 2], "offset": 2}})", 3);
  expect_distance(o, {5, 5, 3}, 2);
  expect_distance(o, {0, 0, 0}, -1);
  const Oracle d = make(R"({"half_space": {"normal": [1, 1, 0], "offset": 0}})", 3);
  expect_distance(d, {1, 1, 0}, std::sqrt(2.0L), kLd);
  const Oracle o2 = make(R"({"half_space": {"normal": [3, 4], "offset": 5}})", 2);
  expect_distance(o2, {3, 4}, 4);
  expect_distance(o2, {0, 0}, -1);
  const Oracle o1 = make(R"({"half_space": {"normal": [-2], "offset": 4}})", 1);
  expect_distance(o1, {0}, -2);
  expect_distance(o1, {-5}, 3);
  const Oracle o4 = make(R"({"half_space": {"normal": [0, 0, 0, 1], "offset": 1}})", 4);
  expect_distance(o4, {9, 9, 9, 3}, 2);
}

TEST(oracleExact, Rotation) {
  // 90° about z maps the box at (3, 0, 0), half (1, .5, .5) to (0, 3, 0), half (.5, 1, .5).
  for (const char* axis : {"[0, 0, 1]", "[0, 0, 7]"}) {
    const std::string text =
        std::string(R"({"rotate": {"degrees": 90, "axis": )") + axis +
        R"(, "shape": {"box": {"center": [3, 0, 0], "half": [1, 0.5, 0.5]}}}})";
    const Oracle o(json::parse(text), 3);
    expect_distance(o, {0, 3, 0}, -0.5);
    expect_distance(o, {0, 5, 0}, 1);
    expect_distance(o, {2, 3, 0}, 1.5);
    const Bracket corner = o.exact_distance(P{0.5, 4, 0.5});
    EXPECT_EQ(corner.lo, 0.0);  // multiples of 90° are exact
    EXPECT_EQ(corner.hi, 0.0);
  }
  // Right-hand rule about x: y goes to z.
  const Oracle x = make(
      R"({"rotate": {"degrees": 90, "axis": [1, 0, 0], "shape": {"box": {"center": [0, 3, 0], "half": [1, 1, 1]}}}})",
      3);
  expect_distance(x, {0, 0, 3}, -1);
  expect_distance(x, {0, 0, 5.5}, 1.5);
  expect_distance(x, {0, 3, 0}, std::sqrt(8.0L), kLd);
  // −90 and 270 agree; 180 about z flips x and y.
  for (const char* deg : {"-90", "270", "630"}) {
    const std::string text =
        std::string(R"({"rotate": {"degrees": )") + deg +
        R"(, "axis": [0, 0, 1], "shape": {"ball": {"center": [3, 0, 0], "radius": 1}}}})";
    expect_distance(Oracle(json::parse(text), 3), {0, -3, 0}, -1);
  }
  expect_distance(
      make(
          R"({"rotate": {"degrees": 180, "axis": [0, 0, 1], "shape": {"ball": {"center": [3, 1, 0], "radius": 1}}}})",
          3),
      {-3, -1, 0}, -1);
  // 45° about z: the unit cube becomes a diamond with vertices (±√2, 0), (0, ±√2).
  const Oracle r45 = make(
      R"({"rotate": {"degrees": 45, "axis": [0, 0, 1], "shape": {"box": {"center": [0, 0, 0], "half": [1, 1, 1]}}}})",
      3);
  const long double r2 = std::sqrt(2.0L);
  expect_distance(r45, {2, 0, 0}, 2 - r2, 1e-17L);
  expect_distance(r45, {0, -2, 0}, 2 - r2, 1e-17L);
  expect_distance(r45, {0, 0, 0}, -1);
  expect_distance(r45, {3, 0, 3}, std::sqrt((3 - r2) * (3 - r2) + 4), 1e-17L);
  expect_distance(r45, {0.5, 0.5, 0}, r2 / 2 - 1, 1e-17L);  // inside, face at distance 1 − √2/2
  // Rotations about one axis merge exactly: 30° + 60° about z (axes of different lengths) is the
  // exact 90° rotation, even with a translation above them; 30° about z after 120° about −z is
  // −90°.
  const Oracle m90 = make(
      R"({"translate": {"by": [1, 0, 0], "shape": {"rotate": {"degrees": 30, "axis": [0, 0, 2], "shape": {"rotate": {"degrees": 60, "axis": [0, 0, 1], "shape": {"box": {"center": [3, 0, 0], "half": [1, 0.5, 0.5]}}}}}}}})",
      3);
  const Bracket mc = m90.exact_distance(P{1.5, 4, 0.5});  // a corner of the box at (1, 3, 0)
  EXPECT_EQ(mc.lo, 0.0);
  EXPECT_EQ(mc.hi, 0.0);
  expect_distance(m90, {1, 5, 0}, 1);
  const Oracle m_90 = make(
      R"({"rotate": {"degrees": 30, "axis": [0, 0, 1], "shape": {"rotate": {"degrees": 120, "axis": [0, 0, -3], "shape": {"ball": {"center": [3, 0, 0], "radius": 1}}}}}})",
      3);
  expect_distance(m_90, {0, -3, 0}, -1);
  const Bracket mb = m_90.exact_distance(P{0, -4, 0});
  EXPECT_EQ(mb.lo, 0.0);
  EXPECT_EQ(mb.hi, 0.0);
  const Oracle m2 = make(
      R"({"translate": {"by": [1, 1], "shape": {"rotate": {"degrees": 135, "shape": {"rotate": {"degrees": 135, "shape": {"box": {"center": [3, 0], "half": [1, 0.5]}}}}}}}})",
      2);
  const Bracket m2c = m2.exact_distance(P{1, -2});  // 270°: centre (1, −2) after the translation
  EXPECT_EQ(m2c.lo, -0.5);
  EXPECT_EQ(m2c.hi, -0.5);
  // 2-D: counterclockwise.
  const Oracle r2d = make(
      R"({"rotate": {"degrees": 90, "shape": {"box": {"center": [3, 0], "half": [1, 0.5]}}}})", 2);
  expect_distance(r2d, {0, 3}, -0.5);
  expect_distance(r2d, {2, 3}, 1.5);
  const Oracle r2d45 = make(
      R"({"rotate": {"degrees": 45, "shape": {"box": {"center": [0, 0], "half": [1, 1]}}}})", 2);
  expect_distance(r2d45, {2, 0}, 2 - r2, 1e-17L);
  expect_distance(r2d45, {0, 2}, 2 - r2, 1e-17L);
  // 30° in 2-D: the point (cos 30°, sin 30°)·3 is on the rotated x-axis, 2 from the unit ball at 1.
  const Oracle r30 =
      make(R"({"rotate": {"degrees": 30, "shape": {"ball": {"center": [1, 0], "radius": 1}}}})", 2);
  expect_distance(r30, {3 * std::sqrt(3.0) / 2, 1.5}, 1, 1e-15L);
}

TEST(oracleExact, ScaleComplementOffset) {
  const Oracle s2 =
      make(R"({"scale": {"by": 2, "shape": {"ball": {"center": [1, 0, 0], "radius": 1}}}})", 3);
  expect_distance(s2, {5, 0, 0}, 1);
  expect_distance(s2, {2, 0, 0}, -2);
  const Oracle sn =
      make(R"({"scale": {"by": -2, "shape": {"ball": {"center": [1, 0, 0], "radius": 1}}}})", 3);
  expect_distance(sn, {-5, 0, 0}, 1);
  const Oracle sv = make(
      R"({"scale": {"by": [3, 3, 3], "shape": {"ball": {"center": [0, 0, 0], "radius": 1}}}})", 3);
  EXPECT_TRUE(sv.has_exact_distance());  // equal factors: uniform
  expect_distance(sv, {4, 0, 0}, 1);
  const Oracle sh =
      make(R"({"scale": {"by": 0.5, "shape": {"box": {"center": [4, 4], "half": [2, 2]}}}})", 2);
  expect_distance(sh, {2, 4}, 1);
  expect_distance(sh, {2, 2}, -1);
  const Oracle c = make(R"({"complement": {"ball": {"center": [0, 0, 0], "radius": 1}}})", 3);
  expect_distance(c, {0, 0, 0}, 1);
  expect_distance(c, {2, 0, 0}, -1);
  const Oracle off = make(
      R"({"offset": {"by": 0.5, "shape": {"box": {"center": [0, 0, 0], "half": [1, 1, 1]}}}})", 3);
  EXPECT_TRUE(off.has_exact_distance());
  expect_distance(off, {2, 0, 0}, 0.5);
  expect_distance(off, {2, 2, 0}, std::sqrt(2.0L) - 0.5L, kLd);
  expect_distance(off, {0, 0, 0}, -1.5);
  const Oracle offr = make(
      R"({"offset": {"by": 1, "shape": {"translate": {"by": [1, 0, 0], "shape": {"rotate": {"degrees": 90, "axis": [0, 0, 1], "shape": {"capsule": {"a": [0, 0, 0], "b": [2, 0, 0], "radius": 0.5}}}}}}}})",
      3);
  EXPECT_TRUE(offr.has_exact_distance());
  expect_distance(offr, {1, 1, 3}, 1.5);  // capsule from (1,0,0) to (1,2,0), r = 1.5
  expect_distance(offr, {4, 1, 0}, 1.5);
  // Translate, nested transforms.
  const Oracle t = make(
      R"({"translate": {"by": [3, 0, 0], "shape": {"scale": {"by": 2, "shape": {"translate": {"by": [1, 1, 0], "shape": {"ball": {"center": [0, 0, 0], "radius": 1}}}}}}}})",
      3);
  expect_distance(t, {5, 2, 0}, -2);  // ball centre 2·(1,1,0) + (3,0,0) = (5,2,0), radius 2
  expect_distance(t, {5, 2, 5}, 3);
}

TEST(oracleExact, WhichTreesAreExact) {
  const char* ball = R"({"ball": {"center": [0, 0, 0], "radius": 1}})";
  auto wrap = [&](const std::string& pre, const std::string& post) {
    return Oracle(json::parse(pre + ball + post), 3);
  };
  EXPECT_FALSE(wrap(R"({"union": [)", "]}").has_exact_distance());
  EXPECT_FALSE(wrap(R"({"intersection": [)", "]}").has_exact_distance());
  EXPECT_FALSE(wrap(R"({"difference": [)", std::string(",") + ball + "]}").has_exact_distance());
  EXPECT_FALSE(wrap(R"({"scale": {"by": [1, 2, 1], "shape": )", "}}").has_exact_distance());
  EXPECT_FALSE(wrap(R"({"offset": {"by": -0.5, "shape": )", "}}").has_exact_distance());
  EXPECT_TRUE(wrap(R"({"offset": {"by": 0, "shape": )", "}}").has_exact_distance());
  EXPECT_TRUE(wrap(R"({"complement": {"offset": {"by": 1, "shape": )", "}}}").has_exact_distance());
  const Oracle tor = make(
      R"({"offset": {"by": 0.1, "shape": {"torus": {"center": [0, 0, 0], "axis": [0, 0, 1], "major": 2, "minor": 0.5}}}})",
      3);
  EXPECT_FALSE(tor.has_exact_distance());
  EXPECT_EQ(tor.membership(P{2, 0, 0.55}), -1);
  EXPECT_EQ(tor.membership(P{2, 0, 0.65}), 1);
  EXPECT_THROW(tor.exact_distance(P{0, 0, 0}), std::runtime_error);
  EXPECT_THROW(wrap(R"({"union": [)", "]}").exact_distance(P{0, 0, 0}), std::runtime_error);
}

TEST(oracleParse, Errors) {
  auto bad = [](const char* text, int dim) {
    EXPECT_THROW(Oracle(json::parse(text), dim), std::runtime_error) << text;
  };
  bad(R"({"ball": {"center": [0, 0, 0], "radius": 1, "x": 1}})", 3);
  bad(R"({"ball": {"center": [0, 0, 0]}})", 3);
  bad(R"({"ball": {"center": [0, 0], "radius": 1}})", 3);
  bad(R"({"ball": {"center": [0, 0, 0], "radius": [1, 2]}})", 3);  // not instantiated
  bad(R"({"ball": {"center": [0, 0, 0], "radius": -1}})", 3);
  bad(R"({"ball": {"center": [0, 0, 0], "radius": 1}, "box": {}})", 3);
  bad(R"({"sphere": {"center": [0, 0, 0], "radius": 1}})", 3);
  bad(R"({"cylinder": {"center": [0, 0], "axis": [0, 1], "radius": 1, "half_length": 1}})", 2);
  bad(R"({"cylinder": {"center": [0, 0, 0], "axis": [0, 0, 0], "radius": 1, "half_length": 1}})",
      3);
  bad(R"({"torus": {"center": [0, 0, 0], "axis": [0, 0, 1], "major": 1, "minor": 2}})", 3);
  bad(R"({"rotate": {"degrees": 10, "shape": {"ball": {"center": [0], "radius": 1}}}})", 1);
  bad(R"({"rotate": {"degrees": 10, "shape": {"ball": {"center": [0, 0, 0], "radius": 1}}}})", 3);
  bad(R"({"rotate": {"degrees": 10, "axis": [0, 0, 1], "shape": {"ball": {"center": [0, 0], "radius": 1}}}})",
      2);
  bad(R"({"scale": {"by": 0, "shape": {"ball": {"center": [0, 0], "radius": 1}}}})", 2);
  bad(R"({"scale": {"by": [1, 0], "shape": {"ball": {"center": [0, 0], "radius": 1}}}})", 2);
  bad(R"({"difference": [{"ball": {"center": [0, 0], "radius": 1}}]})", 2);
  bad(R"({"union": []})", 2);
  bad(R"({"offset": {"by": 1, "shape": {"union": [{"ball": {"center": [0, 0], "radius": 1}}]}}})",
      2);
  bad(R"({"offset": {"by": 1, "shape": {"complement": {"ball": {"center": [0, 0], "radius": 1}}}}})",
      2);
  bad(R"({"offset": {"by": 1, "shape": {"scale": {"by": [1, 2], "shape": {"ball": {"center": [0, 0], "radius": 1}}}}}})",
      2);
  bad(R"({"offset": {"by": 1, "shape": {"offset": {"by": 1, "shape": {"ball": {"center": [0, 0], "radius": 1}}}}}})",
      2);
  bad(R"({"ball": {"center": [0, 0], "radius": 1}})", 5);
  // Accepted: a degenerate interval is its value; offset over a transformed primitive.
  EXPECT_NO_THROW(make(R"({"ball": {"center": [0, [1, 1]], "radius": [2, 2]}})", 2));
  EXPECT_NO_THROW(make(
      R"({"offset": {"by": -1, "shape": {"scale": {"by": 2, "shape": {"rotate": {"degrees": 3, "shape": {"box": {"center": [0, 0], "half": [3, 3]}}}}}}}})",
      2));
}

TEST(oracleMembership, CsgTrees) {
  const Oracle u = make(
      R"({"union": [{"ball": {"center": [0, 0, 0], "radius": 1}}, {"ball": {"center": [3, 0, 0], "radius": 1}}]})",
      3);
  EXPECT_EQ(u.membership(P{0, 0, 0}), -1);
  EXPECT_EQ(u.membership(P{3, 0, 0}), -1);
  EXPECT_EQ(u.membership(P{1.5, 0, 0}), 1);
  EXPECT_EQ(u.membership(P{1, 0, 0}), 0);  // on the boundary
  EXPECT_EQ(u.membership(P{1 + 1e-9, 0, 0}), 1);
  EXPECT_EQ(u.membership(P{1 - 1e-9, 0, 0}), -1);
  const Oracle i = make(
      R"({"intersection": [{"ball": {"center": [0, 0, 0], "radius": 1}}, {"ball": {"center": [1, 0, 0], "radius": 1}}]})",
      3);
  EXPECT_EQ(i.membership(P{0.5, 0, 0}), -1);
  EXPECT_EQ(i.membership(P{-0.5, 0, 0}), 1);
  EXPECT_EQ(i.membership(P{1, 0, 0}), 0);  // decided by the first ball's boundary
  const Oracle d = make(
      R"({"difference": [{"ball": {"center": [0, 0, 0], "radius": 2}}, {"ball": {"center": [0, 0, 0], "radius": 1}}, {"box": {"center": [2, 0, 0], "half": [0.5, 0.5, 0.5]}}]})",
      3);
  EXPECT_EQ(d.membership(P{0, 0, 0}), 1);
  EXPECT_EQ(d.membership(P{0, 1.5, 0}), -1);
  EXPECT_EQ(d.membership(P{1.75, 0, 0}), 1);  // inside the subtracted box
  EXPECT_EQ(d.membership(P{1, 0, 0}), 0);
  EXPECT_EQ(d.membership(P{3, 0, 0}), 1);
  const Oracle c = make(
      R"({"complement": {"union": [{"ball": {"center": [0, 0], "radius": 1}}, {"box": {"center": [3, 0], "half": [1, 1]}}]}})",
      2);
  EXPECT_EQ(c.membership(P{0, 0}), 1);
  EXPECT_EQ(c.membership(P{3, 0.5}), 1);
  EXPECT_EQ(c.membership(P{1.5, 0}), -1);
  // Non-uniform scale: the ellipsoid with semi-axes 2, 1, 1.
  const Oracle e = make(
      R"({"scale": {"by": [2, 1, 1], "shape": {"ball": {"center": [0, 0, 0], "radius": 1}}}})", 3);
  EXPECT_EQ(e.membership(P{1.9, 0, 0}), -1);
  EXPECT_EQ(e.membership(P{2.1, 0, 0}), 1);
  EXPECT_EQ(e.membership(P{0, 1.1, 0}), 1);
  EXPECT_EQ(e.membership(P{0, 0.9, 0}), -1);
  EXPECT_EQ(e.membership(P{2, 0, 0}), 0);
  // Reflection.
  const Oracle r =
      make(R"({"scale": {"by": [-1, 1], "shape": {"ball": {"center": [3, 0], "radius": 1}}}})", 2);
  EXPECT_EQ(r.membership(P{-3, 0}), -1);
  EXPECT_EQ(r.membership(P{3, 0}), 1);
  // Erosion and dilation.
  const Oracle er =
      make(R"({"offset": {"by": -0.5, "shape": {"box": {"center": [0, 0], "half": [1, 1]}}}})", 2);
  EXPECT_EQ(er.membership(P{0.4, 0}), -1);
  EXPECT_EQ(er.membership(P{0.6, 0}), 1);
  EXPECT_EQ(er.membership(P{0.5, 0.5}), 0);
  const Oracle di =
      make(R"({"offset": {"by": 0.5, "shape": {"box": {"center": [0, 0], "half": [1, 1]}}}})", 2);
  EXPECT_EQ(di.membership(P{1.3, 1.3}), -1);    // 0.424 from the corner
  EXPECT_EQ(di.membership(P{1.35, 1.35}), -1);  // 0.495
  EXPECT_EQ(di.membership(P{1.4, 1.4}), 1);     // 0.566
  EXPECT_EQ(di.membership(P{1.5, 0}), 0);
}

TEST(oracleMembership, TouchingFacesAreUndecided) {
  // Two boxes sharing the face x = 8: the face is inside the union, but membership there is 0
  // (both primitives are on their boundary); the sampler resolves it by nudging.
  const Oracle u = make(
      R"({"union": [{"box": {"center": [7, 8], "half": [1, 1]}}, {"box": {"center": [9, 8], "half": [1, 1]}}]})",
      2);
  EXPECT_EQ(u.membership(P{8, 8}), 0);
  EXPECT_EQ(u.membership(P{8 - 1e-9, 8}), -1);
  EXPECT_EQ(u.membership(P{8 + 1e-9, 8}), -1);
}

TEST(oracleInstantiate, MembersAndFrequencies) {
  auto rng = cedar::test::rng_for(101);
  const json shape = json::parse(
      R"({"translate": {"by": [[1, 2], 0, [3, 3]], "shape": {"ball": {"center": [0, 0, 0], "radius": [0.5, 1.5]}}}})");
  int lo = 0, hi = 0, mid = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const json s = cedar::oracle::instantiate(shape, 3, rng);
    const json& t = s["translate"];
    ASSERT_TRUE(t["by"][0].is_number());
    EXPECT_EQ(t["by"][1], 0);
    EXPECT_EQ(t["by"][2].get<double>(), 3.0);
    const double r = t["shape"]["ball"]["radius"].get<double>();
    ASSERT_GE(r, 0.5);
    ASSERT_LE(r, 1.5);
    (r == 0.5 ? lo : r == 1.5 ? hi : mid)++;
    EXPECT_NO_THROW(Oracle(s, 3));
  }
  EXPECT_NEAR(lo / double(n), 0.25, 0.04);
  EXPECT_NEAR(hi / double(n), 0.25, 0.04);
  EXPECT_NEAR(mid / double(n), 0.5, 0.04);
  EXPECT_THROW(Oracle(shape, 3), std::runtime_error);  // not instantiated
  EXPECT_THROW(cedar::oracle::instantiate(
                   json::parse(R"({"ball": {"center": [0, 0], "radius": [2, 1]}})"), 2, rng),
               std::runtime_error);
}

// Random primitive scenes: the MPFR path agrees with the long double textbook path, brackets are
// tight, and membership agrees with the sign of the exact distance.
TEST(oracleCrossCheck, RandomPrimitiveScenes) {
  auto rng = cedar::test::rng_for(102);
  const int scenes = static_cast<int>(cedar::test::cases(6, 40));
  std::uniform_real_distribution<double> coord(-2, 18);
  long long points = 0;
  for (int dim = 1; dim <= 4; ++dim)
    for (const auto& kind : cedar::oracle::primitive_kinds(dim))
      for (int flags = 0; flags < 4; ++flags)
        for (int s = 0; s < scenes; ++s) {
          const json scene =
              cedar::oracle::random_primitive_scene(dim, kind, rng, flags & 1, flags & 2);
          const json shape = cedar::oracle::instantiate(scene["shape"], dim, rng);
          const Oracle o(shape, dim);
          ASSERT_TRUE(o.has_exact_distance()) << shape.dump();
          for (int k = 0; k < 30; ++k) {
            P p(static_cast<std::size_t>(dim));
            for (double& x : p) x = coord(rng);
            const Bracket b = o.exact_distance(p);
            ++points;
            ASSERT_LE(b.lo, b.hi);
            EXPECT_TRUE(adjacent(b)) << describe(p, b) << shape.dump();
            const double approx = o.approx_distance(p);
            EXPECT_NEAR(b.lo, approx, 1e-11 * (1 + std::fabs(approx))) << shape.dump();
            const double tol = Oracle::membership_tolerance(p);
            const int m = o.membership(p);
            if (b.lo > 2 * tol) {
              EXPECT_EQ(m, 1) << shape.dump();
            }
            if (b.hi < -2 * tol) {
              EXPECT_EQ(m, -1) << shape.dump();
            }
          }
        }
  EXPECT_GT(points, 1000);
}

// Points within ~1e-15 of the surface (found by Newton steps on the long double distance) and
// points 1e-9 off it: brackets stay tight and have the right sign.
TEST(oracleCrossCheck, NearSurfacePoints) {
  auto rng = cedar::test::rng_for(107);
  std::uniform_real_distribution<double> coord(0, 16);
  int tested = 0;
  for (int dim = 1; dim <= 3; ++dim)
    for (const auto& kind : cedar::oracle::primitive_kinds(dim))
      for (int s = 0; s < 6; ++s) {
        const json scene = cedar::oracle::random_primitive_scene(dim, kind, rng, s % 2 == 1, false);
        const Oracle o(scene["shape"], dim);
        for (int k = 0; k < 20; ++k) {
          P p(static_cast<std::size_t>(dim));
          for (double& x : p) x = coord(rng);
          // Newton on d with a finite-difference gradient.
          P g(p.size());
          for (int it = 0; it < 8; ++it) {
            const double d = o.approx_distance(p);
            double g2 = 0;
            for (std::size_t i = 0; i < p.size(); ++i) {
              P q = p;
              q[i] += 1e-6;
              g[i] = (o.approx_distance(q) - d) / 1e-6;
              g2 += g[i] * g[i];
            }
            if (g2 < 0.25) break;  // a kink (medial axis); try another point
            for (std::size_t i = 0; i < p.size(); ++i) p[i] -= d * g[i] / g2;
          }
          if (std::fabs(o.approx_distance(p)) > 1e-13) continue;
          ++tested;
          const Bracket on = o.exact_distance(p);
          EXPECT_TRUE(adjacent(on)) << describe(p, on) << scene.dump();
          EXPECT_LE(std::fabs(on.lo), 1e-13);
          EXPECT_EQ(o.membership(p), 0);
          double gn = 0;
          for (double x : g) gn += x * x;
          gn = std::sqrt(gn);
          for (double e : {1e-9, -1e-9}) {
            P q = p;
            for (std::size_t i = 0; i < q.size(); ++i) q[i] += e * g[i] / gn;
            const Bracket b = o.exact_distance(q);
            EXPECT_TRUE(adjacent(b));
            EXPECT_EQ(b.lo > 0, e > 0) << scene.dump();
            EXPECT_EQ(b.hi < 0, e < 0) << scene.dump();
            EXPECT_LE(std::fabs(b.lo), 1e-9 + 1e-13);  // 1-Lipschitz
            EXPECT_NEAR(b.lo, o.approx_distance(q), 1e-16) << scene.dump();
            EXPECT_EQ(o.membership(q), e > 0 ? 1 : -1);
          }
        }
        EXPECT_EQ(o.unresolved(), 0u);
      }
  EXPECT_GT(tested, 200);
}

TEST(oracleSampler, BallUpperBound) {
  for (int dim = 2; dim <= 3; ++dim) {
    const std::string c = dim == 2 ? "[8, 8]" : "[8, 8, 8]";
    const Oracle o(json::parse(R"({"ball": {"center": )" + c + R"(, "radius": 5}})"), dim);
    const P lo(static_cast<std::size_t>(dim), 0.0), hi(static_cast<std::size_t>(dim), 16.0);
    const BoundarySampler s(o, dim, lo, hi, 0.5);
    EXPECT_GT(s.points(), dim == 2 ? 50u : 1000u);
    EXPECT_LE(s.spacing(), 0.5);
    for (double e : s.point_errors()) EXPECT_LT(e, 1e-9);
    auto rng = cedar::test::rng_for(103 + static_cast<std::uint64_t>(dim));
    std::uniform_real_distribution<double> coord(-3, 19);
    for (int k = 0; k < 3000; ++k) {
      P p(static_cast<std::size_t>(dim));
      for (double& x : p) x = coord(rng);
      const Bracket b = o.exact_distance(p);
      const double d = std::fabs(b.lo);
      const double u = s.upper_distance(p);
      ASSERT_GE(u, d - 1e-9);
      ASSERT_LE(u, d + s.spacing());
      const int sign = b.lo > 0 ? 1 : -1;
      EXPECT_FALSE(s.refutes(p, sign, d));                      // a true claim
      EXPECT_TRUE(s.refutes(p, -sign, 0.0) || d < 1e-9);        // the wrong sign
      EXPECT_TRUE(s.refutes(p, sign, d + s.spacing() + 1e-6));  // too large a distance
      EXPECT_FALSE(s.refutes(p, 0, 100));
    }
    // Kept points lie on the sphere, within their own error bound.
    const auto pts = s.point_coordinates();
    const auto errs = s.point_errors();
    for (std::size_t q = 0; q < s.points(); ++q) {
      const Bracket b = o.exact_distance(
          pts.subspan(q * static_cast<std::size_t>(dim), static_cast<std::size_t>(dim)));
      ASSERT_LE(std::fabs(b.lo), errs[q]);
    }
  }
}

// A union of two boxes touching along a lattice plane is one box: the shared face must not
// produce boundary points (membership 0 there is resolved by nudging).
TEST(oracleSampler, TouchingBoxesOnLatticePlane) {
  const Oracle u = make(
      R"({"union": [{"box": {"center": [6, 8, 8], "half": [2, 3, 3]}}, {"box": {"center": [10, 8, 8], "half": [2, 3, 3]}}]})",
      3);
  const Oracle whole = make(R"({"box": {"center": [8, 8, 8], "half": [4, 3, 3]}})", 3);
  const P lo{0, 0, 0}, hi{16, 16, 16};
  const BoundarySampler s(u, 3, lo, hi, 0.5);
  auto rng = cedar::test::rng_for(105);
  std::uniform_real_distribution<double> coord(0, 16);
  for (int k = 0; k < 3000; ++k) {
    P p{coord(rng), coord(rng), coord(rng)};
    if (k % 3 == 0) p[0] = 8;  // on the shared plane
    const double d = std::fabs(whole.exact_distance(p).lo);
    const double up = s.upper_distance(p);
    ASSERT_GE(up, d - 1e-9) << p[0] << " " << p[1] << " " << p[2];
    ASSERT_LE(up, d + s.spacing() * 1.8);
  }
  EXPECT_FALSE(s.refutes(P{8, 8, 8}, -1, 3.0));
  EXPECT_TRUE(s.refutes(P{8, 8, 8}, -1, 3.01));
}

// Issue 18, item 2: refutes_ball sees a claim that is too large by far less than the lattice
// spacing — membership inside the claimed ball, towards the boundary — where refutes() sees only
// claims too large by about a spacing; and it never refutes a true claim.
TEST(oracleSampler, RefutesBallSeesSmallOverClaims) {
  auto rng = cedar::test::rng_for(107);
  for (int dim = 2; dim <= 3; ++dim) {
    const std::string c = dim == 2 ? "[8, 8]" : "[8, 8, 8]";
    const Oracle o(json::parse(R"({"ball": {"center": )" + c + R"(, "radius": 5}})"), dim);
    const P lo(static_cast<std::size_t>(dim), 0.0), hi(static_cast<std::size_t>(dim), 16.0);
    const BoundarySampler s(o, dim, lo, hi, 0.5);
    std::uniform_real_distribution<double> coord(0, 16);
    int claims = 0, by_refutes = 0, by_ball = 0, only_by_ball = 0;
    for (int k = 0; k < 2000; ++k) {
      P p(static_cast<std::size_t>(dim));
      for (double& x : p) x = coord(rng);
      const Bracket b = o.exact_distance(p);
      const double d = std::fabs(b.lo);
      if (d < 0.05) continue;
      const int sign = b.lo > 0 ? 1 : -1;
      ASSERT_FALSE(s.refutes_ball(p, sign, d * (1 - 1e-6)));  // a true claim
      const double over = d + 0.01;                           // 1/50 of the spacing too large
      ++claims;
      const bool plain = s.refutes(p, sign, over), ball = s.refutes_ball(p, sign, over);
      by_refutes += plain;
      by_ball += ball;
      only_by_ball += ball && !plain;
      ASSERT_TRUE(ball || !plain) << "refutes_ball must see what refutes sees";
    }
    std::printf("[ info ] %d-D: over-claims by 0.01 refuted: refutes %d, refutes_ball %d of %d\n",
                dim, by_refutes, by_ball, claims);
    // refutes_ball sees at least half of what refutes misses.
    EXPECT_GE(2 * only_by_ball, claims - by_refutes) << dim << "-D";
  }
}

// Issue 18, item 3: check_tir (tests/support) sees a convex part bulging into a +1 cell's face
// that misses the cell's corners and centre (which were all it looked at), in 2-D and 3-D; and it
// accepts the cell when the ball is moved clear of it.
template <int n>
void expect_face_bulge_seen() {
  const cedar::Frame<n> frame = cedar::Frame<n>::make(1.0, cedar::Vec<n>{}, [] {
    cedar::Index<n> s;
    for (int i = 0; i < n; ++i) s[i] = 4;
    return s;
  }());
  cedar::Index<n> cell;
  for (int i = 0; i < n; ++i) cell[i] = 1;
  const auto value = [&](const cedar::Index<n>& p) { return p == cell ? 1 : 0; };
  std::mt19937_64 rng(1);
  for (const double below : {0.7, 0.5}) {  // the ball reaches 1.1 (into the cell) or 0.9
    json c = json::array();
    for (int i = 0; i < n; ++i) c.push_back(i == n - 1 ? below : 1.5);
    const Oracle ball(json{{"ball", {{"center", c}, {"radius", 0.4}}}}, n);
    // Corners and centre are all outside the ball either way.
    for (int corner = 0; corner < (1 << n); ++corner) {
      P v(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = 1.0 + ((corner >> i) & 1);
      ASSERT_GT(ball.exact_distance(v).lo, 0.0);
    }
    const cedar::test::CheckReport r =
        cedar::test::check_tir<n>(frame, value, ball, nullptr, rng, 0);
    EXPECT_EQ(r.checked, 1u);
    EXPECT_EQ(r.violated, below == 0.7 ? 1u : 0u) << n << "-D, ball centre at " << below;
  }
}

TEST(supportChecks, TirFaceBulgeIsSeen) {
  expect_face_bulge_seen<2>();
  expect_face_bulge_seen<3>();
}

// Soundness on random exact scenes, including query points outside the sampled box.
TEST(oracleSampler, SoundOnRandomPrimitiveScenes) {
  auto rng = cedar::test::rng_for(106);
  std::uniform_real_distribution<double> coord(-4, 20);
  for (int dim = 1; dim <= 3; ++dim)
    for (const auto& kind : cedar::oracle::primitive_kinds(dim)) {
      const json scene = cedar::oracle::random_primitive_scene(dim, kind, rng, true, false);
      const Oracle o(scene["shape"], dim);
      const P lo(static_cast<std::size_t>(dim), 0.0), hi(static_cast<std::size_t>(dim), 16.0);
      const BoundarySampler s(o, dim, lo, hi, dim == 3 ? 0.5 : 0.25);
      for (int k = 0; k < 500; ++k) {
        P p(static_cast<std::size_t>(dim));
        for (double& x : p) x = coord(rng);
        const Bracket b = o.exact_distance(p);
        ASSERT_GE(s.upper_distance(p), std::fabs(b.lo) - 1e-9) << scene.dump();
        ASSERT_FALSE(s.refutes(p, b.lo > 0 ? 1 : -1, std::fabs(b.lo))) << scene.dump();
      }
    }
}

TEST(oracleGenerators, DeterministicForASeed) {
  for (int dim = 1; dim <= 4; ++dim) {
    for (const auto& kind : cedar::oracle::primitive_kinds(dim)) {
      auto a = cedar::test::rng_for(200), b = cedar::test::rng_for(200);
      EXPECT_EQ(cedar::oracle::random_primitive_scene(dim, kind, a, true, true).dump(),
                cedar::oracle::random_primitive_scene(dim, kind, b, true, true).dump());
    }
    auto a = cedar::test::rng_for(201), b = cedar::test::rng_for(201);
    EXPECT_EQ(cedar::oracle::random_csg_scene(dim, a, 2, 6).dump(),
              cedar::oracle::random_csg_scene(dim, b, 2, 6).dump());
    auto c = cedar::test::rng_for(202);
    EXPECT_NE(cedar::oracle::random_csg_scene(dim, c, 2, 6).dump(),
              cedar::oracle::random_csg_scene(dim, c, 2, 6).dump());
  }
  auto r = cedar::test::rng_for(203);
  EXPECT_THROW(cedar::oracle::random_primitive_scene(2, "torus", r, false, false),
               std::runtime_error);
  EXPECT_THROW(cedar::oracle::random_primitive_scene(3, "sphere", r, false, false),
               std::runtime_error);
  EXPECT_EQ(cedar::oracle::primitive_kinds(3).size(), 7u);
  EXPECT_EQ(cedar::oracle::primitive_kinds(2).size(), 5u);
}

TEST(oracleGenerators, PrimitiveScenesAreValidAndInside) {
  auto rng = cedar::test::rng_for(204);
  const int scenes = static_cast<int>(cedar::test::cases(8, 60));
  for (int dim = 1; dim <= 4; ++dim)
    for (const auto& kind : cedar::oracle::primitive_kinds(dim))
      for (int flags = 0; flags < 4; ++flags)
        for (int s = 0; s < scenes; ++s) {
          const bool intervals = flags & 2;
          const json scene =
              cedar::oracle::random_primitive_scene(dim, kind, rng, flags & 1, intervals);
          ASSERT_NO_THROW(cedar::oracle::check_scene(scene)) << scene.dump();
          ASSERT_EQ(scene["dimension"], dim);
          const json inst = cedar::oracle::instantiate(scene["shape"], dim, rng);
          EXPECT_EQ(inst != scene["shape"], intervals) << scene.dump();  // intervals iff asked
          const Oracle o(inst, dim);
          ASSERT_TRUE(o.has_exact_distance());
          if (kind == "half_space") continue;
          // The domain's boundary is (essentially) outside, and something is inside.
          const int m = dim <= 3 ? 17 : 9;
          long long total = 1;
          for (int i = 0; i < dim; ++i) total *= m;
          double dmin = 1e300, dface = 1e300;
          std::vector<int> j(static_cast<std::size_t>(dim), 0);
          P p(static_cast<std::size_t>(dim));
          for (long long idx = 0; idx < total; ++idx) {
            bool face = false;
            for (int i = 0; i < dim; ++i) {
              p[i] = j[i] * 16.0 / (m - 1);
              face = face || j[i] == 0 || j[i] == m - 1;
            }
            const double d = o.approx_distance(p);
            dmin = std::min(dmin, d);
            if (face) dface = std::min(dface, d);
            for (int i = 0; i < dim && ++j[i] == m; ++i) j[i] = 0;
          }
          EXPECT_GT(dface, -0.2) << scene.dump();
          // Some point of the domain is inside: then a lattice point is within the half-diagonal.
          EXPECT_LE(dmin, 0.5 * (16.0 / (m - 1)) * std::sqrt(double(dim)) + 1e-9) << scene.dump();
        }
}

// Walks a tree and counts node types.
void count_types(const json& j, std::map<std::string, int>& n) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      ++n[it.key()];
      count_types(it.value(), n);
    }
  } else if (j.is_array()) {
    for (const auto& e : j) count_types(e, n);
  }
}

TEST(oracleGenerators, CsgScenesAreValid) {
  auto rng = cedar::test::rng_for(205);
  const int scenes = static_cast<int>(cedar::test::cases(40, 300));
  std::map<std::string, int> seen;
  int vector_scales = 0;
  for (int dim = 1; dim <= 4; ++dim)
    for (int s = 0; s < (dim == 4 ? scenes / 4 : scenes); ++s) {
      const json scene = cedar::oracle::random_csg_scene(dim, rng, 2, 6);
      ASSERT_NO_THROW(cedar::oracle::check_scene(scene)) << scene.dump();
      const json inst = cedar::oracle::instantiate(scene["shape"], dim, rng);
      EXPECT_EQ(inst, scene["shape"]) << "no intervals expected: " << scene.dump();
      const Oracle o(scene["shape"], dim);
      count_types(scene["shape"], seen);
      const std::string text = scene.dump();
      if (text.find(R"("scale":{"by":[)") != std::string::npos) ++vector_scales;
      // Both inside and outside on the generator's coarse lattice (0.5 + j·15/(m − 1)).
      bool in = false, out = false;
      const int m = dim <= 3 ? 17 : 9;
      long long total = 1;
      for (int i = 0; i < dim; ++i) total *= m;
      std::vector<int> j(static_cast<std::size_t>(dim), 0);
      P p(static_cast<std::size_t>(dim));
      for (long long idx = 0; idx < total && !(in && out); ++idx) {
        for (int i = 0; i < dim; ++i) p[i] = 0.5 + j[i] * 15.0 / (m - 1);
        const int mm = o.membership(p);
        in = in || mm < 0;
        out = out || mm > 0;
        for (int i = 0; i < dim && ++j[i] == m; ++i) j[i] = 0;
      }
      EXPECT_TRUE(in && out) << text;
    }
  for (const char* t :
       {"union", "intersection", "difference", "complement", "offset", "translate", "rotate",
        "scale", "ball", "box", "rounded_box", "capsule", "cylinder", "torus", "half_space"})
    EXPECT_GT(seen[t], 0) << t;
  EXPECT_GT(vector_scales, 0);
}

// Costs, printed for the record (no hard limits: sanitizer builds are much slower).
TEST(oracleCost, Report) {
  using clock = std::chrono::steady_clock;
  auto rng = cedar::test::rng_for(300);
  std::uniform_real_distribution<double> coord(0, 16);
  // exact_distance, 3-D, every kind, bare and under 1-3 transforms.
  for (int transforms = 0; transforms < 2; ++transforms) {
    long long calls = 0;
    double seconds = 0;
    std::uint64_t refined = 0;
    std::string per_kind;
    for (const auto& kind : cedar::oracle::primitive_kinds(3)) {
      double ks = 0;
      long long kc = 0;
      for (int rep = 0; rep < 5; ++rep) {
        const json scene = cedar::oracle::random_primitive_scene(3, kind, rng, transforms, false);
        const Oracle o(scene["shape"], 3);
        std::vector<P> pts(1000);
        for (auto& p : pts) p = {coord(rng), coord(rng), coord(rng)};
        const auto t0 = clock::now();
        double sink = 0;
        for (const auto& p : pts) sink += o.exact_distance(p).lo;
        ks += std::chrono::duration<double>(clock::now() - t0).count();
        kc += static_cast<long long>(pts.size());
        refined += o.refinements();
        EXPECT_TRUE(std::isfinite(sink));
      }
      seconds += ks;
      calls += kc;
      char buf[64];
      std::snprintf(buf, sizeof buf, " %s %.2f", kind.c_str(), 1e6 * ks / static_cast<double>(kc));
      per_kind += buf;
    }
    std::printf("[cost] exact_distance 3-D %s: %.2f us/call (%llu of %lld needed 256 bits);%s\n",
                transforms ? "under 1-3 transforms" : "bare primitive",
                1e6 * seconds / static_cast<double>(calls),
                static_cast<unsigned long long>(refined), calls, per_kind.c_str());
  }
  // 6-primitive CSG scenes: membership, sampler build and queries.
  for (int rep = 0; rep < 3; ++rep) {
    json scene = cedar::oracle::random_csg_scene(3, rng, 6, 6);
    const Oracle o(scene["shape"], 3);
    std::vector<P> pts(20000);
    for (auto& p : pts) p = {coord(rng), coord(rng), coord(rng)};
    auto t0 = clock::now();
    int sum = 0;
    for (const auto& p : pts) sum += o.membership(p);
    const double mem_us = 1e6 * std::chrono::duration<double>(clock::now() - t0).count() /
                          static_cast<double>(pts.size());
    const P lo{0, 0, 0}, hi{16, 16, 16};
    t0 = clock::now();
    const BoundarySampler s(o, 3, lo, hi, 0.25);
    const double build = std::chrono::duration<double>(clock::now() - t0).count();
    t0 = clock::now();
    double acc = 0;
    for (const auto& p : pts) acc += s.upper_distance(p);
    const double q_us = 1e6 * std::chrono::duration<double>(clock::now() - t0).count() /
                        static_cast<double>(pts.size());
    t0 = clock::now();
    int refuted = 0;
    for (const auto& p : pts) refuted += s.refutes(p, o.membership(p), 0.5) ? 1 : 0;
    const double r_us = 1e6 * std::chrono::duration<double>(clock::now() - t0).count() /
                        static_cast<double>(pts.size());
    std::printf(
        "[cost] 6-primitive CSG: membership %.3f us/call (sum %d); BoundarySampler [0,16]^3 "
        "spacing 0.25: build %.3f s, %zu points; upper_distance %.2f us/query (mean %.3f); "
        "refutes(L=0.5) %.2f us/query\n",
        mem_us, sum, build, s.points(), q_us, acc / static_cast<double>(pts.size()), r_us);
    // The reported work, against a count of its own (issue 18, item 6): the sampler keeps one
    // point per lattice edge whose ends have certain opposite membership, and possibly one per
    // edge with an undecided end (resolved by nudges), never one on an edge of one certain sign.
    constexpr int kSide = 65;  // lattice 0, 0.25, …, 16 per axis
    std::vector<int> sign(kSide * kSide * kSide);
    for (int z = 0; z < kSide; ++z)
      for (int y = 0; y < kSide; ++y)
        for (int x = 0; x < kSide; ++x)
          sign[static_cast<std::size_t>((z * kSide + y) * kSide + x)] =
              o.membership(P{x * 0.25, y * 0.25, z * 0.25});
    std::size_t opposite = 0, possible = 0;
    for (int z = 0; z < kSide; ++z)
      for (int y = 0; y < kSide; ++y)
        for (int x = 0; x < kSide; ++x) {
          const int a = sign[static_cast<std::size_t>((z * kSide + y) * kSide + x)];
          const int next[3][3] = {{x + 1, y, z}, {x, y + 1, z}, {x, y, z + 1}};
          for (const auto& q : next) {
            if (q[0] >= kSide || q[1] >= kSide || q[2] >= kSide) continue;
            const int b = sign[static_cast<std::size_t>((q[2] * kSide + q[1]) * kSide + q[0])];
            opposite += a * b < 0 ? 1 : 0;
            possible += a * b <= 0 ? 1 : 0;
          }
        }
    EXPECT_GT(opposite, 0u);
    EXPECT_GE(s.points(), opposite) << "a crossing edge without its point";
    EXPECT_LE(s.points(), possible) << "a point on an edge of one sign";
  }
}

}  // namespace
