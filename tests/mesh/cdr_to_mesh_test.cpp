// SPEC §7 [seed §9]: CDR → BMR by marching simplices. Every mesh is checked twice: by the
// library's check_mesh and by the independent checks of this file (directed-edge / face counts,
// vertex links, and for 2-D an all-pairs segment intersection test). Where the topology is not
// known from the scene, the Euler characteristic is predicted from the CDR alone: the region
// {f < 0} of the piecewise-linear interpolant deformation-retracts onto the full subcomplex of
// the Kuhn triangulation spanned by the negative lattice points (zero rule: u = 0 counts as
// positive), and the boundary of a compact 3-manifold has χ(∂M) = 2·χ(M).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "cedar/kuhn.hpp"
#include "cedar/mesh.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "convert/convert_fixtures.hpp"

namespace cedar::test {
namespace {

// ---- independent checks ---------------------------------------------------------------------

struct Independent {
  bool closed_oriented = true;  ///< every oriented (n−2)-face once each way
  bool manifold = true;         ///< vertex links (2-D: one in, one out; 3-D: one cycle)
  std::int64_t euler = 0;
  std::string why;
};

Independent independent_check(const Mesh<2>& mesh) {
  Independent r;
  std::vector<int> out(mesh.vertices.size(), 0), in(mesh.vertices.size(), 0);
  std::set<std::uint32_t> used;
  for (const auto& s : mesh.simplices) {
    ++out[s[0]];
    ++in[s[1]];
    used.insert(s[0]);
    used.insert(s[1]);
  }
  for (const std::uint32_t v : used)
    if (out[v] != 1 || in[v] != 1) {
      r.closed_oriented = r.manifold = false;
      r.why = "vertex " + std::to_string(v) + " has " + std::to_string(out[v]) + " out, " +
              std::to_string(in[v]) + " in";
    }
  r.euler =
      static_cast<std::int64_t>(used.size()) - static_cast<std::int64_t>(mesh.simplices.size());
  return r;
}

Independent independent_check(const Mesh<3>& mesh) {
  Independent r;
  using Edge = std::pair<std::uint32_t, std::uint32_t>;
  std::vector<Edge> directed;
  std::vector<std::array<std::uint32_t, 3>> link;  // (a, b, c): around vertex a, b → c
  for (const auto& s : mesh.simplices) {
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t a = s[k], b = s[(k + 1) % 3], c = s[(k + 2) % 3];
      directed.emplace_back(a, b);
      link.push_back({a, b, c});
    }
  }
  std::sort(directed.begin(), directed.end());
  std::int64_t undirected = 0;
  for (std::size_t k = 0; k < directed.size(); ++k) {
    const Edge& e = directed[k];
    const bool repeated =
        (k + 1 < directed.size() && directed[k + 1] == e) || (k > 0 && directed[k - 1] == e);
    const bool reversed =
        std::binary_search(directed.begin(), directed.end(), Edge{e.second, e.first});
    if (repeated || !reversed) {
      r.closed_oriented = false;
      r.why = "edge " + std::to_string(e.first) + "→" + std::to_string(e.second) +
              (repeated ? " is used twice" : " has no reverse");
    }
    if (e.first < e.second || !reversed) ++undirected;
  }
  std::sort(link.begin(), link.end());
  std::int64_t vertices = 0;
  for (std::size_t g = 0; g < link.size();) {
    std::size_t end = g;
    while (end < link.size() && link[end][0] == link[g][0]) ++end;
    ++vertices;
    // One cycle: every link vertex has exactly one successor, and walking from one visits all.
    const auto next = [&](std::uint32_t b, int& found) {
      std::uint32_t c = 0;
      found = 0;
      for (std::size_t k = g; k < end; ++k)
        if (link[k][1] == b) {
          c = link[k][2];
          ++found;
        }
      return c;
    };
    bool ok = true;
    std::size_t steps = 0;
    std::uint32_t at = link[g][1];
    do {
      int found = 0;
      at = next(at, found);
      ok = ok && found == 1;
      ++steps;
    } while (ok && at != link[g][1] && steps <= end - g);
    ok = ok && steps == end - g;
    if (!ok) {
      r.manifold = false;
      r.why = "the link of vertex " + std::to_string(link[g][0]) + " is not a single cycle";
    }
    g = end;
  }
  r.euler = vertices - undirected + static_cast<std::int64_t>(mesh.simplices.size());
  return r;
}

Independent independent_check(const Mesh<4>& mesh) {
  Independent r;
  // Each tetrahedron (a b c d) induces (−1)^k on the face without its k-th vertex; a face as a
  // sorted triple with the parity of the sort.
  std::vector<std::pair<std::array<std::uint32_t, 3>, int>> faces;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::vector<std::uint32_t> used;
  for (const auto& s : mesh.simplices) {
    for (std::size_t k = 0; k < 4; ++k) {
      std::array<std::uint32_t, 3> f{};
      std::size_t m = 0;
      for (std::size_t j = 0; j < 4; ++j)
        if (j != k) f[m++] = s[j];
      int sign = k % 2 ? -1 : 1;
      for (std::size_t a = 0; a < 3; ++a)
        for (std::size_t b = a + 1; b < 3; ++b)
          if (f[a] > f[b]) sign = -sign;
      std::sort(f.begin(), f.end());
      faces.emplace_back(f, sign);
    }
    for (std::size_t a = 0; a < 4; ++a) {
      used.push_back(s[a]);
      for (std::size_t b = a + 1; b < 4; ++b) edges.push_back(std::minmax(s[a], s[b]));
    }
  }
  std::sort(faces.begin(), faces.end());
  std::int64_t distinct = 0;
  for (std::size_t g = 0; g < faces.size();) {
    std::size_t end = g;
    while (end < faces.size() && faces[end].first == faces[g].first) ++end;
    ++distinct;
    if (end - g != 2 || faces[g].second == faces[g + 1].second) {
      r.closed_oriented = false;
      r.why = "a triangle is used " + std::to_string(end - g) + " times, or twice alike";
    }
    g = end;
  }
  // Manifold (issue 18: this check used to leave `manifold` always true): the link of every
  // vertex — the triangles opposite it in its tetrahedra — must be a 2-sphere: a closed surface
  // (each link edge in exactly two link triangles), connected, with χ = 2.
  std::map<std::uint32_t, std::vector<std::array<std::uint32_t, 3>>> links;
  for (const auto& s : mesh.simplices) {
    for (std::size_t k = 0; k < 4; ++k) {
      std::array<std::uint32_t, 3> f{};
      std::size_t m = 0;
      for (std::size_t j = 0; j < 4; ++j)
        if (j != k) f[m++] = s[j];
      links[s[k]].push_back(f);
    }
  }
  for (const auto& [v, triangles] : links) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> link_edges;
    std::map<std::uint32_t, std::uint32_t> parent;  // union-find over link vertices
    const auto find = [&](std::uint32_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (const auto& t : triangles) {
      for (const std::uint32_t x : t) parent.try_emplace(x, x);
      for (std::size_t a = 0; a < 3; ++a) {
        ++link_edges[std::minmax(t[a], t[(a + 1) % 3])];
        parent[find(t[a])] = find(t[(a + 1) % 3]);
      }
    }
    bool closed = true;
    for (const auto& [e, count] : link_edges) closed = closed && count == 2;
    std::set<std::uint32_t> parts;
    for (const auto& [x, unused] : parent) parts.insert(find(x));
    const auto chi = static_cast<std::int64_t>(parent.size()) -
                     static_cast<std::int64_t>(link_edges.size()) +
                     static_cast<std::int64_t>(triangles.size());
    if (!closed || parts.size() != 1 || chi != 2) {
      r.manifold = false;
      r.why = "the link of vertex " + std::to_string(v) + " is not a 2-sphere (" +
              (closed ? "" : "open, ") + std::to_string(parts.size()) + " part(s), chi " +
              std::to_string(chi) + ")";
    }
  }
  std::sort(edges.begin(), edges.end());
  std::sort(used.begin(), used.end());
  const auto distinct_edges = std::unique(edges.begin(), edges.end()) - edges.begin();
  const auto distinct_vertices = std::unique(used.begin(), used.end()) - used.begin();
  r.euler = distinct_vertices - distinct_edges + distinct -
            static_cast<std::int64_t>(mesh.simplices.size());
  return r;
}

/// Pairs of segments that meet other than at a shared endpoint (all pairs; test sizes).
std::int64_t segment_intersections(const Mesh<2>& mesh) {
  const auto orient = [](const Vec<2>& a, const Vec<2>& b, const Vec<2>& c) {
    const long double d =
        (static_cast<long double>(b[0]) - a[0]) * (static_cast<long double>(c[1]) - a[1]) -
        (static_cast<long double>(b[1]) - a[1]) * (static_cast<long double>(c[0]) - a[0]);
    return d > 0 ? 1 : d < 0 ? -1 : 0;
  };
  std::int64_t hits = 0;
  const std::size_t k = mesh.simplices.size();
  for (std::size_t i = 0; i < k; ++i) {
    const auto& s = mesh.simplices[i];
    const Vec<2>&a = mesh.vertices[s[0]], &b = mesh.vertices[s[1]];
    for (std::size_t j = i + 1; j < k; ++j) {
      const auto& t = mesh.simplices[j];
      const bool shared = s[0] == t[0] || s[0] == t[1] || s[1] == t[0] || s[1] == t[1];
      const Vec<2>&c = mesh.vertices[t[0]], &d = mesh.vertices[t[1]];
      if (std::max(a[0], b[0]) < std::min(c[0], d[0]) ||
          std::max(c[0], d[0]) < std::min(a[0], b[0]) ||
          std::max(a[1], b[1]) < std::min(c[1], d[1]) ||
          std::max(c[1], d[1]) < std::min(a[1], b[1]))
        continue;
      const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a),
                o4 = orient(c, d, b);
      if (shared) {
        // Sharing an endpoint x, they overlap only when collinear and folding back onto each
        // other (their other endpoints on the same side of x).
        const std::uint32_t x = (s[0] == t[0] || s[0] == t[1]) ? s[0] : s[1];
        const Vec<2>& y = mesh.vertices[s[0] == x ? s[1] : s[0]];
        const Vec<2>& z = mesh.vertices[t[0] == x ? t[1] : t[0]];
        const Vec<2>& o = mesh.vertices[x];
        const double dot = (y[0] - o[0]) * (z[0] - o[0]) + (y[1] - o[1]) * (z[1] - o[1]);
        if (o1 == 0 && o2 == 0 && dot > 0) ++hits;
        continue;
      }
      if (o1 * o2 <= 0 && o3 * o4 <= 0) ++hits;
    }
  }
  return hits;
}

