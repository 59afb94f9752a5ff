// docs/mesh_import.md, SPEC §4 and §3.1 for meshes: every claim of to_cdr / to_tir / to_bir on
// a mesh checked cell by cell against the exact oracle (tests/oracles/mesh_oracle.hpp: GMP
// rationals, exact winding numbers by a ray in a random direction): ≥ 200 seeded random closed
// meshes under CEDAR_TEST_FULL=1 (ctest -L long), fewer by default; nested and overlapping solids;
// duplicated opposite triangles; open meshes refused or thickened; the same bytes for any thread
// count.

#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include "cedar/mesh_extract.hpp"
#include "cedar/mesh_import.hpp"
#include "cedar/scene.hpp"
#include "mesh_import/mesh_fixtures.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

using oracle::Q;

struct Report {
  std::size_t checked = 0, violated = 0, loose = 0, zero = 0, far_zero = 0;
  std::string first;
  void fail(const std::string& what) {
    if (violated++ == 0) first = what;
  }
};

// SPEC §3.1 claims of a CDR of a closed mesh, and its tightness: a non-zero u claims the centre's
// side and d ≥ γ(|u| − ½); |u| < m must not be raisable (d < γ(|u| + ½), up to 1e-9 γ of
// rounding slack); in particular every centre farther than γ/2 (+ slack) gets a non-zero value.
Report check_cdr(const Cdr<3>& cdr, const oracle::ExactMesh& exact) {
  Report r;
  const Q gamma(cdr.quant.gamma);
  for_each_cell_and_ring(cdr.frame, [&](const Index<3>& p) {
    const std::int32_t u = cdr.value(p);
    const oracle::QPoint c = exact_centre(cdr.frame, p);
    const oracle::DPoint a = approx(c);
    ++r.checked;
    const std::int32_t mag = u < 0 ? -u : u;
    if (u != 0) {
      const std::optional<int> w = exact.winding_number(c, a);
      if (!w) return r.fail(where(p, u) + ": the centre lies on the mesh");
      if ((*w != 0) != (u < 0))
        return r.fail(where(p, u) + ": wrong sign (winding number " + std::to_string(*w) + ")");
      const Q rad = gamma * (Q(mag) - Q(1, 2));
      if (!exact.distance2_at_least(c, a, rad * rad, rad.get_d()))
        return r.fail(where(p, u) + ": the mesh is closer than rad(u)");
    } else {
      ++r.zero;
    }
    if (mag < cdr.quant.m) {
      const Q next = gamma * (Q(mag) + Q(1, 2) + Q(1, 1000000000));
      if (exact.distance2_at_least(c, a, next * next, next.get_d())) {
        ++r.loose;
        if (u == 0) ++r.far_zero;
      }
    }
  });
  return r;
}

// TIR of a closed mesh: a ±1 cell's closed box misses every triangle — decided exactly, faces
// and edges included (a triangle can cross a face or poke into the box without covering a
// corner or the centre) — and its centre is on the claimed side (then so is the whole box: the
// winding number is constant off the triangles). BIR: 1 exactly at the centres of non-zero
// winding number (centres on the mesh excepted).
Report check_tir(const Tir<3>& tir, const oracle::ExactMesh& exact) {
  Report r;
  const Frame<3>& f = tir.frame;
  for_each_cell_and_ring(f, [&](const Index<3>& p) {
    const std::int32_t u = tir.value(p);
    ++r.checked;
    if (u == 0) return void(++r.zero);
    const oracle::QPoint c = exact_centre(f, p);
    const Q h = Q(f.sigma) * Q(1, 2);
    const oracle::QPoint lo{c.x - h, c.y - h, c.z - h}, hi{c.x + h, c.y + h, c.z + h};
    if (exact.box_meets(lo, hi, approx(lo), approx(hi)))
      return r.fail(where(p, u) + ": the mesh meets the closed cell");
    const std::optional<int> w = exact.winding_number(c, approx(c));
    if (!w) return r.fail(where(p, u) + ": the centre lies on the mesh");
    if ((*w != 0) != (u < 0)) return r.fail(where(p, u) + ": the cell is on the other side");
  });
  return r;
}

