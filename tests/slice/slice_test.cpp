// Issue 16, docs/slices.md: certified print slices. The test ball's layers are correct for the
// exact disc of radius √(r² − (z − 8)²) cell by cell (an independent long-double check and the
// library's check_correct on a disc whose radius is an interval holding the exact one), far
// cells are saturated (the rule certifies something), shortcuts, threads and finer in-plane
// frames do not change correctness; contour points lie within their stated bound of the exact
// circle; the layer area converges to π(r² − (z − 8)²); a torus cut through its hole gives one
// outer and one hole; the bracket's bolt holes are holes; random CSG scenes give closed,
// non-self-intersecting contours nested as the exact section (MPFR-free membership oracle),
// and claims that the exact shape confirms; PNG masks agree with the exact disc; bad input is
// refused with clear errors.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/error.hpp"
#include "cedar/io/png.hpp"
#include "cedar/properties.hpp"
#include "cedar/scene.hpp"
#include "cedar/slice.hpp"
#include "convert/convert_fixtures.hpp"
#include "oracles/scene_oracle.hpp"
#include "support/temp_dir.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

constexpr const char* kBall =
    R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
        "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})";

Cdr<3> ball_cdr(int res, int bits = 8) {
  const Scene<3> scene = parse_scene_as<3>(kBall, "ball");
  const double sigma = 1.0 / res;
  return to_cdr<3>(scene.shape, frame_covering<3>(*scene.domain, sigma),
                   Quant::from_delta(2 * sigma, bits));
}

Cdr<3> scene_cdr(const std::string& text, double sigma, const std::string& name) {
  const Scene<3> scene = parse_scene_as<3>(text, name);
  const Quant quant = Quant::from_delta(2 * sigma, 8);
  return to_cdr<3>(scene.shape, cedar::frame_for<3>(scene, sigma, quant), quant);
}

long double disc_radius(double z) {
  const long double t = static_cast<long double>(z) - 8.0L;
  return std::sqrt(std::max(0.0L, 25.0L - t * t));
}

/// Signed distance in the plane to the exact circle of the ball's section (negative inside).
long double disc_distance(const Vec<2>& x, double z) {
  return std::hypot(static_cast<long double>(x[0]) - 8.0L, static_cast<long double>(x[1]) - 8.0L) -
         disc_radius(z);
}

struct ClaimCount {
  std::size_t checked = 0, violated = 0, far = 0, far_unsaturated = 0;
  std::string first;
};

/// Every claim of the 2-D CDR (domain and a ring of surround cells) against the exact disc; and
/// the cells farther than 2δ + 3σ (in 3-D) from the sphere must be saturated.
ClaimCount check_ball_layer(const Cdr<2>& k, double z, double delta, double sigma3) {
  ClaimCount c;
  for_each_cell<2>(k.frame, 3, [&](const Index<2>& p) {
    const std::int32_t u = k.value(p);
    const Vec<2> x = k.frame.centre_point(p);
    const long double d = disc_distance(x, z);
    if (u != 0) {
      ++c.checked;
      const long double rad = static_cast<long double>(k.quant.rad(u).lo);
      // Above and below the ball the section is empty: every exterior claim holds.
      const bool empty = std::fabs(z - 8.0) >= 5.0;
      const bool ok = empty ? u > 0 : u < 0 ? d <= -rad + 1e-12L : d >= rad - 1e-12L;
      if (!ok) {
        if (c.violated++ == 0)
          c.first = "cell " + std::to_string(p[0]) + "," + std::to_string(p[1]) + " value " +
                    std::to_string(u) + " exact distance " + std::to_string(static_cast<double>(d));
      }
    }
    const long double t = static_cast<long double>(z) - 8.0L;
    const long double d3 = std::sqrt(std::pow(static_cast<long double>(x[0]) - 8.0L, 2) +
                                     std::pow(static_cast<long double>(x[1]) - 8.0L, 2) + t * t) -
                           5.0L;
    if (std::fabs(d3) > 2 * delta + 3 * sigma3) {
      ++c.far;
      if (std::abs(u) != k.quant.m) ++c.far_unsaturated;
    }
  });
  return c;
}

