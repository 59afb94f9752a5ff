// SPEC §7: check_mesh on hand-made meshes. Closed convex surfaces (tetrahedron, cube,
// octahedron), a 2-D square and the boundary of a 4-simplex pass with the right measure, volume
// and Euler characteristic; and every check fails when it must: a removed simplex (open), a
// flipped one (misoriented), a duplicated one, a pinched vertex (non-manifold), a zero-area
// triangle (degenerate), two intersecting closed surfaces (self-intersection), inward
// orientation (volume < 0). The meshes are oriented here by an independent determinant, not by
// the library.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <string>

#include <tbb/task_arena.h>
#include <utility>
#include <vector>

#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "mesh/simplex_geometry.hpp"
#include "mesh/vertex_link.hpp"
#include "support/test_support.hpp"

namespace cedar::test {
namespace {

/// det of an n×n matrix by Gaussian elimination with partial pivoting.
double det(std::vector<std::vector<double>> a) {
  const std::size_t n = a.size();
  double d = 1;
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t p = k;
    for (std::size_t r = k + 1; r < n; ++r)
      if (std::abs(a[r][k]) > std::abs(a[p][k])) p = r;
    if (a[p][k] == 0) return 0;
    if (p != k) {
      std::swap(a[p], a[k]);
      d = -d;
    }
    d *= a[k][k];
    for (std::size_t r = k + 1; r < n; ++r) {
      const double f = a[r][k] / a[k][k];
      for (std::size_t c = k; c < n; ++c) a[r][c] -= f * a[k][c];
    }
  }
  return d;
}

/// Orients every simplex of a mesh of a convex body outward from `inside`: det[v₀ − inside,
/// v₁ − v₀, …] > 0 (mesh.hpp: det[N, v₁ − v₀, …] > 0 with N·(v₀ − inside) > 0).
template <int n>
void orient_outward(Mesh<n>& mesh, const Vec<n>& inside) {
  for (auto& s : mesh.simplices) {
    std::vector<std::vector<double>> a(n, std::vector<double>(n));
    for (int i = 0; i < n; ++i) {
      a[static_cast<std::size_t>(i)][0] = mesh.vertices[s[0]][i] - inside[i];
      for (int j = 1; j < n; ++j)
        a[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
            mesh.vertices[s[static_cast<std::size_t>(j)]][i] - mesh.vertices[s[0]][i];
    }
    if (det(a) < 0) std::swap(s[0], s[1]);
  }
}

template <int n>
Mesh<n> translated(Mesh<n> m, const Vec<n>& by) {
  for (auto& v : m.vertices)
    for (int i = 0; i < n; ++i) v[i] += by[i];
  return m;
}

template <int n>
Mesh<n> merged(const Mesh<n>& a, const Mesh<n>& b) {
  Mesh<n> m = a;
  const auto offset = static_cast<std::uint32_t>(a.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto s : b.simplices) {
    for (auto& v : s) v += offset;
    m.simplices.push_back(s);
  }
  return m;
}

Mesh<3> tetrahedron() {
  Mesh<3> m;
  m.vertices = {Vec<3>{{0, 0, 0}}, Vec<3>{{1, 0, 0}}, Vec<3>{{0, 1, 0}}, Vec<3>{{0, 0, 1}}};
  m.simplices = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  orient_outward<3>(m, Vec<3>{{0.1, 0.1, 0.1}});
  return m;
}

Mesh<3> cube() {
  Mesh<3> m;
  for (int k = 0; k < 8; ++k)
    m.vertices.push_back(Vec<3>{{double(k & 1), double((k >> 1) & 1), double((k >> 2) & 1)}});
  // Each face: its four corners in cyclic order, split along one diagonal.
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.simplices.push_back({std::uint32_t(f[0]), std::uint32_t(f[1]), std::uint32_t(f[2])});
    m.simplices.push_back({std::uint32_t(f[0]), std::uint32_t(f[2]), std::uint32_t(f[3])});
  }
  orient_outward<3>(m, Vec<3>{{0.5, 0.5, 0.5}});
  return m;
}

Mesh<3> octahedron() {
  Mesh<3> m;
  for (int i = 0; i < 3; ++i)
    for (const double s : {1.0, -1.0}) {
      Vec<3> v{};
      v[i] = s;
      m.vertices.push_back(v);
    }
  for (const std::uint32_t x : {0u, 1u})
    for (const std::uint32_t y : {2u, 3u})
      for (const std::uint32_t z : {4u, 5u}) m.simplices.push_back({x, y, z});
  orient_outward<3>(m, Vec<3>{});
  return m;
}

TEST(CheckMesh, ClosedSurfacesPass) {
  {
    const MeshReport r = check_mesh<3>(tetrahedron(), {.self_intersections = true});
    EXPECT_TRUE(r.ok());
    EXPECT_NEAR(r.area, 1.5 + std::sqrt(3.0) / 2, 1e-14);
    EXPECT_NEAR(r.volume, 1.0 / 6, 1e-15);
    EXPECT_EQ(r.euler, 2);
    EXPECT_EQ(r.self_intersections, 0);
    EXPECT_TRUE(r.problems.empty());
  }
  {
    const MeshReport r = check_mesh<3>(cube(), {.self_intersections = true});
    EXPECT_TRUE(r.ok());
    EXPECT_NEAR(r.area, 6, 1e-14);
    EXPECT_NEAR(r.volume, 1, 1e-14);
    EXPECT_EQ(r.euler, 2);
    EXPECT_EQ(r.vertices, 8);
    EXPECT_EQ(r.simplices, 12);
  }
  {
    const MeshReport r = check_mesh<3>(octahedron(), {.self_intersections = true});
    EXPECT_TRUE(r.ok());
    EXPECT_NEAR(r.area, 4 * std::sqrt(3.0), 1e-13);
    EXPECT_NEAR(r.volume, 4.0 / 3, 1e-14);
    EXPECT_EQ(r.euler, 2);
  }
  // Two disjoint closed surfaces: χ adds up, no intersection.
  const MeshReport two =
      check_mesh<3>(merged<3>(cube(), translated<3>(octahedron(), Vec<3>{{5, 0, 0}})),
                    {.self_intersections = true});
  EXPECT_TRUE(two.ok());
  EXPECT_EQ(two.euler, 4);
  EXPECT_EQ(check_mesh<3>(cube()).self_intersections, -1);  // not asked for
}

// The Euler characteristic counts the topological simplices only (a triangle with a repeated or
// out-of-range vertex is left out of it), summed block by block: many disjoint cubes over several
// blocks of simplices, with such triangles scattered among them, keep χ = 2 per cube on 1 and 2
// threads, and each is reported degenerate.
TEST(CheckMesh, EulerCountsTopologicalTrianglesAcrossBlocks) {
  for (const std::uint64_t seed : {1u, 2u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    const Mesh<3> one = cube();
    const int cubes = 3000;  // 36 000 triangles: three blocks of 2^14 simplices
    Mesh<3> m;
    for (int c = 0; c < cubes; ++c) {
      const auto base = static_cast<std::uint32_t>(m.vertices.size());
      for (Vec<3> v : one.vertices) {
        v[0] += 2.0 * c;
        m.vertices.push_back(v);
      }
      for (auto s : one.simplices) {
        for (auto& k : s) k += base;
        m.simplices.push_back(s);
      }
    }
    std::uniform_int_distribution<std::size_t> where(0, m.simplices.size());
    std::uniform_int_distribution<std::uint32_t> vertex(
        0, static_cast<std::uint32_t>(m.vertices.size() - 1));
    const int bad = 40;
    for (int k = 0; k < bad; ++k) {
      const std::uint32_t a = vertex(rng), b = vertex(rng);
      const std::array<std::uint32_t, 3> s =
          k % 2 ? std::array<std::uint32_t, 3>{a, b, a}  // repeats a vertex
                : std::array<std::uint32_t, 3>{a, b,
                                               static_cast<std::uint32_t>(m.vertices.size() + k)};
      m.simplices.insert(m.simplices.begin() + static_cast<std::ptrdiff_t>(where(rng)), s);
    }
    for (const int threads : {1, 2}) {
      SCOPED_TRACE("threads " + std::to_string(threads));
      MeshCheckOptions o;
      o.exec.threads = threads;
      const MeshReport r = check_mesh<3>(m, o);
      EXPECT_EQ(r.euler, 2 * cubes);
      EXPECT_EQ(r.degenerate, bad);
      EXPECT_EQ(r.open_faces, 0);
      EXPECT_EQ(r.nonmanifold_vertices, 0);
    }
  }
}

TEST(CheckMesh, RemovedTriangleIsOpen) {
  Mesh<3> m = cube();
  m.simplices.pop_back();
  const MeshReport r = check_mesh<3>(m, {.self_intersections = true});
  EXPECT_EQ(r.open_faces, 3);
  EXPECT_FALSE(r.closed());
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.problems.empty());
}

TEST(CheckMesh, FlippedTriangleIsMisoriented) {
  Mesh<3> m = octahedron();
  std::swap(m.simplices[3][0], m.simplices[3][1]);
  const MeshReport r = check_mesh<3>(m, {.self_intersections = true});
  EXPECT_EQ(r.misoriented_faces, 3);
  EXPECT_TRUE(r.closed());
  EXPECT_FALSE(r.oriented());
  EXPECT_FALSE(r.ok());
}

TEST(CheckMesh, DuplicatedTriangleFails) {
  Mesh<3> m = tetrahedron();
  m.simplices.push_back(m.simplices[0]);
  const MeshReport r = check_mesh<3>(m, {.self_intersections = true});
  EXPECT_EQ(r.open_faces, 3);          // its three edges are on three triangles each
  EXPECT_GT(r.self_intersections, 0);  // coincident triangles
  EXPECT_FALSE(r.ok());
}

TEST(CheckMesh, PinchedVertexIsNotManifold) {
  // Two tetrahedra sharing one vertex (index 0): closed and oriented, but the link of vertex 0 is
  // two circles.
  Mesh<3> m = tetrahedron();
  // Its point reflection through the origin keeps the shared vertex at the origin.
  Mesh<3> other = tetrahedron();
  for (auto& v : other.vertices)
    for (int i = 0; i < 3; ++i) v[i] = -v[i];
  orient_outward<3>(other, Vec<3>{{-0.1, -0.1, -0.1}});
  Mesh<3> pinched = merged<3>(m, other);
  // Identify other's origin (index 4) with vertex 0.
  for (auto& s : pinched.simplices)
    for (auto& v : s)
      if (v == 4) v = 0;
  const MeshReport r = check_mesh<3>(pinched, {.self_intersections = true});
  EXPECT_EQ(r.nonmanifold_vertices, 1);
  EXPECT_TRUE(r.closed());
  EXPECT_EQ(r.misoriented_faces, 0);
  EXPECT_EQ(r.self_intersections, 0);  // they touch only in the shared vertex
  EXPECT_FALSE(r.manifold());
  EXPECT_FALSE(r.ok());
}

// The checks run in parallel over blocks of simplices and vertices (each block's problems merged
// in order). A mesh of many blocks — thousands of disjoint tetrahedra and octahedra — damaged at
// random (removed, flipped and duplicated triangles, vertices of different bodies identified) is
// judged against an independent oracle: a map over every edge (closed, oriented, the messages of
// the first open and misoriented edges in lexicographic order), the link of every vertex walked
// as a graph (manifold), V − E + F. The report is the same on 1 and 2 threads, problems included.
TEST(CheckMesh, DamagedManyBlockMeshesMatchAnEdgeMapOracle) {
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937_64 rng(seed);
    Mesh<3> m;
    for (int b = 0; b < 3000; ++b)
      m = merged<3>(m, translated<3>(b % 2 ? octahedron() : tetrahedron(),
                                     Vec<3>{{3.0 * (b % 60), 3.0 * (b / 60), 0.0}}));
    // Damage: a few of each kind, at random places.
    const auto pick = [&](std::size_t count) {
      return std::uniform_int_distribution<std::size_t>(0, count - 1)(rng);
    };
    const int damages = static_cast<int>(1 + seed * 3);
    for (int d = 0; d < damages; ++d) {
      m.simplices.erase(m.simplices.begin() +
                        static_cast<std::ptrdiff_t>(pick(m.simplices.size())));
      auto& f = m.simplices[pick(m.simplices.size())];
      std::swap(f[0], f[1]);
      m.simplices.push_back(m.simplices[pick(m.simplices.size())]);
      // Identify a vertex of one body with a vertex of another (a pinch; the old one goes unused).
      const auto from = static_cast<std::uint32_t>(pick(m.vertices.size()));
      const auto to = static_cast<std::uint32_t>(pick(m.vertices.size()));
      bool same_simplex = false;
      for (const auto& s : m.simplices) {
        const bool a = std::find(s.begin(), s.end(), from) != s.end();
        const bool b = std::find(s.begin(), s.end(), to) != s.end();
        same_simplex = same_simplex || (a && b);
      }
      if (from != to && !same_simplex)
        for (auto& s : m.simplices)
          for (auto& v : s)
            if (v == from) v = to;
    }
    ASSERT_GT(m.simplices.size(), std::size_t{1} << 14);  // several blocks of each kind

    // Oracle: every edge with its (simplex, induced direction) uses.
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::pair<std::uint32_t, int>>>
        edges;
    std::set<std::uint32_t> used;
    for (std::uint32_t s = 0; s < m.simplices.size(); ++s)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = m.simplices[s][static_cast<std::size_t>(k)];
        const std::uint32_t b = m.simplices[s][static_cast<std::size_t>((k + 1) % 3)];
        edges[{std::min(a, b), std::max(a, b)}].push_back({s, a < b ? 1 : -1});
        used.insert(a);
      }
    std::int64_t open = 0, misoriented = 0;
    std::vector<std::string> face_messages;
    int open_listed = 0, misoriented_listed = 0;
    for (auto& [e, uses] : edges) {
      std::sort(uses.begin(), uses.end());
      const std::string edge =
          "(" + std::to_string(e.first) + ", " + std::to_string(e.second) + ")";
      if (uses.size() != 2) {
        ++open;
        if (open_listed++ < 5) {
          std::string t = "edge " + edge + " is on " + std::to_string(uses.size()) +
                          (uses.size() == 1 ? " triangle (" : " triangles (");
          for (std::size_t i = 0; i < uses.size() && i < 4; ++i)
            t += (i ? ", " : "") + std::to_string(uses[i].first);
          if (uses.size() > 4) t += ", ...";
          face_messages.push_back(t + "); a closed mesh has exactly 2 on every edge");
        }
      } else if (uses[0].second == uses[1].second) {
        ++misoriented;
        if (misoriented_listed++ < 5)
          face_messages.push_back("triangles " + std::to_string(uses[0].first) + " and " +
                                  std::to_string(uses[1].first) +
                                  " induce the same orientation on edge " + edge +
                                  ": one of them is flipped");
      }
    }
    // Manifold: the link of v (the opposite edges of its triangles) is one cycle — at least 3
    // edges, none twice, every link vertex on exactly 2, connected (walked).
    std::map<std::uint32_t, std::vector<std::uint32_t>> star;
    for (std::uint32_t s = 0; s < m.simplices.size(); ++s)
      for (const std::uint32_t v : m.simplices[s]) star[v].push_back(s);
    std::int64_t nonmanifold = 0;
    for (const auto& [v, around] : star) {
      std::vector<std::pair<std::uint32_t, std::uint32_t>> link;
      for (const std::uint32_t s : around) {
        std::vector<std::uint32_t> o;
        for (const std::uint32_t w : m.simplices[s])
          if (w != v) o.push_back(w);
        link.push_back({std::min(o[0], o[1]), std::max(o[0], o[1])});
      }
      std::map<std::uint32_t, std::vector<std::uint32_t>> adj;
      for (const auto& [a, b] : link) {
        adj[a].push_back(b);
        adj[b].push_back(a);
      }
      bool ok = link.size() >= 3 && std::set(link.begin(), link.end()).size() == link.size();
      for (const auto& [w, next] : adj) ok = ok && next.size() == 2;
      if (ok) {
        std::set<std::uint32_t> seen{adj.begin()->first};
        std::vector<std::uint32_t> todo{adj.begin()->first};
        while (!todo.empty()) {
          const std::uint32_t w = todo.back();
          todo.pop_back();
          for (const std::uint32_t x : adj[w])
            if (seen.insert(x).second) todo.push_back(x);
        }
        ok = seen.size() == adj.size();
      }
      nonmanifold += ok ? 0 : 1;
    }
    const auto euler = static_cast<std::int64_t>(used.size()) -
                       static_cast<std::int64_t>(edges.size()) +
                       static_cast<std::int64_t>(m.simplices.size());