Report check_bir(const Bir<3>& bir, const oracle::ExactMesh& exact) {
  Report r;
  for_each_cell_and_ring(bir.frame, [&](const Index<3>& p) {
    const oracle::QPoint c = exact_centre(bir.frame, p);
    const std::optional<int> w = exact.winding_number(c, approx(c));
    ++r.checked;
    if (!w) return;  // on the mesh: either value
    if ((*w != 0) != (bir.value(p) == 1)) r.fail(where(p, bir.value(p)) + ": wrong side");
  });
  return r;
}

TEST(MeshToCdr, RandomClosedMeshesAreCorrectAndTightCellByCell) {
  auto rng = rng_for(1301);
  SCOPED_TRACE(seed_note());
  const std::size_t count = cases(12, 200);
  std::size_t checked = 0, loose = 0, far_zero = 0;
  for (std::size_t k = 0; k < count; ++k) {
    std::string what;
    const Mesh<3> mesh = random_closed_mesh(rng, what);
    const double sigma = std::array{0.15, 0.2, 0.25}[rng() % 3];
    const double delta = sigma * static_cast<double>(1 + rng() % 3);
    const int bits = std::array{3, 4, 8}[rng() % 3];
    const Quant q = Quant::from_delta(delta, bits);
    const Frame<3> frame = frame_for(mesh, sigma, delta);
    ConvertOptions options;
    options.exec.threads = 1 + static_cast<int>(rng() % 2);
    const Cdr<3> cdr = to_cdr(mesh, frame, q, options);
    const oracle::ExactMesh exact(soup(mesh));
    const Report r = check_cdr(cdr, exact);
    ASSERT_EQ(r.violated, 0u) << "mesh " << k << " (" << what << "), sigma " << sigma << " delta "
                              << delta << " bits " << bits << ": " << r.violated
                              << " violations, the first: " << r.first;
    checked += r.checked;
    loose += r.loose;
    far_zero += r.far_zero;
  }
  // Signs are exact and distances tight up to rounding: nothing is lost but ties.
  EXPECT_EQ(far_zero, 0u) << "cells farther than gamma/2 from the mesh left at 0";
  EXPECT_LE(loose * 10000, checked) << loose << " loose cells of " << checked;
  std::printf("[ info ] %zu meshes, %zu claims checked, %zu loose, %zu far cells at 0\n", count,
              checked, loose, far_zero);
}

TEST(MeshToTirBir, RandomClosedMeshesAreCorrectCellByCell) {
  auto rng = rng_for(1302);
  SCOPED_TRACE(seed_note());
  const std::size_t count = cases(6, 60);
  for (std::size_t k = 0; k < count; ++k) {
    std::string what;
    const Mesh<3> mesh = random_closed_mesh(rng, what);
    const double sigma = std::array{0.2, 0.25}[rng() % 2];
    const Frame<3> frame = frame_for(mesh, sigma, 2 * sigma);
    const oracle::ExactMesh exact(soup(mesh));
    const Report t = check_tir(to_tir(mesh, frame), exact);
    ASSERT_EQ(t.violated, 0u) << "mesh " << k << " (" << what << "): " << t.first;
    EXPECT_LT(t.zero * 2, t.checked);  // not a TIR of zeros
    const Report b = check_bir(to_bir(mesh, frame), exact);
    ASSERT_EQ(b.violated, 0u) << "mesh " << k << " (" << what << "): " << b.first;
  }
}