TEST(Slice, BallLayersAreCorrectForTheExactDiscCellByCell) {
  for (int res : {4, 8, 16}) {
    const Cdr<3> cdr = ball_cdr(res);
    const double sigma = 1.0 / res;
    for (double z : {8.0 + 0.5 * sigma, 8.0, 8.37, 3.2, 5.05, 12.9, 12.99, 2.7, 0.3, 15.9}) {
      SCOPED_TRACE("res " + std::to_string(res) + " z " + std::to_string(z));
      const Cdr<2> k = slice(cdr, 2, z);
      EXPECT_EQ(k.frame, slice_frame(cdr.frame, 2));
      EXPECT_EQ(k.quant, cdr.quant);
      EXPECT_EQ(k.surround, cdr.quant.m);
      const ClaimCount c = check_ball_layer(k, z, cdr.quant.delta(), sigma);
      EXPECT_EQ(c.violated, 0u) << c.first;
      EXPECT_GT(c.checked, 0u);
      EXPECT_EQ(c.far_unsaturated, 0u) << "of " << c.far << " far cells";
      // The library's own check, on a disc whose radius is an interval holding the exact one.
      const double rho = static_cast<double>(disc_radius(z));
      if (rho > 0.1) {
        std::ostringstream scene;
        scene.precision(17);
        scene << R"({"dimension": 2, "shape": {"ball": {"center": [8, 8], "radius": [)"
              << std::nextafter(rho, 0.0) << ", " << std::nextafter(rho, 100.0) << "]}}}";
        const Scene<2> disc = parse_scene_as<2>(scene.str(), "disc");
        const PropertyReport r = check_correct<2>(k, disc.shape);
        EXPECT_EQ(r.violated, 0u);
      }
      const PropertyReport consistent = check_consistent<2>(k);
      EXPECT_EQ(consistent.violated, 0u);
    }
  }
}

TEST(Slice, EveryAxisGivesTheSameDiscOfTheBall) {
  const Cdr<3> cdr = ball_cdr(8);
  for (int axis = 0; axis < 3; ++axis) {
    const Cdr<2> k = slice(cdr, axis, 9.3);
    const ClaimCount c = check_ball_layer(k, 9.3, cdr.quant.delta(), 1.0 / 8);
    EXPECT_EQ(c.violated, 0u) << "axis " << axis << ": " << c.first;
    EXPECT_EQ(c.far_unsaturated, 0u) << "axis " << axis;
  }
  // The ball is symmetric and the frame cubic: the three sections are the same image.
  EXPECT_EQ(slice(cdr, 0, 9.3), slice(cdr, 2, 9.3));
  EXPECT_EQ(slice(cdr, 1, 9.3), slice(cdr, 2, 9.3));
}

TEST(Slice, ShortcutsAndThreadsDoNotChangeTheResult) {
  const Cdr<3> cdr = ball_cdr(16);
  for (double z : {8.0, 8.37, 12.95}) {
    SliceOptions plain;
    plain.prune = false;
    plain.exec.threads = 1;
    SliceOptions fast;
    fast.exec.threads = 2;
    EXPECT_EQ(slice(cdr, 2, z, plain), slice(cdr, 2, z, fast)) << "z " << z;
  }
}