    MeshCheckOptions one, two;
    one.exec.threads = 1;
    two.exec.threads = 2;
    const MeshReport r = check_mesh<3>(m, one);
    EXPECT_EQ(r.open_faces, open);
    EXPECT_EQ(r.misoriented_faces, misoriented);
    EXPECT_EQ(r.nonmanifold_vertices, nonmanifold);
    EXPECT_EQ(r.euler, euler);
    EXPECT_EQ(r.degenerate, 0);
    ASSERT_GE(r.problems.size(), face_messages.size());
    for (std::size_t i = 0; i < face_messages.size(); ++i)
      EXPECT_EQ(r.problems[i], face_messages[i]);
    const MeshReport r2 = check_mesh<3>(m, two);
    EXPECT_EQ(r2.problems, r.problems);
    EXPECT_EQ(r2.area, r.area);
    EXPECT_EQ(r2.volume, r.volume);
    EXPECT_EQ(r2.euler, r.euler);
    EXPECT_EQ(r2.nonmanifold_vertices, r.nonmanifold_vertices);
    // The vertices' stars built in batches (issue 19; the default batches only meshes of 2²³ star
    // entries and more) and filled by tasks owning chunks of vertices (the default chunk, 2¹⁷,
    // holds this whole mesh): any budget, down to a single vertex block per batch, and any chunk,
    // the same report.
    for (const std::size_t budget : {std::size_t{0}, std::size_t{1}, std::size_t{5000}})
      for (const std::size_t chunk : {std::size_t{0}, std::size_t{700}, std::size_t{4096}}) {
        SCOPED_TRACE("star budget " + std::to_string(budget) + ", chunk " + std::to_string(chunk));
        for (const MeshCheckOptions& o : {one, two}) {
          const MeshReport rb = mesh_detail::check_mesh_with_star_budget<3>(m, o, budget, chunk);
          EXPECT_EQ(rb.problems, r.problems);
          EXPECT_EQ(rb.open_faces, open);
          EXPECT_EQ(rb.misoriented_faces, misoriented);
          EXPECT_EQ(rb.nonmanifold_vertices, nonmanifold);
          EXPECT_EQ(rb.euler, euler);
          EXPECT_EQ(rb.area, r.area);
          EXPECT_EQ(rb.volume, r.volume);
        }
      }
    // The vertices renumbered at random: every block of triangles reaches every chunk of
    // vertices, so the stars are filled by blocks of triangles with atomic increments. The
    // counts are the oracle's (they do not depend on the numbering), the sums the same.
    std::vector<std::uint32_t> renumber(m.vertices.size());
    std::iota(renumber.begin(), renumber.end(), 0u);
    std::shuffle(renumber.begin(), renumber.end(), rng);
    Mesh<3> shuffled = m;
    for (std::size_t v = 0; v < m.vertices.size(); ++v)
      shuffled.vertices[renumber[v]] = m.vertices[v];
    for (auto& s : shuffled.simplices)
      for (auto& v : s) v = renumber[v];
    for (const std::size_t chunk : {std::size_t{0}, std::size_t{700}})
      for (const MeshCheckOptions& o : {one, two}) {
        SCOPED_TRACE("renumbered, chunk " + std::to_string(chunk) + ", threads " +
                     std::to_string(o.exec.threads));
        const MeshReport rs = mesh_detail::check_mesh_with_star_budget<3>(shuffled, o, 5000, chunk);
        EXPECT_EQ(rs.open_faces, open);
        EXPECT_EQ(rs.misoriented_faces, misoriented);
        EXPECT_EQ(rs.nonmanifold_vertices, nonmanifold);
        EXPECT_EQ(rs.euler, euler);
        EXPECT_EQ(rs.area, r.area);
        EXPECT_EQ(rs.volume, r.volume);
      }
  }
}