// A thin pillar pokes into cell (0, 0, 0) = [0, 1]³ through the middle of its bottom face: no
// corner and not the centre of that cell is inside the pillar, so a check of those 9 points
// cannot see that the cell's box meets the mesh. to_tir gives it 0; the exact face check passes
// the TIR and catches a +1 planted there.
TEST(MeshToTirBir, TirClaimIsCheckedOnTheCellFacesNotOnlyCorners) {
  const Mesh<3> pillar = box_mesh({0.25, 0.25, -3.0}, {0.5, 0.5, 0.375});
  const Frame<3> frame = Frame<3>::make(1.0, Vec<3>{-4.0, -4.0, -8.0}, Index<3>{{9, 9, 13}});
  const Index<3> cell{4, 4, 8};  // [0, 1]³
  Tir<3> tir = to_tir(pillar, frame);
  const oracle::ExactMesh exact(soup(pillar));
  ASSERT_EQ(check_tir(tir, exact).violated, 0u) << check_tir(tir, exact).first;
  EXPECT_EQ(tir.value(cell), 0);
  // The 9 points a corner check looks at are all outside the pillar.
  for (int k = 0; k < 9; ++k) {
    oracle::QPoint c = exact_centre(frame, cell);
    if (k < 8) {
      c.x += Q((k & 1) ? 1 : -1, 2);
      c.y += Q((k & 2) ? 1 : -1, 2);
      c.z += Q((k & 4) ? 1 : -1, 2);
    }
    EXPECT_EQ(exact.winding_number(c, approx(c)), std::optional<int>(0)) << "point " << k;
  }
  tir.grid.set(cell, 1);
  const Report planted = check_tir(tir, exact);
  EXPECT_EQ(planted.violated, 1u);
  EXPECT_NE(planted.first.find("cell (4, 4, 8) value 1: the mesh meets the closed cell"),
            std::string::npos)
      << planted.first;
}

// The non-zero rule on the cases the issue names, each checked exactly and compared with the
// solid it must be.
TEST(MeshToCdr, NestedOverlappingAndCancellingSolids) {
  const Vec<3> o{0, 0, 0};
  const Mesh<3> hollow = combine(icosphere(2, 1.0, o), reversed(icosphere(2, 0.5, o)));
  const Mesh<3> cubes =
      combine(box_mesh({-1, -1, -1}, {0.5, 0.5, 0.5}), box_mesh({-0.5, -0.5, -0.5}, {1, 1, 1}));
  const Mesh<3> pair = with_opposite_pair(icosphere(1, 1.0, o), 3);
  for (const auto& [name, mesh] :
       {std::pair{"hollow ball", hollow}, std::pair{"overlapping cubes", cubes},
        std::pair{"opposite pair", pair}}) {
    SCOPED_TRACE(name);
    const Quant q = Quant::from_delta(0.4, 8);
    const Frame<3> frame = frame_for(mesh, 0.2, 0.4);
    const Cdr<3> cdr = to_cdr(mesh, frame, q);
    const Report r = check_cdr(cdr, oracle::ExactMesh(soup(mesh)));
    EXPECT_EQ(r.violated, 0u) << r.first;
    EXPECT_EQ(r.far_zero, 0u);
    // The centre of the hollow ball is outside; of the cubes' overlap and the ball, inside.
    const Index<3> centre{(frame.size[0]) / 2, frame.size[1] / 2, frame.size[2] / 2};
    const Vec<3> c = frame.centre_point(centre);
    const bool hollow_case = std::string(name) == "hollow ball";
    ASSERT_LT(c[0] * c[0] + c[1] * c[1] + c[2] * c[2], 0.1);
    if (hollow_case) {
      EXPECT_GT(cdr.value(centre), 0) << name;  // in the cavity: outside
    } else {
      EXPECT_LT(cdr.value(centre), 0) << name;  // in the overlap (w = 2), or the ball (w = 1)
    }
  }
}