TEST(Slice, FinerInPlaneFramesAndOtherQuantisationsAreCorrect) {
  const Cdr<3> cdr = ball_cdr(8);
  for (double sigma2 : {1.0 / 16, 1.0 / 24, 0.1}) {
    const Frame<2> f = slice_frame(cdr.frame, 2, sigma2);
    for (const Quant& q : {cdr.quant, Quant::from_delta(0.25, 6), Quant::from_delta(0.1, 8)}) {
      const Cdr<2> k = slice(cdr, 2, 8.41, f, q);
      EXPECT_EQ(k.frame, f);
      const ClaimCount c = check_ball_layer(k, 8.41, 2 * q.delta() + cdr.quant.delta(), 1.0 / 8);
      EXPECT_EQ(c.violated, 0u) << "sigma " << sigma2 << ": " << c.first;
      EXPECT_GT(c.checked, 0u);
    }
  }
}

TEST(Slice, ContourPointsLieWithinTheirBoundOfTheExactCircle) {
  for (int res : {8, 16}) {
    const Cdr<3> cdr = ball_cdr(res);
    SliceLayersOptions o;
    o.start = 3.1;
    std::vector<Layer> layers = slice_layers(cdr, 0.7, o);
    ASSERT_FALSE(layers.empty());
    std::size_t points = 0;
    for (const Layer& l : layers) {
      SCOPED_TRACE("res " + std::to_string(res) + " z " + std::to_string(l.z));
      if (std::fabs(l.z - 8.0) >= 5.0) {
        EXPECT_TRUE(l.contours.empty());
        continue;
      }
      ASSERT_EQ(l.contours.size(), 1u);
      const Contour& c = l.contours[0];
      EXPECT_FALSE(c.hole);
      EXPECT_GT(c.area, 0.0);
      EXPECT_EQ(c.depth, 0);
      EXPECT_EQ(c.parent, -1);
      EXPECT_EQ(l.outer, 1);
      EXPECT_EQ(l.holes, 0);
      ASSERT_EQ(c.edge_bound.size(), c.points.size());
      const std::size_t n = c.points.size();
      for (std::size_t i = 0; i < n; ++i) {
        const Vec<2>& a = c.points[i];
        const Vec<2>& b = c.points[(i + 1) % n];
        for (double t : {0.0, 0.25, 0.5, 0.75}) {
          const Vec<2> p{{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])}};
          const long double d = std::fabs(disc_distance(p, l.z));
          ASSERT_LE(d, static_cast<long double>(c.edge_bound[i]) + 1e-12L)
              << "edge " << i << " t " << t;
          ++points;
        }
        const long double d = std::fabs(disc_distance(a, l.z));
        EXPECT_LE(d, static_cast<long double>(contour_point_bound(l.section, a)) + 1e-12L);
        EXPECT_LE(c.edge_bound[i], c.bound);
      }
      EXPECT_EQ(l.bound, c.bound);
      // The bound is honest but not vacuous: a few cells at most.
      EXPECT_LT(c.bound, 4.0 / res);
    }
    EXPECT_GT(points, 100u);
  }
}

TEST(Slice, LayerAreaConvergesToTheDiscArea) {
  const double z = 8.3;
  const double exact = std::numbers::pi * (25.0 - 0.3 * 0.3);
  std::vector<double> error;
  for (int res : {4, 8, 16, 32}) {
    SliceLayersOptions o;
    o.start = z - 0.05;
    o.keep_sections = false;
    const Cdr<3> cdr = ball_cdr(res);
    const std::vector<Layer> layers = slice_layers(cdr, 0.1, o);
    ASSERT_FALSE(layers.empty());
    EXPECT_DOUBLE_EQ(layers[0].z, z);
    error.push_back(std::fabs(layers[0].area - exact));
  }
  for (std::size_t i = 1; i < error.size(); ++i)
    EXPECT_LT(error[i], error[i - 1]) << "1/sigma " << (4 << i);
  EXPECT_LT(error.back(), 0.25 * error.front());
}

constexpr const char* kTorus =
    R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
        "shape": {"torus": {"center": [8, 8, 8], "axis": [0, 0, 1], "major": 4, "minor": 1.5}}})";