/// χ of the full subcomplex of the Kuhn triangulation of the lattice −1..N spanned by the points
/// of the bounded side (negative when the surround is positive, else the non-negative points).
std::int64_t lattice_euler(const Cdr<3>& cdr) {
  const Index<3> N = cdr.frame.size;
  const std::int64_t sx = N[0] + 2, sy = N[1] + 2, sz = N[2] + 2;
  const bool want_negative = cdr.surround > 0;
  std::vector<char> in(static_cast<std::size_t>(sx * sy * sz));
  for (std::int64_t z = 0; z < sz; ++z)
    for (std::int64_t y = 0; y < sy; ++y)
      for (std::int64_t x = 0; x < sx; ++x) {
        const std::int32_t u = cdr.value(Index<3>{{x - 1, y - 1, z - 1}});
        in[static_cast<std::size_t>(x + sx * (y + sy * z))] = want_negative ? u < 0 : u >= 0;
      }
  const auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z, int mask) {
    x += mask & 1;
    y += (mask >> 1) & 1;
    z += (mask >> 2) & 1;
    if (x >= sx || y >= sy || z >= sz) return false;
    return in[static_cast<std::size_t>(x + sx * (y + sy * z))] != 0;
  };
  std::int64_t chi = 0;
  for (std::int64_t z = 0; z < sz; ++z)
    for (std::int64_t y = 0; y < sy; ++y)
      for (std::int64_t x = 0; x < sx; ++x) {
        if (!at(x, y, z, 0)) continue;
        ++chi;
        for (int d1 = 1; d1 < 8; ++d1) {
          if (!at(x, y, z, d1)) continue;
          --chi;
          for (int d2 = 1; d2 < 8; ++d2) {
            if (d2 == d1 || (d2 & d1) != d1 || !at(x, y, z, d2)) continue;
            ++chi;
            for (int d3 = 1; d3 < 8; ++d3)
              if (d3 != d2 && (d3 & d2) == d2 && at(x, y, z, d3)) --chi;
          }
        }
      }
  return 2 * chi;
}