TEST(MeshToCdr, SameBytesForAnyThreadCount) {
  auto rng = rng_for(1303);
  const Mesh<3> mesh = icosphere(3, 1.0, {0.1, 0.0, -0.05}, 0.1, &rng);
  const Frame<3> frame = frame_for(mesh, 1.0 / 32, 2.0 / 32);
  const Quant q = Quant::from_delta(2.0 / 32, 8);
  ConvertOptions one, many;
  one.exec.threads = 1;
  many.exec.threads = 7;
  EXPECT_TRUE(to_cdr(mesh, frame, q, one) == to_cdr(mesh, frame, q, many));
  EXPECT_TRUE(to_tir(mesh, frame, one) == to_tir(mesh, frame, many));
  EXPECT_TRUE(to_bir(mesh, frame, one) == to_bir(mesh, frame, many));
}

TEST(MeshInput, OpenMeshesAreRefusedWithTheFirstUnmatchedEdge) {
  Mesh<3> open = box_mesh({0, 0, 0}, {1, 1, 1});
  open.simplices.pop_back();
  const Frame<3> frame = frame_for(open, 0.25, 0.5);
  try {
    (void)to_cdr(open, frame, Quant::from_delta(0.5, 8));
    FAIL() << "an open mesh was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("not closed: 3 unmatched edges"), std::string::npos) << m;
    EXPECT_NE(m.find("the first ("), std::string::npos) << m;
    EXPECT_NE(m.find("--thicken"), std::string::npos) << m;
  }
  const UnmatchedEdges u = unmatched_edges(open);
  EXPECT_EQ(u.count, 3);
  EXPECT_EQ(u.first_triangle, 2);  // (0, 1, 5) holds 1 → 5, the reverse of the removed 5 → 1
  EXPECT_EQ(u.first_from[0], 1.0);
  EXPECT_EQ(u.first_to[2], 1.0);
  // Multiplicity counts: a triangle added twice in the same orientation opens the mesh.
  Mesh<3> twice = box_mesh({0, 0, 0}, {1, 1, 1});
  twice.simplices.push_back(twice.simplices[0]);
  EXPECT_EQ(unmatched_edges(twice).count, 3);
  EXPECT_EQ(unmatched_edges(box_mesh({0, 0, 0}, {1, 1, 1})).count, 0);
}