TEST(Slice, ATorusCutThroughItsHoleGivesOneOuterAndOneHole) {
  const double sigma = 1.0 / 8;
  const Cdr<3> cdr = scene_cdr(kTorus, sigma, "torus");
  SliceLayersOptions o;
  o.start = 8.0 - 1.2;
  std::vector<Layer> layers = slice_layers(cdr, 0.3, o);
  std::size_t middle = 0;
  for (const Layer& l : layers) {
    if (l.z > 8.0 + 1.2) break;
    ++middle;
    SCOPED_TRACE("z " + std::to_string(l.z));
    ASSERT_EQ(l.contours.size(), 2u);
    EXPECT_EQ(l.outer, 1);
    EXPECT_EQ(l.holes, 1);
    const int outer = l.contours[0].hole ? 1 : 0, hole = 1 - outer;
    EXPECT_GT(l.contours[outer].area, 0.0);
    EXPECT_LT(l.contours[hole].area, 0.0);
    EXPECT_EQ(l.contours[outer].depth, 0);
    EXPECT_EQ(l.contours[hole].depth, 1);
    EXPECT_EQ(l.contours[hole].parent, outer);
    // Every contour point within its bound of the exact annulus' circles.
    const double w = std::sqrt(1.5 * 1.5 - (l.z - 8.0) * (l.z - 8.0));
    for (int which : {outer, hole}) {
      const Contour& c = l.contours[static_cast<std::size_t>(which)];
      const double r = which == outer ? 4.0 + w : 4.0 - w;
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        const double d = std::fabs(std::hypot(c.points[i][0] - 8.0, c.points[i][1] - 8.0) - r);
        EXPECT_LE(d, c.edge_bound[i] + 1e-12);
      }
    }
    const double exact = std::numbers::pi * ((4 + w) * (4 + w) - (4 - w) * (4 - w));
    EXPECT_NEAR(l.area, exact, 0.02 * exact);
  }
  EXPECT_GE(middle, 8u);
}

/// The innermost contour of a layer around x (by |area|), or −1.
int innermost(const Layer& l, const Vec<2>& x) {
  int best = -1;
  for (std::size_t i = 0; i < l.contours.size(); ++i) {
    const auto& poly = l.contours[i].points;
    bool in = false;
    for (std::size_t a = 0, n = poly.size(), b = n - 1; a < n; b = a++) {
      if ((poly[a][1] > x[1]) != (poly[b][1] > x[1])) {
        const double t = (x[1] - poly[a][1]) / (poly[b][1] - poly[a][1]);
        if (x[0] < poly[a][0] + t * (poly[b][0] - poly[a][0])) in = !in;
      }
    }
    if (in && (best < 0 || std::fabs(l.contours[i].area) <
                               std::fabs(l.contours[static_cast<std::size_t>(best)].area)))
      best = static_cast<int>(i);
  }
  return best;
}

TEST(Slice, TheBracketsBoltHolesAreHolesAtEveryLayerThroughThem) {
  std::ifstream in(std::string(CEDAR_SOURCE_DIR) + "/examples/bracket.json");
  std::stringstream text;
  text << in.rdbuf();
  const Cdr<3> cdr = scene_cdr(text.str(), 0.25, "bracket");
  std::vector<Layer> layers = slice_layers(cdr, 0.2);
  std::size_t through = 0;
  for (const Layer& l : layers) {
    SCOPED_TRACE("z " + std::to_string(l.z));
    for (const Contour& c : l.contours) EXPECT_EQ(c.hole, c.depth % 2 == 1);
    if (l.z < 1.8 || l.z > 4.2) continue;  // the plate: z in [1.5, 4.5]
    ++through;
    for (const Vec<2>& bolt : {Vec<2>{{8.0, 12.0}}, Vec<2>{{32.0, 12.0}}}) {
      const int c = innermost(l, bolt);
      ASSERT_GE(c, 0);
      EXPECT_TRUE(l.contours[static_cast<std::size_t>(c)].hole);
      EXPECT_EQ(l.contours[static_cast<std::size_t>(c)].depth, 1);
    }
  }
  EXPECT_GE(through, 10u);
}