TEST(CheckMesh, ZeroAreaTriangleIsDegenerate) {
  // Split triangle (a, b, c) at the midpoint M of edge ab and close the mesh with the zero-area
  // triangle (a, b, M): still closed, oriented and manifold, but degenerate.
  Mesh<3> m = cube();
  const auto t = m.simplices[0];
  const std::uint32_t a = t[0], b = t[1], c = t[2];
  Vec<3> mid;
  for (int i = 0; i < 3; ++i) mid[i] = (m.vertices[a][i] + m.vertices[b][i]) / 2;
  const auto M = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.push_back(mid);
  m.simplices[0] = {a, M, c};
  m.simplices.push_back({M, b, c});
  const MeshReport good = check_mesh<3>(m, {.self_intersections = true});
  EXPECT_FALSE(good.closed());  // the edge ab is now open on one side
  m.simplices.push_back({a, b, M});
  const MeshReport r = check_mesh<3>(m, {.self_intersections = true});
  EXPECT_EQ(r.degenerate, 1);
  EXPECT_TRUE(r.closed());
  EXPECT_EQ(r.misoriented_faces, 0);
  EXPECT_EQ(r.nonmanifold_vertices, 0);
  EXPECT_FALSE(r.ok());
  // A repeated vertex index is degenerate too.
  Mesh<3> repeated = cube();
  repeated.simplices[0][1] = repeated.simplices[0][0];
  EXPECT_GE(check_mesh<3>(repeated).degenerate, 1);
}