// unmatched_edges against a brute-force count: directed edges keyed by their endpoints'
// coordinates (−0 = +0) in a map, the net count |n(a → b) − n(b → a)| of every pair summed, and
// the first triangle in mesh order holding an edge of a pair's excess direction. Random closed
// meshes (with duplicated vertices, zero-area triangles, opposite pairs), then opened or not by
// random edits: triangles removed, duplicated, reversed, or added between existing vertices.
TEST(MeshInput, UnmatchedEdgesAgreeWithABruteForceCountOnRandomEditedMeshes) {
  auto rng = rng_for(1717);
  SCOPED_TRACE(seed_note());
  using Point = std::array<double, 3>;
  const auto point = [](const Vec<3>& v) { return Point{v[0] + 0.0, v[1] + 0.0, v[2] + 0.0}; };
  const std::size_t count = cases(40, 400);
  for (std::size_t k = 0; k < count; ++k) {
    std::string what;
    Mesh<3> m = random_closed_mesh(rng, what);
    const int edits = static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t t = rng() % m.simplices.size();
      switch (rng() % 4) {
        case 0:
          m.simplices.erase(m.simplices.begin() + static_cast<std::ptrdiff_t>(t));
          break;
        case 1:
          m.simplices.push_back(m.simplices[t]);
          break;
        case 2:
          std::swap(m.simplices[t][1], m.simplices[t][2]);
          break;
        default:
          m.simplices.push_back({static_cast<std::uint32_t>(rng() % m.vertices.size()),
                                 static_cast<std::uint32_t>(rng() % m.vertices.size()),
                                 static_cast<std::uint32_t>(rng() % m.vertices.size())});
      }
    }
    std::map<std::pair<Point, Point>, std::int64_t> directed;
    for (const auto& s : m.simplices)
      for (int j = 0; j < 3; ++j) {
        const Point a = point(m.vertices[s[static_cast<std::size_t>(j)]]);
        const Point b = point(m.vertices[s[static_cast<std::size_t>((j + 1) % 3)]]);
        if (a != b) ++directed[{a, b}];
      }
    const auto excess = [&](const Point& a, const Point& b) {
      const auto f = directed.find({a, b});
      const auto r = directed.find({b, a});
      return (f == directed.end() ? 0 : f->second) - (r == directed.end() ? 0 : r->second);
    };
    std::int64_t expected = 0;
    for (const auto& [ab, n] : directed)
      if (ab.first < ab.second || directed.find({ab.second, ab.first}) == directed.end()) {
        const std::int64_t d = excess(ab.first, ab.second);
        expected += d < 0 ? -d : d;
      }
    std::int64_t first = -1;
    for (std::size_t t = 0; t < m.simplices.size() && first < 0; ++t)
      for (int j = 0; j < 3 && first < 0; ++j) {
        const auto& s = m.simplices[t];
        const Point a = point(m.vertices[s[static_cast<std::size_t>(j)]]);
        const Point b = point(m.vertices[s[static_cast<std::size_t>((j + 1) % 3)]]);
        if (a != b && excess(a, b) > 0) first = static_cast<std::int64_t>(t);
      }
    const UnmatchedEdges u = unmatched_edges(m);
    ASSERT_EQ(u.count, expected) << "mesh " << k << " (" << what << "), " << edits << " edits";
    if (expected > 0) {
      ASSERT_EQ(u.first_triangle, first) << "mesh " << k << " (" << what << ")";
      const auto& s = m.simplices[static_cast<std::size_t>(first)];
      bool found = false;
      for (int j = 0; j < 3; ++j)
        found = found ||
                (point(u.first_from) == point(m.vertices[s[static_cast<std::size_t>(j)]]) &&
                 point(u.first_to) == point(m.vertices[s[static_cast<std::size_t>((j + 1) % 3)]]) &&
                 excess(point(u.first_from), point(u.first_to)) > 0);
      EXPECT_TRUE(found) << "mesh " << k
                         << ": the first edge is not an excess edge of its triangle";
    }
  }
}

TEST(MeshInput, NonFiniteEmptyAndOutOfRangeAreRefused) {
  Mesh<3> m = box_mesh({0, 0, 0}, {1, 1, 1});
  const Frame<3> frame = frame_for(m, 0.25, 0.5);
  Mesh<3> nan = m;
  nan.vertices[3][1] = std::nan("");
  EXPECT_THROW(check_mesh_input(nan, "a.stl", true), Error);
  try {
    check_mesh_input(nan, "a.stl", true);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a.stl: vertex 3: coordinate 1 is nan"), std::string::npos)
        << e.what();
  }
  Mesh<3> empty;
  EXPECT_THROW((void)to_cdr(empty, frame, Quant::from_delta(0.5, 8)), Error);
  Mesh<3> bad = m;
  bad.simplices[0][2] = 99;
  EXPECT_THROW((void)to_tir(bad, frame), Error);
  // A domain too small for the surround's claim.
  const Frame<3> tight = Frame<3>::make(0.25, {0, 0, 0}, {4, 4, 4});
  EXPECT_THROW((void)to_cdr(m, tight, Quant::from_delta(0.5, 8)), Error);
}