/// No vertex sits on a lattice point (the zero rule keeps crossings strictly inside edges).
template <int n>
bool vertices_off_lattice(const Mesh<n>& mesh, const Frame<n>& frame) {
  for (const auto& v : mesh.vertices) {
    bool all = true;
    for (int i = 0; i < n; ++i) {
      const double g = (v[i] - frame.origin[i]) / frame.sigma - 0.5;
      all = all && std::abs(g - std::round(g)) < 1e-9;
    }
    if (all) return false;
  }
  return true;
}

/// Issue 18, item 5: every vertex lies at the zero of the interpolant — reconstructed from its
/// position alone, not from the mesher's bookkeeping. In lattice coordinates g = (v − o)/σ − ½ a
/// vertex must lie strictly inside a Kuhn edge q → q + d (d ∈ {0,1}ⁿ∖{0}: the coordinates outside
/// d integers, those in d all with the same fraction t), the samples w = 4u (1 for u = 0; the
/// surround one layer beyond the domain) at its ends must differ in sign, and t must be
/// w(q) / (w(q) − w(q + d)), to 1e-9 of a cell. No two vertices share an edge, and when the
/// lattice is small enough to walk (≤ 2²² points) every sign-changing edge has its vertex.
template <int n>
bool vertices_at_interpolant_zero(const Mesh<n>& mesh, const Cdr<n>& cdr, std::string& why) {
  constexpr double kTol = 1e-9;
  const auto sample = [&](const std::array<std::int64_t, n>& p) -> std::int64_t {
    Index<n> c;
    for (int i = 0; i < n; ++i) {
      if (p[static_cast<std::size_t>(i)] < 0 || p[static_cast<std::size_t>(i)] >= cdr.frame.size[i])
        return cdr.surround == 0 ? 1 : 4 * std::int64_t{cdr.surround};
      c[i] = p[static_cast<std::size_t>(i)];
    }
    const std::int32_t u = cdr.value(c);
    return u == 0 ? 1 : 4 * std::int64_t{u};
  };
  std::set<std::pair<std::array<std::int64_t, n>, int>> edges;
  for (std::size_t k = 0; k < mesh.vertices.size(); ++k) {
    const auto& v = mesh.vertices[k];
    std::array<std::int64_t, n> q{};
    int d = 0;
    double t = -1;
    const std::string name = "vertex " + std::to_string(k);
    for (int i = 0; i < n; ++i) {
      const double g = (v[i] - cdr.frame.origin[i]) / cdr.frame.sigma - 0.5;
      const double f = g - std::floor(g);
      if (f < kTol || f > 1 - kTol) {
        q[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(std::round(g));
        continue;
      }
      q[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(std::floor(g));
      if (d != 0 && std::abs(f - t) > kTol) {
        why = name + " lies on no lattice edge (fractions " + std::to_string(t) + ", " +
              std::to_string(f) + ")";
        return false;
      }
      d |= 1 << i;
      t = f;
    }
    if (d == 0) {
      why = name + " lies on a lattice point";
      return false;
    }
    std::array<std::int64_t, n> r = q;
    for (int i = 0; i < n; ++i) r[static_cast<std::size_t>(i)] += (d >> i) & 1;
    for (int i = 0; i < n; ++i)
      if (q[static_cast<std::size_t>(i)] < -1 ||
          r[static_cast<std::size_t>(i)] > cdr.frame.size[i]) {
        why = name + " lies outside the lattice";
        return false;
      }
    const double a = static_cast<double>(sample(q)), b = static_cast<double>(sample(r));
    if ((a < 0) == (b < 0)) {
      why = name + " lies on an edge whose samples have one sign";
      return false;
    }
    if (std::abs(t - a / (a - b)) > kTol) {
      why = name + " at t = " + std::to_string(t) + " on its edge, the interpolant's zero at " +
            std::to_string(a / (a - b));
      return false;
    }
    if (!edges.insert({q, d}).second) {
      why = name + ": a second vertex on one edge";
      return false;
    }
  }
  double points = 1;
  for (int i = 0; i < n; ++i) points *= static_cast<double>(cdr.frame.size[i] + 2);
  if (points > double(1 << 22)) return true;
  std::size_t crossings = 0;
  std::array<std::int64_t, n> p;
  p.fill(-1);
  while (true) {
    const std::int64_t w = sample(p);
    for (int d = 1; d < (1 << n); ++d) {
      std::array<std::int64_t, n> r = p;
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        r[static_cast<std::size_t>(i)] += (d >> i) & 1;
        inside = inside && r[static_cast<std::size_t>(i)] <= cdr.frame.size[i];
      }
      if (inside && (w < 0) != (sample(r) < 0)) ++crossings;
    }
    int i = 0;
    for (; i < n; ++i) {
      if (++p[static_cast<std::size_t>(i)] <= cdr.frame.size[i]) break;
      p[static_cast<std::size_t>(i)] = -1;
    }
    if (i == n) break;
  }
  if (crossings != edges.size()) {
    why = std::to_string(crossings) + " sign-changing lattice edges, " +
          std::to_string(edges.size()) + " vertices";
    return false;
  }
  return true;
}

/// Everything a CDR mesh must satisfy; `expected_volume_sign` is +1 for a bounded interior.
template <int n>
void expect_good_mesh(const Mesh<n>& mesh, const Cdr<n>& cdr, bool self_intersections,
                      const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_FALSE(mesh.simplices.empty());
  const MeshReport r = check_mesh<n>(mesh, {.self_intersections = self_intersections});
  const std::string problems = r.problems.empty() ? "" : r.problems.front();
  EXPECT_TRUE(r.closed()) << problems;
  EXPECT_TRUE(r.manifold()) << problems;
  EXPECT_EQ(r.misoriented_faces, 0) << problems;
  EXPECT_EQ(r.degenerate, 0) << problems;
  if (cdr.surround > 0) {
    EXPECT_GT(r.volume, 0) << "a bounded interior encloses a positive volume";
  } else {
    EXPECT_LT(r.volume, 0) << "an unbounded interior: the normals point into the bounded exterior";
  }
  if (self_intersections && n == 3) {
    EXPECT_EQ(r.self_intersections, 0) << problems;
  }
  const Independent ind = independent_check(mesh);
  EXPECT_TRUE(ind.closed_oriented) << ind.why;
  EXPECT_TRUE(ind.manifold) << ind.why;
  EXPECT_EQ(ind.euler, r.euler);
  EXPECT_TRUE(vertices_off_lattice<n>(mesh, cdr.frame));
  std::string off_zero;
  EXPECT_TRUE(vertices_at_interpolant_zero<n>(mesh, cdr, off_zero)) << off_zero;
  if constexpr (n == 3) {
    EXPECT_EQ(r.euler, lattice_euler(cdr)) << "χ predicted from the CDR";
  }
  if constexpr (n == 2) {
    EXPECT_EQ(r.euler, 0);
    if (self_intersections) {
      EXPECT_EQ(segment_intersections(mesh), 0);
    }
  }
  if constexpr (n == 4) {
    EXPECT_EQ(r.euler, 0) << "a closed 3-manifold has χ = 0";
  }
}

// ---- fixtures ---------------------------------------------------------------------------------

constexpr const char* kTestBall =
    R"({"dimension": 3, "domain": {"min": [0, 0, 0], "max": [16, 16, 16]},
        "shape": {"ball": {"center": [8, 8, 8], "radius": 5}}})";