TEST(CheckMesh, IntersectingSurfacesAreFound) {
  const Mesh<3> both = merged<3>(cube(), translated<3>(cube(), Vec<3>{{0.5, 0.3, 0.2}}));
  const MeshReport r = check_mesh<3>(both, {.self_intersections = true});
  EXPECT_TRUE(r.closed());
  EXPECT_TRUE(r.manifold());
  EXPECT_GT(r.self_intersections, 0);
  EXPECT_FALSE(r.ok());
  // An octahedron through a cube's face.
  const Mesh<3> through = merged<3>(cube(), translated<3>(octahedron(), Vec<3>{{0.5, 0.5, 1.5}}));
  EXPECT_GT(check_mesh<3>(through, {.self_intersections = true}).self_intersections, 0);
}

TEST(CheckMesh, InwardOrientationHasNegativeVolume) {
  Mesh<3> m = cube();
  for (auto& s : m.simplices) std::swap(s[0], s[1]);
  const MeshReport r = check_mesh<3>(m, {.self_intersections = true});
  EXPECT_EQ(r.misoriented_faces, 0);
  EXPECT_NEAR(r.volume, -1, 1e-14);
  EXPECT_FALSE(r.oriented());
  EXPECT_FALSE(r.ok());
}

// ---- 2-D polygons -------------------------------------------------------------------------------