// --thicken T: the solid {x : d(x, S) ≤ T} around an open surface. Outside, d − T ≥ rad(u); inside,
// d ≤ T − rad(u); checked exactly.
TEST(MeshToCdr, ThickenedOpenSurfacesAreCorrect) {
  auto rng = rng_for(1304);
  SCOPED_TRACE(seed_note());
  for (std::size_t k = 0; k < cases(4, 40); ++k) {
    Mesh<3> cap = icosphere(1, 0.8, {0, 0, 0}, 0.2, &rng);
    // Keep the triangles above a random plane: an open cap (or a soup of pieces).
    const double h = dyadic(std::uniform_real_distribution<double>(-0.5, 0.5)(rng));
    Mesh<3> open = cap;
    open.simplices.clear();
    for (const auto& s : cap.simplices)
      if (cap.vertices[s[0]][2] > h) open.simplices.push_back(s);
    if (open.simplices.empty()) continue;
    const double T = std::array{0.05, 0.2, 0.5}[rng() % 3];
    const double sigma = 0.125, delta = 0.25;
    const Quant q = Quant::from_delta(delta, 8);
    const MeshSolid solid{T};
    const Frame<3> frame = frame_for(open, sigma, delta, solid);
    const Cdr<3> cdr = to_cdr(open, frame, q, {}, solid);
    const oracle::ExactMesh exact(soup(open));
    Report r;
    std::size_t inside = 0;
    for_each_cell_and_ring(frame, [&](const Index<3>& p) {
      const std::int32_t u = cdr.value(p);
      if (u == 0) return;
      const oracle::QPoint c = exact_centre(frame, p);
      const oracle::DPoint a = approx(c);
      const std::int32_t mag = u < 0 ? -u : u;
      const Q rad = Q(q.gamma) * (Q(mag) - Q(1, 2));
      ++r.checked;
      if (u > 0) {
        const Q need = Q(T) + rad;
        if (!exact.distance2_at_least(c, a, need * need, need.get_d()))
          r.fail(where(p, u) + ": closer than T + rad(u)");
      } else {
        ++inside;
        const Q depth = Q(T) - rad;
        if (depth < 0 || !exact.distance2_at_most(c, a, depth * depth, depth.get_d()))
          r.fail(where(p, u) + ": not T - rad(u) deep");
      }
    });
    ASSERT_EQ(r.violated, 0u) << "T " << T << ": " << r.first;
    if (T >= 0.2) {
      EXPECT_GT(inside, 0u);
    }
  }
}

// The round trip of the issue: ball.json → CDR → mesh → CDR of the mesh. The extracted mesh lies
// within a cell of the ball's boundary (marching simplices interpolate between centres σ apart:
// the deviation is below σ), so wherever the first CDR certifies |d| > 2σ the second must agree in
// sign, and be non-zero.
TEST(MeshToCdr, RoundTripThroughTheExtractedMeshAgreesInSign) {
  const Scene<3> scene = parse_scene_as<3>(
      R"({"dimension": 3, "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})", "ball");
  for (const double sigma : {0.5, 0.25}) {
    const Quant q = Quant::from_delta(4 * sigma, 8);  // claims up to 4σ, compared beyond 2σ
    const Frame<3> frame = frame_for<3>(scene, sigma, q);
    const Cdr<3> first = to_cdr<3>(scene.shape, frame, q);
    const Mesh<3> mesh = to_mesh(first);
    ASSERT_EQ(unmatched_edges(mesh).count, 0);
    const Cdr<3> second = to_cdr(mesh, frame, q);
    std::int64_t compared = 0, disagree = 0;
    const double limit = 2 * sigma;
    for (std::int64_t z = 0; z < frame.size[2]; ++z)
      for (std::int64_t y = 0; y < frame.size[1]; ++y)
        for (std::int64_t x = 0; x < frame.size[0]; ++x) {
          const std::int32_t u = first.value({x, y, z});
          if (!(q.rad(u).lo > limit)) continue;
          ++compared;
          const std::int32_t v = second.value({x, y, z});
          if (v == 0 || (v < 0) != (u < 0)) ++disagree;
        }
    EXPECT_GT(compared, 0);
    EXPECT_EQ(disagree, 0) << "sigma " << sigma << ": " << disagree << " of " << compared;
  }
}

}  // namespace
}  // namespace cedar::test