Cdr<3> test_ball(int res, int bits, bool complement = false) {
  nlohmann::json scene = nlohmann::json::parse(kTestBall);
  if (complement) scene["shape"] = {{"complement", scene["shape"]}};
  const Scene<3> s = parse_scene_as<3>(scene.dump(), "test ball");
  const double sigma = 1.0 / res;
  return to_cdr<3>(s.shape, frame_covering<3>(*s.domain, sigma),
                   Quant::from_delta(2 * sigma, bits));
}

template <int n>
Cdr<n> cdr_of(const nlohmann::json& scene, double sigma, int bits = 8) {
  const Shape<n> shape = shape_of<n>(scene);
  const Quant q = Quant::from_delta(2 * sigma, bits);
  return to_cdr<n>(shape, frame_for<n>(shape, sigma, q.delta() + 2 * sigma), q);
}

/// The CDR restricted to the cells lo ≤ p < hi (same surround): parts of the shape now cross the
/// domain's border, and the surround layer must close them.
Cdr<3> crop(const Cdr<3>& cdr, const Index<3>& lo, const Index<3>& hi) {
  Cdr<3> out;
  Vec<3> origin;
  Index<3> size;
  for (int i = 0; i < 3; ++i) {
    origin[i] = cdr.frame.origin[i] + static_cast<double>(lo[i]) * cdr.frame.sigma;
    size[i] = hi[i] - lo[i];
  }
  out.frame = Frame<3>::make(cdr.frame.sigma, origin, size);
  out.quant = cdr.quant;
  out.surround = cdr.surround;
  out.grid = Grid<3>(size, cdr.grid.value_bytes(), cdr.surround);
  for (std::int64_t z = 0; z < size[2]; ++z)
    for (std::int64_t y = 0; y < size[1]; ++y)
      for (std::int64_t x = 0; x < size[0]; ++x)
        out.grid.set(Index<3>{{x, y, z}}, cdr.value(Index<3>{{x + lo[0], y + lo[1], z + lo[2]}}));
  return out;
}

/// A CDR of random values (many zeros, arbitrary sign patterns: thin walls, point contacts).
template <int n>
Cdr<n> random_values(std::mt19937_64& rng, std::int64_t side, std::int32_t surround_sign) {
  Cdr<n> cdr;
  Index<n> size;
  for (int i = 0; i < n; ++i) size[i] = side;
  cdr.frame = Frame<n>::make(0.5, Vec<n>{}, size);
  cdr.quant = Quant::make(0.25, 2, 3);
  cdr.surround = surround_sign * 2;
  cdr.grid = Grid<n>(size, 1, cdr.surround);
  Index<n> p{};
  while (true) {
    cdr.grid.set(p, static_cast<std::int32_t>(rng() % 5) - 2);
    int i = 0;
    for (; i < n; ++i) {
      if (++p[i] < side) break;
      p[i] = 0;
    }
    if (i == n) break;
  }
  return cdr;
}