Mesh<2> square(double x0, double y0) {
  Mesh<2> m;
  m.vertices = {Vec<2>{{x0, y0}}, Vec<2>{{x0 + 1, y0}}, Vec<2>{{x0 + 1, y0 + 1}},
                Vec<2>{{x0, y0 + 1}}};
  m.simplices = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
  orient_outward<2>(m, Vec<2>{{x0 + 0.5, y0 + 0.5}});
  return m;
}

TEST(CheckMesh, Polygons2D) {
  {
    const MeshReport r = check_mesh<2>(square(0, 0));
    EXPECT_TRUE(r.ok());
    EXPECT_DOUBLE_EQ(r.area, 4);
    EXPECT_DOUBLE_EQ(r.volume, 1);
    EXPECT_EQ(r.euler, 0);
  }
  {
    // Figure eight: two squares sharing the vertex (1, 1).
    Mesh<2> eight = merged<2>(square(0, 0), square(1, 1));
    for (auto& s : eight.simplices)
      for (auto& v : s)
        if (v == 4) v = 2;
    const MeshReport r = check_mesh<2>(eight);
    EXPECT_EQ(r.nonmanifold_vertices, 1);
    // In 2-D the (n−2)-faces are the vertices: the pinch is on 4 segments, not 2.
    EXPECT_EQ(r.open_faces, 1);
    EXPECT_FALSE(r.manifold());
    EXPECT_FALSE(r.ok());
  }
  {
    Mesh<2> open = square(0, 0);
    open.simplices.pop_back();
    EXPECT_EQ(check_mesh<2>(open).open_faces, 2);
    Mesh<2> flipped = square(0, 0);
    std::swap(flipped.simplices[1][0], flipped.simplices[1][1]);
    EXPECT_GT(check_mesh<2>(flipped).misoriented_faces, 0);
    Mesh<2> inward = square(0, 0);
    for (auto& s : inward.simplices) std::swap(s[0], s[1]);
    const MeshReport r = check_mesh<2>(inward);
    EXPECT_DOUBLE_EQ(r.volume, -1);
    EXPECT_FALSE(r.ok());
  }
}