// ---- random CSG scenes ---------------------------------------------------------------------

long double cross(const Vec<2>& o, const Vec<2>& a, const Vec<2>& b) {
  return (static_cast<long double>(a[0]) - o[0]) * (static_cast<long double>(b[1]) - o[1]) -
         (static_cast<long double>(a[1]) - o[1]) * (static_cast<long double>(b[0]) - o[0]);
}

/// Pairs of edges of a layer that cross or touch (other than neighbours sharing a vertex).
std::size_t intersecting_edges(const Layer& l) {
  struct Edge {
    Vec<2> a, b;
    std::size_t contour, index, count;
  };
  std::vector<Edge> edges;
  for (std::size_t c = 0; c < l.contours.size(); ++c) {
    const auto& p = l.contours[c].points;
    for (std::size_t i = 0; i < p.size(); ++i)
      edges.push_back(Edge{p[i], p[(i + 1) % p.size()], c, i, p.size()});
  }
  std::size_t bad = 0;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    for (std::size_t j = i + 1; j < edges.size(); ++j) {
      const Edge& e = edges[i];
      const Edge& f = edges[j];
      if (std::max(e.a[0], e.b[0]) < std::min(f.a[0], f.b[0]) ||
          std::max(f.a[0], f.b[0]) < std::min(e.a[0], e.b[0]) ||
          std::max(e.a[1], e.b[1]) < std::min(f.a[1], f.b[1]) ||
          std::max(f.a[1], f.b[1]) < std::min(e.a[1], e.b[1]))
        continue;
      if (e.contour == f.contour &&
          (f.index == (e.index + 1) % e.count || e.index == (f.index + 1) % e.count))
        continue;  // neighbours share a vertex
      const long double d1 = cross(e.a, e.b, f.a), d2 = cross(e.a, e.b, f.b);
      const long double d3 = cross(f.a, f.b, e.a), d4 = cross(f.a, f.b, e.b);
      if (((d1 <= 0 && d2 >= 0) || (d1 >= 0 && d2 <= 0)) &&
          ((d3 <= 0 && d4 >= 0) || (d3 >= 0 && d4 <= 0)))
        ++bad;
    }
  }
  return bad;
}