// ---- tests ------------------------------------------------------------------------------------

TEST(CdrToMesh, TestBallAtEverySizeAndWidth) {
  std::vector<int> resolutions{1, 2, 4, 8};
  if (full_run()) resolutions.insert(resolutions.end(), {16, 32});
  for (const int res : resolutions) {
    for (const int bits : {2, 4, 8, 16}) {
      const Cdr<3> cdr = test_ball(res, bits);
      const Mesh<3> mesh = to_mesh<3>(cdr);
      const std::string what = "1/sigma " + std::to_string(res) + " b " + std::to_string(bits);
      SCOPED_TRACE(what);
      const MeshReport r = check_mesh<3>(mesh, {.self_intersections = res <= 4});
      EXPECT_TRUE(r.ok()) << (r.problems.empty() ? "" : r.problems.front());
      EXPECT_EQ(r.euler, 2);
      const Independent ind = independent_check(mesh);
      EXPECT_TRUE(ind.closed_oriented && ind.manifold) << ind.why;
      EXPECT_EQ(ind.euler, 2);
      if (res <= 4) expect_good_mesh<3>(mesh, cdr, res <= 4, what);
      std::printf("[ info ] ball 1/sigma=%d b=%d: %zu vertices, %zu triangles, volume %.6f\n", res,
                  bits, mesh.vertices.size(), mesh.simplices.size(), r.volume);
    }
  }
}

TEST(CdrToMesh, RandomCsgScenes) {
  auto rng = rng_for(71);
  SCOPED_TRACE(seed_note());
  const std::size_t count = cases(50, 200);
  std::size_t cropped = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const nlohmann::json scene = rasterizable_csg_scene<3>(rng);
    const double sigma = (rng() % 2) ? 1.0 : 0.5;
    const int bits = 2 + 2 * static_cast<int>(rng() % 4);
    Cdr<3> cdr = cdr_of<3>(scene, sigma, bits);
    const std::string what = "scene " + std::to_string(k) + " sigma " + std::to_string(sigma) +
                             " b " + std::to_string(bits) + ": " + scene.dump();
    // Every third scene loses a random slab on two sides: its parts cross the domain border.
    if (k % 3 == 2) {
      Index<3> lo, hi;
      for (int i = 0; i < 3; ++i) {
        lo[i] = static_cast<std::int64_t>(rng() %
                                          static_cast<std::uint64_t>(cdr.frame.size[i] / 3 + 1));
        hi[i] =
            cdr.frame.size[i] - static_cast<std::int64_t>(
                                    rng() % static_cast<std::uint64_t>(cdr.frame.size[i] / 3 + 1));
      }
      cdr = crop(cdr, lo, hi);
      ++cropped;
    }
    const Mesh<3> mesh = to_mesh<3>(cdr);
    if (mesh.simplices.empty()) continue;  // the shape may miss the lattice entirely
    expect_good_mesh<3>(mesh, cdr, cdr.frame.cell_count() <= 40 * 40 * 40, what);
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(cropped, 0u);
}

TEST(CdrToMesh, KnownTopologies) {
  struct Case {
    const char* name;
    const char* shape;
    std::int64_t euler;
  };
  const Case cases_[] = {
      {"torus",
       R"({"torus": {"center": [8, 8, 8], "axis": [0.3, 0.2, 1], "major": 5, "minor": 1.5}})", 0},
      {"two disjoint balls",
       R"({"union": [{"ball": {"center": [4, 8, 8], "radius": 3}}, {"ball": {"center": [12, 8.3, 8], "radius": 3}}]})",
       4},
      {"balls touching at a point",
       R"({"union": [{"ball": {"center": [5, 8, 8], "radius": 3}}, {"ball": {"center": [11, 8, 8], "radius": 3}}]})",
       -1},
      {"plate thinner than sigma", R"({"box": {"center": [8, 8, 8.25], "half": [5, 4, 0.2]}})", 2},
      {"shell thinner than sigma",
       R"({"difference": [{"ball": {"center": [8, 8, 8], "radius": 5}}, {"ball": {"center": [8, 8, 8], "radius": 4.85}}]})",
       -1},
      {"ball with a cavity",
       R"({"difference": [{"ball": {"center": [8, 8, 8], "radius": 6}}, {"ball": {"center": [8, 8, 8], "radius": 3}}]})",
       4},
  };
  for (const Case& c : cases_) {
    for (const double sigma : {0.5, 0.25}) {
      const nlohmann::json scene = {{"dimension", 3}, {"shape", nlohmann::json::parse(c.shape)}};
      const Cdr<3> cdr = cdr_of<3>(scene, sigma);
      const Mesh<3> mesh = to_mesh<3>(cdr);
      const std::string what = std::string(c.name) + " sigma " + std::to_string(sigma);
      expect_good_mesh<3>(mesh, cdr, sigma == 0.5, what);
      if (c.euler != -1) {
        EXPECT_EQ(check_mesh<3>(mesh).euler, c.euler) << what;
      }
    }
  }
}