// ---- 4-D: closed 3-manifolds --------------------------------------------------------------------

Mesh<4> simplex_boundary() {
  Mesh<4> m;
  m.vertices.push_back(Vec<4>{});
  for (int i = 0; i < 4; ++i) {
    Vec<4> v{};
    v[i] = 1;
    m.vertices.push_back(v);
  }
  for (std::uint32_t skip = 0; skip < 5; ++skip) {
    Mesh<4>::Simplex s{};
    std::size_t k = 0;
    for (std::uint32_t v = 0; v < 5; ++v)
      if (v != skip) s[k++] = v;
    m.simplices.push_back(s);
  }
  orient_outward<4>(m, Vec<4>{{0.1, 0.1, 0.1, 0.1}});
  return m;
}

TEST(CheckMesh, ClosedThreeManifold4D) {
  const MeshReport r = check_mesh<4>(simplex_boundary());
  EXPECT_TRUE(r.ok());
  EXPECT_NEAR(r.volume, 1.0 / 24, 1e-15);
  EXPECT_NEAR(r.area, 4.0 / 6 + 2.0 / 6, 1e-14);
  EXPECT_EQ(r.euler, 0);
}

TEST(CheckMesh, Broken4D) {
  Mesh<4> open = simplex_boundary();
  open.simplices.pop_back();
  EXPECT_EQ(check_mesh<4>(open).open_faces, 4);
  Mesh<4> flipped = simplex_boundary();
  std::swap(flipped.simplices[2][0], flipped.simplices[2][1]);
  EXPECT_EQ(check_mesh<4>(flipped).misoriented_faces, 4);
  Mesh<4> inward = simplex_boundary();
  for (auto& s : inward.simplices) std::swap(s[0], s[1]);
  EXPECT_LT(check_mesh<4>(inward).volume, 0);
  EXPECT_FALSE(check_mesh<4>(inward).ok());
  // Two simplex boundaries sharing one vertex: the link there is two spheres.
  Mesh<4> other = simplex_boundary();
  for (auto& v : other.vertices)
    for (int i = 0; i < 4; ++i) v[i] = -v[i];
  orient_outward<4>(other, Vec<4>{{-0.1, -0.1, -0.1, -0.1}});
  Mesh<4> pinched = merged<4>(simplex_boundary(), other);
  for (auto& s : pinched.simplices)
    for (auto& v : s)
      if (v == 5) v = 0;
  const MeshReport r = check_mesh<4>(pinched);
  EXPECT_EQ(r.nonmanifold_vertices, 1);
  EXPECT_TRUE(r.closed());
  EXPECT_FALSE(r.ok());
}