TEST(Slice, RandomCsgScenesGiveClosedSimpleContoursNestedAsTheExactSection) {
  std::mt19937_64 rng = rng_for(16);
  const std::size_t scenes = cases(5, 30);
  std::size_t layers_checked = 0, contours_checked = 0, claims_checked = 0;
  for (std::size_t s = 0; s < scenes; ++s) {
    nlohmann::json scene = rasterizable_csg_scene<3>(rng);
    scene.erase("domain");  // the frame around the shape, padded (cedar::frame_for)
    SCOPED_TRACE(seed_note() + " scene " + std::to_string(s) + ": " + scene.dump());
    const double sigma = 0.25;
    const Cdr<3> cdr = scene_cdr(scene.dump(), sigma, "csg");
    const oracle::Oracle exact(scene["shape"], 3);
    const int axis = static_cast<int>(rng() % 3);
    const auto plane = slice_plane_axes(axis);
    const double lo = cdr.frame.origin[axis];
    const double extent = cdr.frame.sigma * static_cast<double>(cdr.frame.size[axis]);
    SliceLayersOptions o;
    o.axis = axis;
    o.start = lo + std::uniform_real_distribution<double>(0.0, 0.5)(rng);
    const std::vector<Layer> layers = slice_layers(cdr, extent / 7.0, o);
    for (const Layer& l : layers) {
      SCOPED_TRACE("axis " + std::to_string(axis) + " z " + std::to_string(l.z));
      ++layers_checked;
      const auto point3 = [&](const Vec<2>& x) {
        std::vector<double> p(3);
        p[static_cast<std::size_t>(plane[0])] = x[0];
        p[static_cast<std::size_t>(plane[1])] = x[1];
        p[static_cast<std::size_t>(axis)] = l.z;
        return p;
      };
      // Claims against the exact membership: the centre and 8 points inside each claimed disc.
      for_each_cell<2>(l.section.frame, 0, [&](const Index<2>& p) {
        const std::int32_t u = l.section.value(p);
        if (u == 0) return;
        const Vec<2> c = l.section.frame.centre_point(p);
        const double r = 0.95 * l.section.quant.rad(u).lo;
        for (int k = -1; k < 8; ++k) {
          const double a = k * std::numbers::pi / 4;
          const Vec<2> x = k < 0 ? c : Vec<2>{{c[0] + r * std::cos(a), c[1] + r * std::sin(a)}};
          const int m = exact.membership(point3(x));
          ASSERT_NE(m, u < 0 ? 1 : -1) << "cell " << p[0] << "," << p[1] << " value " << u;
        }
        ++claims_checked;
      });
      // Closed (contours() refuses open chains), simple, nested by orientation.
      EXPECT_EQ(intersecting_edges(l), 0u);
      for (std::size_t i = 0; i < l.contours.size(); ++i) {
        const Contour& c = l.contours[i];
        EXPECT_GE(c.points.size(), 3u);
        // Outer boundaries at even depth, holes at odd depth; the other way round when the
        // surround is interior (the shape is a hole in all of space).
        EXPECT_EQ(c.hole, (c.depth % 2 == 1) != (l.section.surround < 0));
        if (c.parent >= 0) {
          EXPECT_EQ(l.contours[static_cast<std::size_t>(c.parent)].depth, c.depth - 1);
          EXPECT_NE(l.contours[static_cast<std::size_t>(c.parent)].hole, c.hole);
        }
      }
      // The region just inside each contour has the exact sign its orientation says: find a
      // certified cell whose innermost contour is this one.
      std::vector<int> seen(l.contours.size(), 0);
      for_each_cell<2>(l.section.frame, 0, [&](const Index<2>& p) {
        const std::int32_t u = l.section.value(p);
        if (u == 0) return;
        const Vec<2> x = l.section.frame.centre_point(p);
        const int c = innermost(l, x);
        if (c < 0) {
          // Outside every contour: the surround's side (exterior, or interior for a hole in all
          // of space).
          ASSERT_GT(u * l.section.surround, 0) << "a certified cell outside every contour";
          return;
        }
        if (seen[static_cast<std::size_t>(c)]) return;
        const int m = exact.membership(point3(x));
        if (m == 0) return;
        seen[static_cast<std::size_t>(c)] = 1;
        EXPECT_EQ(m, l.contours[static_cast<std::size_t>(c)].hole ? 1 : -1)
            << "contour " << c << " at " << x[0] << "," << x[1];
      });
      for (int v : seen) contours_checked += static_cast<std::size_t>(v);
    }
  }
  EXPECT_GT(layers_checked, 4 * scenes);
  EXPECT_GT(contours_checked, scenes);
  EXPECT_GT(claims_checked, 1000u);
}

// ---- masks ------------------------------------------------------------------------------------