TEST(CdrToMesh, GridAlignedBoxWithManyZeroCells) {
  // Faces at 4.25 and 11.75: through the centres (k + ½)·σ of σ = 0.5 — the failure mode of
  // scikit-image issue 8116 (values exactly 0 on the surface).
  struct Case {
    const char* shape;
    bool empty;  // every cell ≥ 0: the zero rule makes the lattice all positive
  };
  for (const Case& c :
       {Case{R"({"box": {"center": [8, 8, 8], "half": [3.75, 3.75, 3.75]}})", false},
        Case{R"({"box": {"center": [8, 8, 8], "half": [3.75, 2.25, 0.75]}})", false},
        Case{R"({"box": {"center": [8, 8, 8.25], "half": [3.75, 2.25, 0.5]}})", false},
        Case{R"({"box": {"center": [8, 8, 8.25], "half": [3.75, 2.25, 0]}})", true}}) {
    const nlohmann::json scene = {{"dimension", 3}, {"shape", nlohmann::json::parse(c.shape)}};
    const Cdr<3> cdr = cdr_of<3>(scene, 0.5);
    std::int64_t zeros = 0;
    for (std::int64_t z = 0; z < cdr.frame.size[2]; ++z)
      for (std::int64_t y = 0; y < cdr.frame.size[1]; ++y)
        for (std::int64_t x = 0; x < cdr.frame.size[0]; ++x)
          zeros += cdr.value(Index<3>{{x, y, z}}) == 0;
    EXPECT_GT(zeros, 50) << c.shape;
    const Mesh<3> mesh = to_mesh<3>(cdr);
    EXPECT_EQ(mesh.simplices.empty(), c.empty) << c.shape;
    if (c.empty) continue;
    expect_good_mesh<3>(mesh, cdr, true, c.shape);
    EXPECT_EQ(check_mesh<3>(mesh).euler, 2) << c.shape;
  }
}

/// Random values have no band to speak of: mesh them whatever δ is (the topology claims hold for
/// any values; only vertex placement needs δ ≥ σ√n).
template <int n>
Mesh<n> any_band_mesh(const Cdr<n>& cdr) {
  MeshOptions options;
  options.allow_thin_band = true;
  return to_mesh<n>(cdr, options);
}

TEST(CdrToMesh, ThinBandsAreRefusedUnlessAllowed) {
  const Cdr<3> thin = test_ball(2, 8);  // δ = 2σ ≥ σ√3: fine
  EXPECT_FALSE(thin_band<3>(thin));
  Cdr<3> narrow = thin;
  narrow.quant = Quant::from_delta(thin.frame.sigma * 1.5, 8);  // δ = 1.5σ < σ√3
  ASSERT_TRUE(thin_band<3>(narrow));
  EXPECT_THROW((void)to_mesh<3>(narrow), Error);
  try {
    (void)to_mesh<3>(narrow);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("delta 0.75 < sigma*sqrt(3)"), std::string::npos)
        << e.what();
  }
  EXPECT_GT(any_band_mesh<3>(narrow).simplices.size(), 0u);
}