// bounding_centre scans blocks of vertices in parallel (issue 19); the oracle is the serial scan
// it replaced, written out here. Zeros of both signs, tiny values, non-finite vertices (skipped)
// and a unique extreme vertex at block boundaries (blocks of 2¹⁶ vertices), on 1, 2 and 3
// threads: the same bits.
TEST(CheckMesh, BoundingCentreIsTheSerialScan) {
  auto rng = rng_for(1913);
  SCOPED_TRACE(seed_note());
  const auto serial = [](const Mesh<3>& mesh) {
    Vec<3> lo, hi;
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::numeric_limits<double>::infinity();
      hi[i] = -std::numeric_limits<double>::infinity();
    }
    bool any = false;
    for (const Vec<3>& v : mesh.vertices) {
      if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]))) continue;
      any = true;
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], v[i]);
        hi[i] = std::max(hi[i], v[i]);
      }
    }
    Vec<3> c{};
    if (any)
      for (int i = 0; i < 3; ++i) c[i] = lo[i] + (hi[i] - lo[i]) / 2;
    return c;
  };
  std::uniform_int_distribution<int> pick(0, 9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const std::size_t count : {std::size_t{0}, std::size_t{5}, std::size_t{300000}}) {
    for (int round = 0; round < 7; ++round) {
      Mesh<3> mesh;
      for (std::size_t k = 0; k < count; ++k) {
        Vec<3> v;
        for (int i = 0; i < 3; ++i) {
          const int kind = pick(rng);
          // Round 0: zeros of both signs only (the box is [±0, ±0]); later rounds mix in values.
          v[i] = kind < 5 ? 0.0 : kind < 9 || round == 0 ? -0.0 : (u(rng) - 0.5) * 1e-300;
          if (round >= 2 && kind == 9) v[i] = u(rng) < 0.5 ? -0.0 : 1.0;
        }
        if (round > 0 && pick(rng) == 0)
          v[static_cast<std::size_t>(pick(rng) % 3)] =
              pick(rng) < 5 ? std::numeric_limits<double>::quiet_NaN()
                            : -std::numeric_limits<double>::infinity();
        mesh.vertices.push_back(v);
      }
      if (count > 196607 && round >= 2) {
        // The extreme vertex first in a block, last in one, or last of all.
        const std::size_t at[] = {0, 65535, 65536, 196607, count - 1};
        mesh.vertices[at[static_cast<std::size_t>(round - 2)]] = Vec<3>{{2.0, -2.0, 3.0}};
      }
      const Vec<3> want = serial(mesh);
      for (const int threads : {1, 2, 3}) {
        const Vec<3> got =
            tbb::task_arena(threads).execute([&] { return mesh_detail::bounding_centre<3>(mesh); });
        EXPECT_EQ(std::memcmp(&got, &want, sizeof got), 0)
            << count << " vertices, round " << round << ", " << threads << " threads: (" << got[0]
            << ", " << got[1] << ", " << got[2] << ") vs (" << want[0] << ", " << want[1] << ", "
            << want[2] << ")";
      }
    }
  }
}

