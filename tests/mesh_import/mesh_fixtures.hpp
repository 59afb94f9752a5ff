#pragma once
// Closed test meshes for issue 13 (docs/mesh_import.md): icospheres and radially jittered
// (possibly self-overlapping) star-shaped spheres, tori, boxes, and the edits that must not change
// the solid — duplicated vertices, zero-area triangles from edge splits without T-junctions, a
// duplicated triangle pair of opposite orientation — with coordinates rounded to multiples of
// 2⁻⁸ (so that midpoints and the oracle's rationals stay exact and small).

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "cedar/frame.hpp"
#include "cedar/mesh.hpp"
#include "oracles/mesh_oracle.hpp"

namespace cedar::test {

/// A cell's exact centre o + σ(p + ½) (doubles are exact rationals) and its double approximation.
inline oracle::QPoint exact_centre(const Frame<3>& f, const Index<3>& p) {
  const auto axis = [&](int i) -> oracle::Q {  // a Q, not a GMP expression of temporaries
    return oracle::Q(f.origin[i]) + oracle::Q(f.sigma) * (oracle::Q(p[i]) + oracle::Q(1, 2));
  };
  return {axis(0), axis(1), axis(2)};
}
inline oracle::DPoint approx(const oracle::QPoint& q) {
  return {q.x.get_d(), q.y.get_d(), q.z.get_d()};
}

/// "cell (x, y, z) value u", for failure messages.
inline std::string where(const Index<3>& p, std::int32_t u) {
  return "cell (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " +
         std::to_string(p[2]) + ") value " + std::to_string(u);
}

/// Every cell of the domain and a one-cell ring outside it (the surround's claim).
template <class F>
void for_each_cell_and_ring(const Frame<3>& f, F&& body) {
  for (std::int64_t z = -1; z <= f.size[2]; ++z)
    for (std::int64_t y = -1; y <= f.size[1]; ++y)
      for (std::int64_t x = -1; x <= f.size[0]; ++x) body(Index<3>{x, y, z});
}

inline double dyadic(double x, double unit = 1.0 / 256) {
  return std::round(x / unit) * unit;
}

/// The icosahedron subdivided `levels` times, projected on the sphere of `radius` about `centre`,
/// outward (20·4^levels triangles). `jitter` > 0 scales each vertex's radius by a random factor
/// in [1 − jitter, 1 + jitter] (the mesh stays closed; it may overlap itself).
inline Mesh<3> icosphere(int levels, double radius, const Vec<3>& centre, double jitter = 0.0,
                         std::mt19937_64* rng = nullptr, double unit = 1.0 / 256) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec<3>> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                           {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                           {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::uint32_t, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& p : v) {
    const double l = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int i = 0; i < 3; ++i) p[i] /= l;
  }
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    const auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      Vec<3> m;
      for (int i = 0; i < 3; ++i) m[i] = (v[a][i] + v[b][i]) / 2;
      const double l = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
      for (int i = 0; i < 3; ++i) m[i] /= l;
      v.push_back(m);
      return mid[key] = static_cast<std::uint32_t>(v.size() - 1);
    };
    std::vector<std::array<std::uint32_t, 3>> g;
    for (const auto& [a, b, c] : f) {
      const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      g.push_back({a, ab, ca});
      g.push_back({b, bc, ab});
      g.push_back({c, ca, bc});
      g.push_back({ab, bc, ca});
    }
    f = std::move(g);
  }
  Mesh<3> mesh;
  std::uniform_real_distribution<double> u(1.0 - jitter, 1.0 + jitter);
  for (const auto& p : v) {
    const double r = radius * (jitter > 0 && rng ? u(*rng) : 1.0);
    Vec<3> q;
    for (int i = 0; i < 3; ++i)
      q[i] = unit > 0 ? dyadic(centre[i] + r * p[i], unit) : centre[i] + r * p[i];
    mesh.vertices.push_back(q);
  }
  for (const auto& tri : f) mesh.simplices.push_back(tri);
  return mesh;
}

/// A torus about the z axis (major radius R, minor r), outward, nu × nv quads split in two.
inline Mesh<3> torus(double R, double r, int nu, int nv, const Vec<3>& centre) {
  Mesh<3> mesh;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double a = 2 * std::numbers::pi * i / nu, b = 2 * std::numbers::pi * j / nv;
      mesh.vertices.push_back({dyadic(centre[0] + (R + r * std::cos(b)) * std::cos(a)),
                               dyadic(centre[1] + (R + r * std::cos(b)) * std::sin(a)),
                               dyadic(centre[2] + r * std::sin(b))});
    }
  const auto id = [&](int i, int j) {
    return static_cast<std::uint32_t>(((i + nu) % nu) * nv + (j + nv) % nv);
  };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      mesh.simplices.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.simplices.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return mesh;
}

/// The box [lo, hi], outward, 12 triangles.
inline Mesh<3> box_mesh(const Vec<3>& lo, const Vec<3>& hi) {
  Mesh<3> mesh;
  for (int k = 0; k < 8; ++k)
    mesh.vertices.push_back({k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]});
  const std::uint32_t faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : faces) {
    mesh.simplices.push_back({q[0], q[1], q[2]});
    mesh.simplices.push_back({q[0], q[2], q[3]});
  }
  return mesh;
}