TEST(Slice, PngMasksAgreeWithTheExactDiscAndReadBack) {
  const Cdr<3> cdr = ball_cdr(8);
  SliceLayersOptions o;
  o.start = 7.0;
  std::vector<Layer> layers = slice_layers(cdr, 1.5, o);
  ASSERT_GE(layers.size(), 2u);
  TempDir dir("slice_mask");
  for (const Layer& l : layers) {
    for (bool uncertain : {false, true}) {
      for (double pixel : {0.0, 0.05}) {
        MaskOptions mo;
        mo.uncertain = uncertain;
        mo.pixel = pixel;
        const RgbImage image = layer_mask(l, mo);
        const double p = pixel > 0 ? pixel : 1.0 / 8;
        EXPECT_EQ(image.width, static_cast<int>(std::ceil(16.0 / p - 1e-9)));
        const std::string path = dir.file("mask.png");
        write_png(path, image);
        const RgbImage back = read_png(path);
        ASSERT_EQ(back.width, image.width);
        ASSERT_EQ(back.height, image.height);
        std::size_t grey = 0, white = 0;
        for (int r = 0; r < back.height; ++r) {
          for (int c = 0; c < back.width; ++c) {
            const std::uint8_t v = back.at(c, r)[0];
            const Vec<2> x{{p * (c + 0.5), p * (back.height - r - 0.5)}};
            const long double d = disc_distance(x, l.z);
            if (v == 128) {
              ++grey;
              ASSERT_TRUE(uncertain);
              ASSERT_LE(std::fabs(d), l.bound + 1e-9);
            } else if (v == 255) {
              ++white;
              // Certified or decided by a contour within its bound.
              ASSERT_LE(d, uncertain ? 0.0L : static_cast<long double>(l.bound));
            } else {
              ASSERT_EQ(v, 0);
              ASSERT_GE(d, uncertain ? 0.0L : -static_cast<long double>(l.bound));
            }
          }
        }
        if (!uncertain) {
          EXPECT_EQ(grey, 0u);
        }
        const double area = white * p * p;
        const double exact =
            std::numbers::pi * static_cast<double>(disc_radius(l.z) * disc_radius(l.z));
        EXPECT_NEAR(area, exact, 0.05 * exact);
      }
    }
  }
}

// ---- bad input --------------------------------------------------------------------------------

TEST(Slice, BadInputIsRefusedWithClearErrors) {
  const Cdr<3> cdr = ball_cdr(4);
  const auto message = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { slice(cdr, 3, 8.0); }).find("axis must be 0, 1 or 2"), std::string::npos);
  EXPECT_NE(message([&] { slice(cdr, -1, 8.0); }).find("axis"), std::string::npos);
  EXPECT_NE(message([&] { slice(cdr, 2, std::nan("")); }).find("finite"), std::string::npos);
  Frame<2> small = slice_frame(cdr.frame, 2);
  small.size[0] -= 4;
  EXPECT_NE(message([&] { slice(cdr, 2, 8.0, small, cdr.quant); }).find("cross-section"),
            std::string::npos);
  EXPECT_NE(message([&] { layer_heights(cdr.frame, 2, 0.0, std::nan("")); }).find("> 0"),
            std::string::npos);
  EXPECT_NE(message([&] { layer_heights(cdr.frame, 2, -1.0, std::nan("")); }).find("> 0"),
            std::string::npos);
  EXPECT_NE(message([&] { layer_heights(cdr.frame, 2, 17.0, std::nan("")); }).find("larger than"),
            std::string::npos);
  EXPECT_NE(message([&] { layer_heights(cdr.frame, 2, 1.0, 16.0); }).find("no layer"),
            std::string::npos);
  EXPECT_NE(message([&] { layer_heights(cdr.frame, 5, 1.0, 0.0); }).find("axis"),
            std::string::npos);
  EXPECT_NE(message([&] { slice_frame(cdr.frame, 2, -0.5); }).find("sigma"), std::string::npos);
  // Heights: Z0 + (i + ½)H below the top.
  const std::vector<double> h = layer_heights(cdr.frame, 2, 5.0, std::nan(""));
  ASSERT_EQ(h.size(), 3u);
  EXPECT_EQ(h[0], 2.5);
  EXPECT_EQ(h[2], 12.5);
  EXPECT_EQ(layer_heights(cdr.frame, 2, 5.0, 1.0).size(), 3u);  // 3.5, 8.5, 13.5
  EXPECT_EQ(layer_heights(cdr.frame, 2, 5.0, 4.0).size(), 2u);  // 6.5, 11.5 (16.5 is not)
}

}  // namespace
}  // namespace cedar::test