// Many disjoint tetrahedra of random sizes (issue 19: the star counts' prefix sums are taken
// block by block of 2¹⁶ vertices in parallel, the stars filled without zeroing, and the area and
// volume terms added a batch of 2¹⁶ while the next batch is computed): 100 000 tetrahedra, 400 000
// vertices, some with a face removed. The oracle counts by hand: a closed tetrahedron has Euler
// characteristic 2, an opened one 1 and 3 open faces (its missing triangle's edges), and the
// orientation is consistent; the closed ones alone have the tetrahedra's area and volume. On 1
// and 2 threads and with batched stars.
TEST(CheckMesh, ManyTetrahedraAcrossScanBlocks) {
  auto rng = rng_for(1914);
  SCOPED_TRACE(seed_note());
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  std::uniform_int_distribution<int> pick(0, 99);
  Mesh<3> m, whole;  // whole: the closed tetrahedra only
  std::int64_t opened = 0, closed = 0;
  double area = 0, volume = 0;  // of the closed ones
  for (int t = 0; t < 100000; ++t) {
    const Vec<3> o{{u(rng), u(rng), u(rng)}};
    const double e = 0.35 + u(rng) / 400;  // 0.1 .. 0.6
    const std::array<Vec<3>, 4> corners = {o, Vec<3>{{o[0] + e, o[1], o[2]}},
                                           Vec<3>{{o[0], o[1] + e, o[2]}},
                                           Vec<3>{{o[0], o[1], o[2] + e}}};
    const bool open = pick(rng) == 0;
    const int missing = open ? pick(rng) % 4 : -1;
    for (Mesh<3>* into : {&m, &whole}) {
      if (into == &whole && open) continue;
      const auto b = static_cast<std::uint32_t>(into->vertices.size());
      into->vertices.insert(into->vertices.end(), corners.begin(), corners.end());
      const std::array<std::array<std::uint32_t, 3>, 4> faces = {
          {{b, b + 2, b + 1}, {b, b + 1, b + 3}, {b, b + 3, b + 2}, {b + 1, b + 2, b + 3}}};
      for (int f = 0; f < 4; ++f)
        if (f != missing) into->simplices.push_back(faces[static_cast<std::size_t>(f)]);
    }
    (open ? opened : closed) += 1;
    if (!open) {
      area += e * e * (1.5 + std::sqrt(3.0) / 2);
      volume += e * e * e / 6;
    }
  }
  ASSERT_GT(opened, 100);
  ASSERT_GT(whole.simplices.size(), 4 * mesh_detail::kSumBatch);
  MeshCheckOptions one, two;
  one.exec.threads = 1;
  two.exec.threads = 2;
  for (const std::size_t budget : {std::size_t{0}, std::size_t{100000}})
    for (const MeshCheckOptions& o : {one, two}) {
      SCOPED_TRACE("budget " + std::to_string(budget) + ", threads " +
                   std::to_string(o.exec.threads));
      const MeshReport r = mesh_detail::check_mesh_with_star_budget<3>(m, o, budget, 0);
      EXPECT_EQ(r.open_faces, 3 * opened);
      EXPECT_EQ(r.misoriented_faces, 0);
      EXPECT_EQ(r.euler, 2 * closed + opened);
      EXPECT_EQ(r.degenerate, 0);
      const MeshReport w = mesh_detail::check_mesh_with_star_budget<3>(whole, o, budget, 0);
      EXPECT_TRUE(w.ok());
      EXPECT_NEAR(w.area, area, 1e-9 * area);
      EXPECT_NEAR(w.volume, volume, 1e-9 * volume);
    }
}

}  // namespace
}  // namespace cedar::test