/// The union of the meshes' triangles (the solid of the union under the non-zero rule is the
/// union of the solids when each is outward).
inline Mesh<3> combine(const Mesh<3>& a, const Mesh<3>& b) {
  Mesh<3> m = a;
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto s : b.simplices) {
    for (auto& k : s) k += base;
    m.simplices.push_back(s);
  }
  return m;
}

/// The mesh with every triangle reversed (inward).
inline Mesh<3> reversed(Mesh<3> m) {
  for (auto& s : m.simplices) std::swap(s[1], s[2]);
  return m;
}

/// Every vertex duplicated once, and each triangle using either copy at random.
inline Mesh<3> with_duplicate_vertices(const Mesh<3>& m, std::mt19937_64& rng) {
  Mesh<3> r = m;
  const auto n = static_cast<std::uint32_t>(m.vertices.size());
  r.vertices.insert(r.vertices.end(), m.vertices.begin(), m.vertices.end());
  for (auto& s : r.simplices)
    for (auto& k : s)
      if (rng() & 1) k += n;
  return r;
}

/// Splits the edge a → b of triangle t at its midpoint m: t = (a, b, c) stays, its neighbour
/// (b, a, d) becomes (b, m, d), (m, a, d), and the zero-area triangle (a, m, b) closes the gap —
/// closed, no T-junction left open, one exactly collinear triangle.
inline Mesh<3> with_zero_area_triangle(Mesh<3> m, std::size_t t) {
  const auto s = m.simplices[t];
  const std::uint32_t a = s[0], b = s[1];
  for (std::size_t k = 0; k < m.simplices.size(); ++k) {
    auto& o = m.simplices[k];
    for (int e = 0; e < 3; ++e) {
      if (o[static_cast<std::size_t>(e)] == b && o[static_cast<std::size_t>((e + 1) % 3)] == a) {
        const std::uint32_t d = o[static_cast<std::size_t>((e + 2) % 3)];
        Vec<3> mid;
        for (int i = 0; i < 3; ++i) mid[i] = (m.vertices[a][i] + m.vertices[b][i]) / 2;
        m.vertices.push_back(mid);
        const auto mi = static_cast<std::uint32_t>(m.vertices.size() - 1);
        o = {b, mi, d};
        m.simplices.push_back({mi, a, d});
        m.simplices.push_back({a, mi, b});
        return m;
      }
    }
  }
  return m;
}

/// The mesh with triangle t added twice more, once reversed (libigl #644: the pair cancels).
inline Mesh<3> with_opposite_pair(Mesh<3> m, std::size_t t) {
  auto s = m.simplices[t];
  m.simplices.push_back(s);
  std::swap(s[1], s[2]);
  m.simplices.push_back(s);
  return m;
}

// A random closed mesh of one of the families of the issue.
inline Mesh<3> random_closed_mesh(std::mt19937_64& rng, std::string& what) {
  std::uniform_real_distribution<double> c(-0.3, 0.3);
  const Vec<3> centre{dyadic(c(rng)), dyadic(c(rng)), dyadic(c(rng))};
  Mesh<3> m;
  switch (rng() % 5) {
    case 0:
      what = "icosphere";
      m = icosphere(static_cast<int>(rng() % 2), 0.9, centre);
      break;
    case 1:
      what = "jittered sphere (may overlap itself)";
      m = icosphere(1, 0.8, centre, 0.35, &rng);
      break;
    case 2:
      what = "torus";
      m = torus(0.7, 0.25 + 0.1 * static_cast<double>(rng() % 3), 6 + static_cast<int>(rng() % 5),
                4 + static_cast<int>(rng() % 3), centre);
      break;
    case 3: {
      what = "two overlapping boxes";
      std::uniform_real_distribution<double> h(0.2, 0.7);
      const auto corner = [&](double s) {
        return Vec<3>{dyadic(centre[0] + s * h(rng)), dyadic(centre[1] + s * h(rng)),
                      dyadic(centre[2] + s * h(rng))};
      };
      const Vec<3> lo = corner(-1), hi = corner(1);
      const Vec<3> lo2{lo[0] + 0.25, lo[1] + 0.25, lo[2] + 0.25},
          hi2{hi[0] + 0.25, hi[1] + 0.25, hi[2] + 0.25};
      m = combine(box_mesh(lo, hi), box_mesh(lo2, hi2));
      break;
    }
    default:
      what = "hollow ball (inner shell inward)";
      m = combine(icosphere(1, 0.9, centre), reversed(icosphere(1, 0.45, centre)));
      break;
  }
  switch (rng() % 4) {
    case 0:
      what += ", duplicated vertices";
      m = with_duplicate_vertices(m, rng);
      break;
    case 1:
      what += ", zero-area triangle";
      m = with_zero_area_triangle(m, rng() % m.simplices.size());
      break;
    case 2:
      what += ", opposite triangle pair";
      m = with_opposite_pair(m, rng() % m.simplices.size());
      break;
    default:
      break;
  }
  return m;
}

inline oracle::SoupMesh soup(const Mesh<3>& m) {
  oracle::SoupMesh s;
  for (const auto& v : m.vertices) s.vertices.push_back({v[0], v[1], v[2]});
  for (const auto& t : m.simplices) s.triangles.push_back({t[0], t[1], t[2]});
  return s;
}

}  // namespace cedar::test