TEST(CdrToMesh, RandomValuesGiveManifolds) {
  auto rng = rng_for(72);
  SCOPED_TRACE(seed_note());
  for (std::size_t k = 0; k < cases(12, 60); ++k) {
    const std::int32_t sign = k % 2 ? -1 : 1;
    const Cdr<3> c3 = random_values<3>(rng, 3 + static_cast<std::int64_t>(rng() % 10), sign);
    expect_good_mesh<3>(any_band_mesh<3>(c3), c3, true, "3-D random values " + std::to_string(k));
    const Cdr<2> c2 = random_values<2>(rng, 3 + static_cast<std::int64_t>(rng() % 20), sign);
    expect_good_mesh<2>(any_band_mesh<2>(c2), c2, true, "2-D random values " + std::to_string(k));
    const Cdr<4> c4 = random_values<4>(rng, 2 + static_cast<std::int64_t>(rng() % 4), sign);
    expect_good_mesh<4>(any_band_mesh<4>(c4), c4, false, "4-D random values " + std::to_string(k));
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(CdrToMesh, TwoDimensionalScenesGiveSimplePolygons) {
  auto rng = rng_for(73);
  SCOPED_TRACE(seed_note());
  {
    const Cdr<2> disk = cdr_of<2>(nlohmann::json::parse(kDiskScene), 0.25);
    const Mesh<2> mesh = to_mesh<2>(disk);
    expect_good_mesh<2>(mesh, disk, true, "disk");
    const double area = check_mesh<2>(mesh).volume;
    EXPECT_NEAR(area, std::numbers::pi * 25, 0.02 * std::numbers::pi * 25);
  }
  for (std::size_t k = 0; k < cases(20, 100); ++k) {
    const nlohmann::json scene = rasterizable_csg_scene<2>(rng);
    const double sigma = (rng() % 2) ? 0.5 : 0.125;
    const Cdr<2> cdr = cdr_of<2>(scene, sigma, 2 + 2 * static_cast<int>(rng() % 4));
    const Mesh<2> mesh = to_mesh<2>(cdr);
    if (mesh.simplices.empty()) continue;
    expect_good_mesh<2>(mesh, cdr, true, "2-D scene " + std::to_string(k) + ": " + scene.dump());
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(CdrToMesh, FourDimensionalBallIsAClosedThreeManifold) {
  const nlohmann::json scene = nlohmann::json::parse(
      R"({"dimension": 4, "shape": {"ball": {"center": [8, 8, 8, 8], "radius": 3.3}}})");
  std::vector<double> errors;
  for (const double sigma : full_run() ? std::vector<double>{1.0, 0.5} : std::vector<double>{1.0}) {
    const Cdr<4> cdr = cdr_of<4>(scene, sigma);
    const Mesh<4> mesh = to_mesh<4>(cdr);
    expect_good_mesh<4>(mesh, cdr, false, "4-D ball sigma " + std::to_string(sigma));
    const double exact = std::numbers::pi * std::numbers::pi / 2 * std::pow(3.3, 4);
    const MeshReport r = check_mesh<4>(mesh);
    std::printf(
        "[ info ] 4-D ball sigma=%g: %zu vertices, %zu tetrahedra, volume %.4f (exact %.4f)\n",
        sigma, mesh.vertices.size(), mesh.simplices.size(), r.volume, exact);
    EXPECT_NEAR(r.volume, exact, 0.1 * exact);  // σ = 1: the radius is 3.3 cells
    errors.push_back(std::abs(r.volume - exact) / exact);
  }
  // Issue 18, item 8: the error converges (order 2 expected; asserted: halving σ divides it by
  // at least 3, order ≥ log₂ 3).
  if (errors.size() == 2) {
    EXPECT_LT(errors[1], errors[0] / 3);
  }
}

TEST(CdrToMesh, EnclosedVolumeConverges) {
  // Marching simplices on a piecewise-linear interpolant of (quantised) distances: the volume
  // error should fall like σ² (the quantum γ = 2σ/127 adds O(σ/127)). Asserted: it falls at every
  // halving of σ from 1/σ = 2 on, and the order fitted over the run, log₂(e(2)/e(16)) / 3, is at
  // least 1.8 (the expected order 2 less 10 %; issue 18: it used to accept order 1).
  const double exact = 4.0 / 3.0 * std::numbers::pi * 125.0;
  std::vector<std::pair<int, double>> errors;
  for (const int res : {1, 2, 4, 8, 16}) {
    const Mesh<3> mesh = to_mesh<3>(test_ball(res, 8));
    const double e = std::abs(mesh_volume<3>(mesh) - exact) / exact;
    errors.emplace_back(res, e);
    std::printf("[ info ] ball 1/sigma=%d: relative volume error %.3e\n", res, e);
  }
  for (std::size_t k = 2; k < errors.size(); ++k)
    EXPECT_LT(errors[k].second, errors[k - 1].second) << "1/sigma " << errors[k].first;
  const double order = std::log2(errors[1].second / errors.back().second) / 3.0;
  std::printf("[ info ] fitted order %.2f\n", order);
  EXPECT_GE(order, 1.8);
}

TEST(CdrToMesh, SameBytesForAnyThreadCount) {
  auto rng = rng_for(74);
  std::vector<Cdr<3>> inputs{test_ball(8, 8), cdr_of<3>(rasterizable_csg_scene<3>(rng), 0.25)};
  for (const Cdr<3>& cdr : inputs) {
    const Mesh<3> a = to_mesh<3>(cdr, MeshOptions{.exec = {.threads = 1}});
    const Mesh<3> b = to_mesh<3>(cdr, MeshOptions{.exec = {.threads = 2}});
    const Mesh<3> c = to_mesh<3>(cdr, MeshOptions{.exec = {.threads = 0}});
    ASSERT_EQ(a.vertices.size(), b.vertices.size());
    ASSERT_EQ(a.simplices.size(), b.simplices.size());
    EXPECT_EQ(std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(Vec<3>)),
              0);
    EXPECT_EQ(std::memcmp(a.simplices.data(), b.simplices.data(),
                          a.simplices.size() * sizeof(Mesh<3>::Simplex)),
              0);
    EXPECT_TRUE(a.vertices == c.vertices && a.simplices == c.simplices);
    for (const int threads : {3, 7}) {  // issue 18: counts that do not divide the work evenly
      const Mesh<3> d = to_mesh<3>(cdr, MeshOptions{.exec = {.threads = threads}});
      EXPECT_TRUE(a.vertices == d.vertices && a.simplices == d.simplices) << threads << " threads";
    }
  }
  const Cdr<4> c4 = cdr_of<4>(
      nlohmann::json::parse(
          R"({"dimension": 4, "shape": {"ball": {"center": [8, 8, 8, 8], "radius": 3.3}}})"),
      1.0);
  const Mesh<4> a4 = to_mesh<4>(c4, MeshOptions{.exec = {.threads = 1}}),
                b4 = to_mesh<4>(c4, MeshOptions{.exec = {.threads = 2}});
  EXPECT_TRUE(a4.vertices == b4.vertices && a4.simplices == b4.simplices);
}

/// The same values stored at `width` bytes a value: cells equal to the surround stay in uniform
/// tiles, every other cell is set, so tiles of one value (the interior) are stored dense.
template <int n>
Cdr<n> restored(const Cdr<n>& cdr, int width) {
  Cdr<n> out = cdr;
  out.grid = Grid<n>(cdr.frame.size, width, cdr.surround);
  Index<n> p{};
  while (true) {
    if (cdr.value(p) != cdr.surround) out.grid.set(p, cdr.value(p));
    int i = 0;
    for (; i < n; ++i) {
      if (++p[i] < cdr.frame.size[i]) break;
      p[i] = 0;
    }
    if (i == n) break;
  }
  return out;
}

// Issue 19: blocks are decoded from the tiles' stored form at each width (int8, int16, int32),
// uniform and dense, whole and partial at the domain's border: the mesh depends on the values
// alone, so every width and tiling must give the same bytes.
TEST(CdrToMesh, SameBytesForEveryStoredWidth) {
  auto rng = rng_for(75);
  SCOPED_TRACE(seed_note());
  const Cdr<3> ball = crop(test_ball(4, 8), Index<3>{{3, 5, 9}}, Index<3>{{51, 58, 62}});
  const Mesh<3> a = to_mesh<3>(ball);
  ASSERT_GT(a.simplices.size(), 1000u);
  EXPECT_TRUE(check_mesh<3>(a).ok());
  for (const int width : {1, 2, 4}) {
    const Mesh<3> b = to_mesh<3>(restored(ball, width));
    EXPECT_TRUE(a.vertices == b.vertices && a.simplices == b.simplices) << width << " bytes";
  }
  const Cdr<2> square = random_values<2>(rng, 29, -1);
  const Mesh<2> a2 = any_band_mesh<2>(square);
  ASSERT_GT(a2.simplices.size(), 100u);
  const Cdr<4> hyper = random_values<4>(rng, 11, 1);
  const Mesh<4> a4 = any_band_mesh<4>(hyper);
  ASSERT_GT(a4.simplices.size(), 100u);
  for (const int width : {2, 4}) {
    const Mesh<2> b2 = any_band_mesh<2>(restored(square, width));
    EXPECT_TRUE(a2.vertices == b2.vertices && a2.simplices == b2.simplices) << width << " bytes";
    const Mesh<4> b4 = any_band_mesh<4>(restored(hyper, width));
    EXPECT_TRUE(a4.vertices == b4.vertices && a4.simplices == b4.simplices) << width << " bytes";
  }
}

TEST(CdrToMesh, InteriorSurroundComplement) {
  const Cdr<3> ball = test_ball(4, 8);
  const Cdr<3> outside = test_ball(4, 8, /*complement=*/true);
  ASSERT_LT(outside.surround, 0);
  const Mesh<3> mesh = to_mesh<3>(outside);
  expect_good_mesh<3>(mesh, outside, true, "complement of the test ball");
  EXPECT_EQ(check_mesh<3>(mesh).euler, 2);
  const double v_in = mesh_volume<3>(to_mesh<3>(ball)), v_out = mesh_volume<3>(mesh);
  EXPECT_NEAR(-v_out, v_in, 0.01 * v_in) << "the same sphere, turned inside out";
}

// The checks of this file must bite: hand-broken meshes.
TEST(CdrToMesh, IndependentChecksCatchBrokenMeshes) {
  const Cdr<3> cdr = test_ball(2, 8);
  const Mesh<3> good = to_mesh<3>(cdr);
  ASSERT_TRUE(independent_check(good).closed_oriented);
  ASSERT_EQ(lattice_euler(cdr), 2);
  {
    Mesh<3> m = good;
    std::swap(m.simplices[5][0], m.simplices[5][1]);  // one flipped triangle
    EXPECT_FALSE(independent_check(m).closed_oriented);
  }
  {
    Mesh<3> m = good;
    m.simplices.pop_back();  // a hole
    EXPECT_FALSE(independent_check(m).closed_oriented);
  }
  {
    // A vertex off the interpolant's zero by a thousandth of a cell, or a vertex missing.
    std::string why;
    ASSERT_TRUE(vertices_at_interpolant_zero<3>(good, cdr, why)) << why;
    Mesh<3> m = good;
    m.vertices[7][0] += cdr.frame.sigma / 1000;
    EXPECT_FALSE(vertices_at_interpolant_zero<3>(m, cdr, why));
    m = good;
    m.vertices.pop_back();
    EXPECT_FALSE(vertices_at_interpolant_zero<3>(m, cdr, why));
    EXPECT_NE(why.find("sign-changing lattice edges"), std::string::npos) << why;
  }
  {
    // Two spheres glued at one vertex: closed and oriented, but not a manifold there.
    Mesh<3> m = good;
    const auto nv = static_cast<std::uint32_t>(good.vertices.size());
    for (const auto& v : good.vertices) m.vertices.push_back(v);
    for (const auto& s : good.simplices) {
      Mesh<3>::Simplex t = s;
      for (auto& x : t)
        if (x != 0) x += nv;
      m.simplices.push_back(t);
    }
    const Independent r = independent_check(m);
    EXPECT_TRUE(r.closed_oriented);
    EXPECT_FALSE(r.manifold);
  }
  {
    Mesh<2> m;  // a bow tie: closed and oriented, but crossing itself
    m.vertices = {Vec<2>{{0, 0}}, Vec<2>{{1, 1}}, Vec<2>{{1, 0}}, Vec<2>{{0, 1}}};
    m.simplices = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
    EXPECT_TRUE(independent_check(m).closed_oriented);
    EXPECT_EQ(segment_intersections(m), 1);
  }
  {
    std::mt19937_64 g(5);
    Mesh<4> m = any_band_mesh<4>(random_values<4>(g, 3, 1));
    ASSERT_TRUE(independent_check(m).closed_oriented);
    std::swap(m.simplices[0][0], m.simplices[0][1]);
    EXPECT_FALSE(independent_check(m).closed_oriented);
  }
  {
    // 4-D: the vertex-link test sees a pinch. Two copies of a closed 3-manifold glued at one
    // vertex are closed and oriented, but that vertex's link is two spheres.
    std::mt19937_64 g(5);
    const Mesh<4> one = any_band_mesh<4>(random_values<4>(g, 3, 1));
    ASSERT_FALSE(one.simplices.empty());
    const Independent single = independent_check(one);
    ASSERT_TRUE(single.closed_oriented && single.manifold) << single.why;
    const std::uint32_t pinch = one.simplices[0][0];
    Mesh<4> m = one;
    const auto nv = static_cast<std::uint32_t>(one.vertices.size());
    for (const auto& v : one.vertices) m.vertices.push_back(v);
    for (const auto& s : one.simplices) {
      Mesh<4>::Simplex t = s;
      for (auto& x : t)
        if (x != pinch) x += nv;
      m.simplices.push_back(t);
    }
    const Independent r = independent_check(m);
    EXPECT_TRUE(r.closed_oriented) << r.why;
    EXPECT_FALSE(r.manifold);
  }
  {
    // The χ prediction sees a changed value: an extra negative cell far from the ball.
    Cdr<3> two = cdr;
    two.grid.set(Index<3>{{1, 1, 1}}, -3);
    EXPECT_EQ(lattice_euler(two), 4);
    EXPECT_EQ(check_mesh<3>(to_mesh<3>(two)).euler, 4);
  }
}

}  // namespace
}  // namespace cedar::test
