// SPEC §7: the checks a boundary mesh (BMR) must pass — closed, consistently oriented, manifold,
// no degenerate simplices, no self-intersections — and its measures (area, signed volume, Euler
// characteristic). The orientation convention is the one of mesh.hpp.
//
// Rules, in the order check_mesh applies them:
// * A simplex with a vertex index out of range or repeated is degenerate and is left out of the
//   topology (faces, links, Euler characteristic) and of the intersection test. One whose
//   (n−1)-volume is not finite or not above kDegenerateRelative·ℓ^(n−1) (ℓ its longest edge) is
//   degenerate too, but keeps its place in the topology (it is a real simplex of the complex).
// * Closed: every (n−2)-face (2-D a vertex, 3-D an edge, 4-D a triangle) lies on exactly two
//   simplices. Oriented: the two induce opposite orientations on it — simplex (v₀ … v_{n−1})
//   induces (−1)^k (v₀ … v̂_k … v_{n−1}) on the face without v_k — and the volume is > 0.
// * Manifold vertex: its link — the (n−2)-simplices τ with τ ∪ {v} a simplex of the mesh, taken
//   with multiplicity — is a combinatorial (n−2)-sphere, decided recursively: a 0-sphere is two
//   distinct points; a k-sphere (k ≥ 1) repeats no simplex, is connected, and the link of each
//   of its vertices within it is a (k−1)-sphere; for k = 2 its Euler characteristic is 2. So in
//   2-D the link is a pair of points, in 3-D a single circle, in 4-D a single closed connected
//   surface (every vertex of it has a circle around it) that is a sphere. The last condition
//   (χ = 2) is what a vertex of a 3-manifold needs: a torus or a projective plane there would be
//   a cone point, not a manifold point.
// * Euler characteristic: V − E (+ F − T), V the vertices some simplex uses, the intermediate
//   faces counted once each, the simplices as listed.
// * Self-intersections (3-D): pairs of non-degenerate triangles whose closed bounding boxes
//   overlap are found with a uniform grid, then tested exactly (see "exact predicates"). Vertices
//   are identified by their coordinates for this test, so that triangles meeting at duplicated
//   vertices (same position, different index — the BIR extraction's rule) share them. Triangles
//   sharing no vertex intersect when their closed sets meet (touching counts). Sharing a vertex
//   a, they intersect iff their cones at a meet other than in a (the intersection of two convex
//   sets through a is more than {a} iff it is so near a); sharing an edge, iff they are coplanar
//   and on the same side of it; sharing all three, always (coincident triangles).

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/mesh.hpp"

namespace cedar {
namespace {

using detail::format_number;
using std::size_t;
using std::uint32_t;

/// Zero up to rounding: |N| / (n−1)! ≤ 64 ε ℓ^(n−1), ε = 2⁻⁵² (the rounding error of the
/// cofactor normal is a few ε ℓ^(n−1)).
constexpr double kDegenerateRelative = 64 * std::numeric_limits<double>::epsilon();
constexpr int kProblemsPerKind = 5;

constexpr double factorial(int k) {
  double f = 1;
  for (int i = 2; i <= k; ++i) f *= i;
  return f;
}

template <int n>
const char* simplex_noun() {
  return n == 2 ? "segment" : n == 3 ? "triangle" : "tetrahedron";
}
template <int n>
const char* simplices_noun() {
  return n == 2 ? "segments" : n == 3 ? "triangles" : "tetrahedra";
}
template <int n>
const char* face_noun() {
  return n == 2 ? "vertex" : n == 3 ? "edge" : "triangle";
}
template <int n>
const char* measure_noun() {
  return n == 2 ? "length" : n == 3 ? "area" : "volume";
}

template <size_t k>
std::string tuple_text(const std::array<uint32_t, k>& a) {
  if constexpr (k == 1) {
    return std::to_string(a[0]);
  } else {
    std::string s = "(";
    for (size_t i = 0; i < k; ++i) s += (i ? ", " : "") + std::to_string(a[i]);
    return s + ")";
  }
}

// ---- geometry of one simplex ------------------------------------------------------------------

/// det of an m×m matrix, m ≤ 3, rows given.
double det2(double a, double b, double c, double d) {
  return a * d - b * c;
}
double det3(const std::array<std::array<double, 3>, 3>& m) {
  return m[0][0] * det2(m[1][1], m[1][2], m[2][1], m[2][2]) -
         m[0][1] * det2(m[1][0], m[1][2], m[2][0], m[2][2]) +
         m[0][2] * det2(m[1][0], m[1][1], m[2][0], m[2][1]);
}

/// The cofactor normal N of the simplex p (n points): det[X, p₁ − p₀, …] = X · N.
template <int n>
Vec<n> cofactor_normal(const std::array<Vec<n>, n>& p) {
  Vec<n> N;
  if constexpr (n == 2) {
    const double dx = p[1][0] - p[0][0], dy = p[1][1] - p[0][1];
    N[0] = dy;
    N[1] = -dx;
  } else if constexpr (n == 3) {
    const double ax = p[1][0] - p[0][0], ay = p[1][1] - p[0][1], az = p[1][2] - p[0][2];
    const double bx = p[2][0] - p[0][0], by = p[2][1] - p[0][1], bz = p[2][2] - p[0][2];
    N[0] = ay * bz - az * by;
    N[1] = az * bx - ax * bz;
    N[2] = ax * by - ay * bx;
  } else {
    // G is 4×3 (columns p_j − p₀); N_i = (−1)^i det(G without row i).
    std::array<std::array<double, 3>, 4> g;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 3; ++j)
        g[static_cast<size_t>(i)][static_cast<size_t>(j)] =
            p[static_cast<size_t>(j + 1)][i] - p[0][i];
    for (int i = 0; i < 4; ++i) {
      std::array<std::array<double, 3>, 3> m;
      int r = 0;
      for (int row = 0; row < 4; ++row) {
        if (row == i) continue;
        m[static_cast<size_t>(r++)] = g[static_cast<size_t>(row)];
      }
      N[i] = (i % 2 ? -1.0 : 1.0) * det3(m);
    }
  }
  return N;
}

template <int n>
double norm(const Vec<n>& v) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += v[i] * v[i];
  return std::sqrt(s);
}

template <int n>
bool finite(const Vec<n>& v) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

template <int n>
std::array<Vec<n>, n> points_of(const Mesh<n>& mesh, const typename Mesh<n>::Simplex& s) {
  std::array<Vec<n>, n> p;
  for (int j = 0; j < n; ++j) p[static_cast<size_t>(j)] = mesh.vertices[s[static_cast<size_t>(j)]];
  return p;
}

template <int n>
bool in_range(const Mesh<n>& mesh, const typename Mesh<n>::Simplex& s) {
  for (const uint32_t v : s)
    if (v >= mesh.vertices.size()) return false;
  return true;
}

template <int n>
Vec<n> bounding_centre(const Mesh<n>& mesh) {
  Vec<n> lo, hi;
  for (int i = 0; i < n; ++i) {
    lo[i] = std::numeric_limits<double>::infinity();
    hi[i] = -std::numeric_limits<double>::infinity();
  }
  bool any = false;
  for (const Vec<n>& v : mesh.vertices) {
    if (!finite<n>(v)) continue;
    any = true;
    for (int i = 0; i < n; ++i) {
      lo[i] = std::min(lo[i], v[i]);
      hi[i] = std::max(hi[i], v[i]);
    }
  }
  Vec<n> c{};
  if (any)
    for (int i = 0; i < n; ++i) c[i] = lo[i] + (hi[i] - lo[i]) / 2;
  return c;
}

/// det[v₀ − c, …, v_{n−1} − c] = (v₀ − c) · N.
template <int n>
double cone_determinant(const std::array<Vec<n>, n>& p, const Vec<n>& N, const Vec<n>& c) {
  double d = 0;
  for (int i = 0; i < n; ++i) d += (p[0][i] - c[i]) * N[i];
  return d;
}

// ---- exact predicates [Shewchuk 1997] -----------------------------------------------------------
// Signs of orient2d / orient3d: the floating-point value when it exceeds Shewchuk's error bound
// A, otherwise the exact value from expansion arithmetic (two-sum, fma two-product, grow-
// expansion with zero elimination). Round to nearest is the default mode and the library never
// leaves another mode set outside a RoundingScope.

namespace exact {

constexpr double kEps = std::numeric_limits<double>::epsilon() / 2;  // 2⁻⁵³
constexpr double kOrient2Bound = (3.0 + 16.0 * kEps) * kEps;
constexpr double kOrient3Bound = (7.0 + 56.0 * kEps) * kEps;

using Expansion = std::vector<double>;  // nonoverlapping, increasing magnitude, no zeros

inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a;
  const double av = x - bv;
  y = (a - av) + (b - bv);
}

void grow(Expansion& e, double b) {
  if (b == 0) return;
  double q = b;
  size_t out = 0;
  for (size_t i = 0; i < e.size(); ++i) {
    double x, y;
    two_sum(q, e[i], x, y);
    q = x;
    if (y != 0) e[out++] = y;
  }
  e.resize(out);
  if (q != 0) e.push_back(q);
}

Expansion difference(double a, double b) {
  Expansion e;
  grow(e, a);
  grow(e, -b);
  return e;
}

Expansion sum(Expansion a, const Expansion& b) {
  for (const double x : b) grow(a, x);
  return a;
}

Expansion negate(Expansion a) {
  for (double& x : a) x = -x;
  return a;
}

Expansion product(const Expansion& a, const Expansion& b) {
  Expansion r;
  for (const double x : a) {
    for (const double y : b) {
      const double p = x * y;
      const double err = std::fma(x, y, -p);
      grow(r, err);
      grow(r, p);
    }
  }
  return r;
}

int sign(const Expansion& e) {
  if (e.empty()) return 0;
  return e.back() > 0 ? 1 : -1;
}

int sign_of(double x) {
  return (x > 0) - (x < 0);
}

/// sign det[b − a, c − a] for 2-D points.
int orient2(double ax, double ay, double bx, double by, double cx, double cy) {
  const double ux = bx - ax, uy = by - ay, vx = cx - ax, vy = cy - ay;
  const double l = ux * vy, r = uy * vx;
  const double det = l - r;
  const double bound = kOrient2Bound * (std::abs(l) + std::abs(r));
  if (det > bound || -det > bound) return sign_of(det);
  const Expansion eux = difference(bx, ax), euy = difference(by, ay);
  const Expansion evx = difference(cx, ax), evy = difference(cy, ay);
  return sign(sum(product(eux, evy), negate(product(euy, evx))));
}

/// sign det[b − a, c − a, d − a] = sign ((b − a) × (c − a)) · (d − a): positive when d lies on
/// the side the right-hand normal of (a, b, c) points to.
int orient3(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c, const Vec<3>& d) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  const double m0 = vy * wz - vz * wy, m1 = vz * wx - vx * wz, m2 = vx * wy - vy * wx;
  const double det = ux * m0 + uy * m1 + uz * m2;
  const double permanent = std::abs(ux) * (std::abs(vy * wz) + std::abs(vz * wy)) +
                           std::abs(uy) * (std::abs(vz * wx) + std::abs(vx * wz)) +
                           std::abs(uz) * (std::abs(vx * wy) + std::abs(vy * wx));
  const double bound = kOrient3Bound * permanent;
  if (det > bound || -det > bound) return sign_of(det);
  std::array<Expansion, 3> u, v, w;
  for (int i = 0; i < 3; ++i) {
    u[static_cast<size_t>(i)] = difference(b[i], a[i]);
    v[static_cast<size_t>(i)] = difference(c[i], a[i]);
    w[static_cast<size_t>(i)] = difference(d[i], a[i]);
  }
  const auto minor = [&](int i, int j) {  // v_i w_j − v_j w_i
    return sum(product(v[static_cast<size_t>(i)], w[static_cast<size_t>(j)]),
               negate(product(v[static_cast<size_t>(j)], w[static_cast<size_t>(i)])));
  };
  Expansion total = product(u[0], minor(1, 2));
  total = sum(std::move(total), product(u[1], minor(2, 0)));
  total = sum(std::move(total), product(u[2], minor(0, 1)));
  return sign(total);
}

}  // namespace exact

// ---- triangle–triangle intersection -------------------------------------------------------------

using P3 = Vec<3>;

/// Coplanar points are compared in the coordinate plane that drops `axis`, the largest
/// component of a normal of their plane: a bijection of that plane, so orientation signs are
/// those of the plane up to one common sign, and incidences are preserved.
struct Plane2 {
  int axis;
  int orient(const P3& a, const P3& b, const P3& c) const {
    const int i = axis == 0 ? 1 : 0, j = axis == 2 ? 1 : 2;
    return exact::orient2(a[i], a[j], b[i], b[j], c[i], c[j]);
  }
};

Plane2 plane_of(const P3& a, const P3& b, const P3& c) {
  const std::array<Vec<3>, 3> p{a, b, c};
  const Vec<3> N = cofactor_normal<3>(p);
  int axis = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(N[i]) > std::abs(N[axis])) axis = i;
  return {axis};
}

/// Collinear x on the closed segment [a, b] (coordinate-wise betweenness, exact).
bool between(const P3& a, const P3& b, const P3& x) {
  for (int i = 0; i < 3; ++i)
    if (x[i] < std::min(a[i], b[i]) || x[i] > std::max(a[i], b[i])) return false;
  return true;
}

/// Closed coplanar segments [a, b] and [c, d] meet.
bool segments_meet_2d(const Plane2& pl, const P3& a, const P3& b, const P3& c, const P3& d) {
  const int d1 = pl.orient(c, d, a), d2 = pl.orient(c, d, b);
  const int d3 = pl.orient(a, b, c), d4 = pl.orient(a, b, d);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  if (d1 == 0 && between(c, d, a)) return true;
  if (d2 == 0 && between(c, d, b)) return true;
  if (d3 == 0 && between(a, b, c)) return true;
  if (d4 == 0 && between(a, b, d)) return true;
  return false;
}

/// Coplanar x in the closed non-degenerate triangle (p, q, r).
bool in_triangle_2d(const Plane2& pl, const P3& p, const P3& q, const P3& r, const P3& x) {
  const int s = pl.orient(p, q, r);
  return s * pl.orient(p, q, x) >= 0 && s * pl.orient(q, r, x) >= 0 && s * pl.orient(r, p, x) >= 0;
}

/// The closed segment [a, b] meets the closed non-degenerate triangle t; sa, sb are the signs
/// of orient3(t₀, t₁, t₂, a) and (…, b).
bool segment_meets_triangle(const P3& a, const P3& b, int sa, int sb, const std::array<P3, 3>& t) {
  if (sa * sb > 0) return false;
  if (sa == 0 && sb == 0) {
    const Plane2 pl = plane_of(t[0], t[1], t[2]);
    if (in_triangle_2d(pl, t[0], t[1], t[2], a) || in_triangle_2d(pl, t[0], t[1], t[2], b))
      return true;
    for (int k = 0; k < 3; ++k)
      if (segments_meet_2d(pl, a, b, t[static_cast<size_t>(k)],
                           t[static_cast<size_t>((k + 1) % 3)]))
        return true;
    return false;
  }
  // The segment crosses the plane at one point x; x is in t iff it is on the inner side of its
  // three edges: σ·orient3(a, b, tᵢ, tᵢ₊₁) ≥ 0 with σ the sign of the crossing direction.
  const int sigma = sb != 0 ? sb : -sa;
  for (int k = 0; k < 3; ++k) {
    if (sigma *
            exact::orient3(a, b, t[static_cast<size_t>(k)], t[static_cast<size_t>((k + 1) % 3)]) <
        0)
      return false;
  }
  return true;
}

/// The ray from apex a through x lies in the sector of apex a spanned by d and e (coplanar).
bool ray_in_sector_2d(const Plane2& pl, const P3& a, const P3& x, const P3& d, const P3& e) {
  const int s = pl.orient(a, d, e);
  return s * pl.orient(a, d, x) >= 0 && s * pl.orient(a, x, e) >= 0;
}

/// Non-degenerate triangles p = (a, b, c) and q = (a, d, e) sharing only the position a:
/// do they meet other than in a? Iff [b, c] meets the sector a + cone(d − a, e − a).
bool meet_beyond_vertex(const P3& a, const P3& b, const P3& c, const P3& d, const P3& e) {
  const int sb = exact::orient3(a, d, e, b), sc = exact::orient3(a, d, e, c);
  if (sb * sc > 0) return false;
  if (sb == 0 && sc == 0) {  // coplanar: two sectors (< π) meet iff one holds a ray of the other
    const Plane2 pl = plane_of(a, d, e);
    return ray_in_sector_2d(pl, a, b, d, e) || ray_in_sector_2d(pl, a, c, d, e) ||
           ray_in_sector_2d(pl, a, d, b, c) || ray_in_sector_2d(pl, a, e, b, c);
  }
  const int sigma = sc != 0 ? sc : -sb;
  return sigma * exact::orient3(b, c, a, d) >= 0 && sigma * exact::orient3(b, c, e, a) >= 0;
}

struct Triangle {
  std::array<P3, 3> p;
  std::array<uint32_t, 3> id;  // position ids: equal iff the coordinates are equal
};

/// What two non-degenerate triangles share, for the report.
struct Contact {
  bool intersect = false;
  int shared = 0;
};

Contact triangles_intersect(const Triangle& s, const Triangle& t) {
  Contact c;
  std::array<int, 3> in_t{-1, -1, -1};  // in_t[i]: the vertex of t at s's vertex i
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (s.id[static_cast<size_t>(i)] == t.id[static_cast<size_t>(j)]) {
        in_t[static_cast<size_t>(i)] = j;
        ++c.shared;
      }
  if (c.shared == 3) {
    c.intersect = true;
    return c;
  }
  if (c.shared == 2) {
    const int lone = in_t[0] < 0 ? 0 : in_t[1] < 0 ? 1 : 2;  // s's unshared vertex
    const P3& a = s.p[static_cast<size_t>((lone + 1) % 3)];
    const P3& b = s.p[static_cast<size_t>((lone + 2) % 3)];
    const P3& cs = s.p[static_cast<size_t>(lone)];
    int other = 0;
    while (other == in_t[static_cast<size_t>((lone + 1) % 3)] ||
           other == in_t[static_cast<size_t>((lone + 2) % 3)])
      ++other;
    const P3& d = t.p[static_cast<size_t>(other)];
    if (exact::orient3(a, b, cs, d) != 0) return c;  // they meet in the edge only
    const Plane2 pl = plane_of(a, b, cs);
    c.intersect = pl.orient(a, b, cs) == pl.orient(a, b, d);  // folded onto each other
    return c;
  }
  if (c.shared == 1) {
    const int i = in_t[0] >= 0 ? 0 : in_t[1] >= 0 ? 1 : 2;
    const int j = in_t[static_cast<size_t>(i)];
    c.intersect = meet_beyond_vertex(
        s.p[static_cast<size_t>(i)], s.p[static_cast<size_t>((i + 1) % 3)],
        s.p[static_cast<size_t>((i + 2) % 3)], t.p[static_cast<size_t>((j + 1) % 3)],
        t.p[static_cast<size_t>((j + 2) % 3)]);
    return c;
  }
  // No shared vertex: the closed triangles meet iff an edge of one meets the other (the ends
  // of their intersection lie on edges).
  std::array<int, 3> s_side, t_side;
  for (int k = 0; k < 3; ++k) {
    s_side[static_cast<size_t>(k)] =
        exact::orient3(t.p[0], t.p[1], t.p[2], s.p[static_cast<size_t>(k)]);
    t_side[static_cast<size_t>(k)] =
        exact::orient3(s.p[0], s.p[1], s.p[2], t.p[static_cast<size_t>(k)]);
  }
  const auto one_side = [](const std::array<int, 3>& side) {
    return (side[0] > 0 && side[1] > 0 && side[2] > 0) ||
           (side[0] < 0 && side[1] < 0 && side[2] < 0);
  };
  if (one_side(s_side) || one_side(t_side)) return c;
  for (int k = 0; k < 3; ++k) {
    const size_t a = static_cast<size_t>(k), b = static_cast<size_t>((k + 1) % 3);
    if (segment_meets_triangle(s.p[a], s.p[b], s_side[a], s_side[b], t.p) ||
        segment_meets_triangle(t.p[a], t.p[b], t_side[a], t_side[b], s.p)) {
      c.intersect = true;
      return c;
    }
  }
  return c;
}

// ---- links
// ---------------------------------------------------------------------------------------

/// Is the multiset of k-vertex simplices a combinatorial (k−1)-sphere (file comment)? When
/// `why` is given and the answer is no, it says why.
template <size_t k>
bool is_sphere(std::vector<std::array<uint32_t, k>> simplices, std::string* why) {
  if constexpr (k == 1) {
    if (simplices.size() != 2) {
      if (why) *why = std::to_string(simplices.size()) + " points, not 2";
      return false;
    }
    if (simplices[0] == simplices[1]) {
      if (why) *why = "twice the point " + std::to_string(simplices[0][0]);
      return false;
    }
    return true;
  } else {
    const char* noun = k == 2 ? "edge" : "triangle";
    for (auto& s : simplices) std::sort(s.begin(), s.end());
    std::sort(simplices.begin(), simplices.end());
    if (simplices.size() < k + 1) {
      if (why)
        *why = std::to_string(simplices.size()) + " " + noun + (simplices.size() == 1 ? "" : "s");
      return false;
    }
    for (size_t i = 1; i < simplices.size(); ++i) {
      if (simplices[i] == simplices[i - 1]) {
        if (why) *why = std::string("it repeats the ") + noun + " " + tuple_text(simplices[i]);
        return false;
      }
    }
    std::vector<uint32_t> verts;
    for (const auto& s : simplices) verts.insert(verts.end(), s.begin(), s.end());
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    // The link of each vertex within the complex.
    for (const uint32_t w : verts) {
      std::vector<std::array<uint32_t, k - 1>> sub;
      for (const auto& s : simplices) {
        if (std::find(s.begin(), s.end(), w) == s.end()) continue;
        std::array<uint32_t, k - 1> r{};
        size_t m = 0;
        for (const uint32_t x : s)
          if (x != w) r[m++] = x;
        sub.push_back(r);
      }
      std::string inner;
      if (!is_sphere<k - 1>(std::move(sub), why ? &inner : nullptr)) {
        if (why) {
          *why = "around its vertex " + std::to_string(w) + " there " + (k == 2 ? "are " : "is ") +
                 inner + (k == 2 ? " (a circle has 2)" : " (a closed surface has a circle)");
        }
        return false;
      }
    }
    // Connected: union–find over the vertices.
    std::vector<uint32_t> parent(verts.size());
    std::iota(parent.begin(), parent.end(), 0u);
    const auto index = [&](uint32_t v) {
      return static_cast<uint32_t>(std::lower_bound(verts.begin(), verts.end(), v) - verts.begin());
    };
    const auto find = [&](uint32_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    size_t components = verts.size();
    for (const auto& s : simplices) {
      for (size_t i = 1; i < k; ++i) {
        const uint32_t a = find(index(s[0])), b = find(index(s[i]));
        if (a != b) {
          parent[a] = b;
          --components;
        }
      }
    }
    if (components != 1) {
      if (why) *why = std::to_string(components) + (k == 2 ? " circles" : " separate surfaces");
      return false;
    }
    if constexpr (k == 3) {
      std::vector<std::array<uint32_t, 2>> edges;
      for (const auto& s : simplices) {
        edges.push_back({s[0], s[1]});
        edges.push_back({s[0], s[2]});
        edges.push_back({s[1], s[2]});
      }
      std::sort(edges.begin(), edges.end());
      edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
      const auto chi = static_cast<std::int64_t>(verts.size()) -
                       static_cast<std::int64_t>(edges.size()) +
                       static_cast<std::int64_t>(simplices.size());
      if (chi != 2) {
        if (why)
          *why = "a closed surface of Euler characteristic " + std::to_string(chi) +
                 ", not a sphere (2)";
        return false;
      }
    }
    return true;
  }
}

// ---- reporting
// ------------------------------------------------------------------------------------

class Problems {
 public:
  explicit Problems(std::vector<std::string>& out) : out_(out) {}
  /// Adds the message of the kind's count-th problem (0-based) if it is among the first few.
  template <class F>
  void add(int kind, F&& message) {
    if (count_[static_cast<size_t>(kind)]++ < kProblemsPerKind) out_.push_back(message());
  }
  std::int64_t count(int kind) const { return count_[static_cast<size_t>(kind)]; }
  void more(int kind, const std::string& what) {
    const std::int64_t c = count_[static_cast<size_t>(kind)];
    if (c > kProblemsPerKind)
      out_.push_back("... and " + std::to_string(c - kProblemsPerKind) + " more " + what);
  }

 private:
  std::vector<std::string>& out_;
  std::array<std::int64_t, 8> count_{};
};

enum Kind { kOpen, kMisoriented, kNonmanifold, kDegenerate, kIntersection, kUnused };

template <int n>
std::string simplex_text(const Mesh<n>& mesh, size_t s) {
  std::string t = std::string(simplex_noun<n>()) + " " + std::to_string(s) + " (vertices ";
  for (int j = 0; j < n; ++j)
    t += (j ? ", " : "") + std::to_string(mesh.simplices[s][static_cast<size_t>(j)]);
  return t + ")";
}

// ---- self-intersections
// ----------------------------------------------------------------------------

std::int64_t count_self_intersections(const Mesh<3>& mesh, const std::vector<char>& usable,
                                      Problems& problems) {
  // Position ids: the first vertex with the same coordinates (+0 and −0 are the same).
  std::vector<uint32_t> pos_id(mesh.vertices.size());
  {
    struct Hash {
      size_t operator()(const std::array<double, 3>& a) const noexcept {
        size_t h = 0;
        for (const double x : a) {
          const auto bits = std::bit_cast<std::uint64_t>(x == 0 ? 0.0 : x);
          h ^= std::hash<std::uint64_t>{}(bits) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
        }
        return h;
      }
    };
    std::unordered_map<std::array<double, 3>, uint32_t, Hash> first;
    first.reserve(mesh.vertices.size());
    for (size_t v = 0; v < mesh.vertices.size(); ++v) {
      const Vec<3>& x = mesh.vertices[v];
      std::array<double, 3> key{x[0] == 0 ? 0.0 : x[0], x[1] == 0 ? 0.0 : x[1],
                                x[2] == 0 ? 0.0 : x[2]};
      pos_id[v] = first.emplace(key, static_cast<uint32_t>(v)).first->second;
    }
  }

  struct Item {
    std::array<double, 3> lo, hi;
    uint32_t simplex;
  };
  std::vector<Item> items;
  for (size_t s = 0; s < mesh.simplices.size(); ++s) {
    if (!usable[s]) continue;
    Item it{};
    it.simplex = static_cast<uint32_t>(s);
    for (int i = 0; i < 3; ++i) {
      it.lo[static_cast<size_t>(i)] = std::numeric_limits<double>::infinity();
      it.hi[static_cast<size_t>(i)] = -std::numeric_limits<double>::infinity();
    }
    for (const uint32_t v : mesh.simplices[s])
      for (int i = 0; i < 3; ++i) {
        it.lo[static_cast<size_t>(i)] =
            std::min(it.lo[static_cast<size_t>(i)], mesh.vertices[v][i]);
        it.hi[static_cast<size_t>(i)] =
            std::max(it.hi[static_cast<size_t>(i)], mesh.vertices[v][i]);
      }
    items.push_back(it);
  }
  if (items.size() < 2) return 0;

  // The grid: cells of side h, h the median triangle extent (doubled while the triangles would
  // cover too many cells), at most 2^20 cells per axis.
  std::array<double, 3> glo = items[0].lo, ghi = items[0].hi;
  std::vector<double> extent(items.size());
  for (size_t k = 0; k < items.size(); ++k) {
    double e = 0;
    for (size_t i = 0; i < 3; ++i) {
      glo[i] = std::min(glo[i], items[k].lo[i]);
      ghi[i] = std::max(ghi[i], items[k].hi[i]);
      e = std::max(e, items[k].hi[i] - items[k].lo[i]);
    }
    extent[k] = e;
  }
  double span = 0;
  for (size_t i = 0; i < 3; ++i) span = std::max(span, ghi[i] - glo[i]);
  std::nth_element(extent.begin(), extent.begin() + static_cast<std::ptrdiff_t>(extent.size() / 2),
                   extent.end());
  double h = std::max({extent[extent.size() / 2], span / 1048576.0, 1e-300});
  const double limit = std::max(8.0 * static_cast<double>(items.size()), 1048576.0);
  const auto cell = [&](double x, size_t axis) {
    return static_cast<std::uint64_t>(std::floor((x - glo[axis]) / h));
  };
  while (true) {
    double entries = 0;
    for (const Item& it : items) {
      double c = 1;
      for (size_t i = 0; i < 3; ++i)
        c *= static_cast<double>(cell(it.hi[i], i) - cell(it.lo[i], i) + 1);
      entries += c;
    }
    if (entries <= limit) break;
    h *= 2;
  }
  const auto key = [](std::uint64_t x, std::uint64_t y, std::uint64_t z) {
    return x | (y << 21) | (z << 42);
  };
  std::vector<std::pair<std::uint64_t, uint32_t>> entries;
  for (size_t k = 0; k < items.size(); ++k) {
    const Item& it = items[k];
    for (std::uint64_t z = cell(it.lo[2], 2); z <= cell(it.hi[2], 2); ++z)
      for (std::uint64_t y = cell(it.lo[1], 1); y <= cell(it.hi[1], 1); ++y)
        for (std::uint64_t x = cell(it.lo[0], 0); x <= cell(it.hi[0], 0); ++x)
          entries.emplace_back(key(x, y, z), static_cast<uint32_t>(k));
  }
  std::sort(entries.begin(), entries.end());

  const auto triangle = [&](const Item& it) {
    Triangle t;
    const auto& s = mesh.simplices[it.simplex];
    for (size_t j = 0; j < 3; ++j) {
      t.p[j] = mesh.vertices[s[j]];
      t.id[j] = pos_id[s[j]];
    }
    return t;
  };
  struct Hit {
    uint32_t s, t;
    int shared;
    bool operator<(const Hit& o) const { return s != o.s ? s < o.s : t < o.t; }
  };
  std::vector<Hit> hits;
  for (size_t g = 0; g < entries.size();) {
    size_t end = g;
    while (end < entries.size() && entries[end].first == entries[g].first) ++end;
    const std::uint64_t here = entries[g].first;
    for (size_t i = g; i < end; ++i) {
      const Item& a = items[entries[i].second];
      for (size_t j = i + 1; j < end; ++j) {
        const Item& b = items[entries[j].second];
        bool overlap = true;
        std::array<double, 3> corner;
        for (size_t ax = 0; ax < 3 && overlap; ++ax) {
          overlap = a.lo[ax] <= b.hi[ax] && b.lo[ax] <= a.hi[ax];
          corner[ax] = std::max(a.lo[ax], b.lo[ax]);
        }
        // Each overlapping pair once: in the cell of the low corner of the boxes' intersection.
        if (!overlap || key(cell(corner[0], 0), cell(corner[1], 1), cell(corner[2], 2)) != here)
          continue;
        const Contact c = triangles_intersect(triangle(a), triangle(b));
        if (c.intersect)
          hits.push_back(
              {std::min(a.simplex, b.simplex), std::max(a.simplex, b.simplex), c.shared});
      }
    }
    g = end;
  }
  std::sort(hits.begin(), hits.end());  // report in a stable order
  for (const Hit& hit : hits) {
    problems.add(kIntersection, [&] {
      std::string m = "triangles " + std::to_string(hit.s) + " and " + std::to_string(hit.t) + " ";
      if (hit.shared == 3) return m + "coincide (their vertices are at the same positions)";
      m += "intersect";
      if (hit.shared == 1) m += " beyond their shared vertex";
      if (hit.shared == 2) m += " beyond their shared edge (they fold onto each other)";
      return m;
    });
  }
  const auto found = static_cast<std::int64_t>(hits.size());
  problems.more(kIntersection, "intersecting pairs");
  return found;
}

}  // namespace

// ---- public ------------------------------------------------------------------------------------

template <int n>
Vec<n> simplex_normal(const Mesh<n>& mesh, std::size_t s) {
  if (s >= mesh.simplices.size() || !in_range<n>(mesh, mesh.simplices[s])) return Vec<n>{};
  return cofactor_normal<n>(points_of<n>(mesh, mesh.simplices[s]));
}

template <int n>
double simplex_area(const Mesh<n>& mesh, std::size_t s) {
  if (s >= mesh.simplices.size() || !in_range<n>(mesh, mesh.simplices[s]))
    return std::numeric_limits<double>::quiet_NaN();
  return norm<n>(simplex_normal<n>(mesh, s)) / factorial(n - 1);
}

template <int n>
double mesh_area(const Mesh<n>& mesh) {
  double a = 0;
  for (size_t s = 0; s < mesh.simplices.size(); ++s)
    if (in_range<n>(mesh, mesh.simplices[s])) a += simplex_area<n>(mesh, s);
  return a;
}

template <int n>
double mesh_volume(const Mesh<n>& mesh) {
  const Vec<n> c = bounding_centre<n>(mesh);
  double v = 0;
  for (const auto& s : mesh.simplices) {
    if (!in_range<n>(mesh, s)) continue;
    const auto p = points_of<n>(mesh, s);
    v += cone_determinant<n>(p, cofactor_normal<n>(p), c);
  }
  return v / factorial(n);
}

template <int n>
MeshReport check_mesh(const Mesh<n>& mesh, bool self_intersections) {
  using Simplex = typename Mesh<n>::Simplex;
  using Face = std::array<uint32_t, n - 1>;
  MeshReport r;
  r.vertices = static_cast<std::int64_t>(mesh.vertices.size());
  r.simplices = static_cast<std::int64_t>(mesh.simplices.size());
  Problems problems(r.problems);
  const size_t count = mesh.simplices.size();

  // 1. Degenerate simplices; `topological` ones take part in faces and links, `usable` ones
  //    (non-degenerate) in the intersection test.
  std::vector<char> topological(count, 0), usable(count, 0);
  for (size_t s = 0; s < count; ++s) {
    const Simplex& x = mesh.simplices[s];
    if (!in_range<n>(mesh, x)) {
      uint32_t bad = 0;
      for (const uint32_t v : x)
        if (v >= mesh.vertices.size()) bad = v;
      problems.add(kDegenerate, [&] {
        return simplex_text<n>(mesh, s) + " refers to vertex " + std::to_string(bad) +
               ", but the mesh has " + std::to_string(mesh.vertices.size()) + " vertices";
      });
      continue;
    }
    Simplex sorted = x;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      problems.add(kDegenerate, [&] { return simplex_text<n>(mesh, s) + " repeats a vertex"; });
      continue;
    }
    topological[s] = 1;
    const auto p = points_of<n>(mesh, x);
    bool fin = true;
    for (const auto& q : p) fin = fin && finite<n>(q);
    if (!fin) {
      problems.add(kDegenerate,
                   [&] { return simplex_text<n>(mesh, s) + " has a non-finite coordinate"; });
      continue;
    }
    double longest = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        Vec<n> d;
        for (int a = 0; a < n; ++a)
          d[a] = p[static_cast<size_t>(j)][a] - p[static_cast<size_t>(i)][a];
        longest = std::max(longest, norm<n>(d));
      }
    const double measure = norm<n>(cofactor_normal<n>(p)) / factorial(n - 1);
    if (!std::isfinite(measure) || !(measure > kDegenerateRelative * std::pow(longest, n - 1))) {
      problems.add(kDegenerate, [&] {
        return simplex_text<n>(mesh, s) + " has " +
               (std::isfinite(measure)
                    ? std::string("zero ") + measure_noun<n>() + " (" + format_number(measure) + ")"
                    : std::string("a non-finite ") + measure_noun<n>());
      });
      continue;
    }
    usable[s] = 1;
  }
  r.degenerate = problems.count(kDegenerate);
  problems.more(kDegenerate, std::string("degenerate ") + simplices_noun<n>());

  // 2. Measures.
  r.area = mesh_area<n>(mesh);
  r.volume = mesh_volume<n>(mesh);

  // 3. Faces: (face, simplex, induced sign), grouped.
  struct FaceUse {
    Face face;
    uint32_t simplex;
    int sign;
    bool operator<(const FaceUse& o) const {
      return face != o.face ? face < o.face : simplex < o.simplex;
    }
  };
  std::vector<FaceUse> uses;
  uses.reserve(static_cast<size_t>(n) * count);
  for (size_t s = 0; s < count; ++s) {
    if (!topological[s]) continue;
    const Simplex& x = mesh.simplices[s];
    for (int k = 0; k < n; ++k) {
      Face f{};
      size_t m = 0;
      for (int j = 0; j < n; ++j)
        if (j != k) f[m++] = x[static_cast<size_t>(j)];
      // Parity of the sort.
      int parity = 1;
      for (size_t a = 0; a < f.size(); ++a)
        for (size_t b = a + 1; b < f.size(); ++b)
          if (f[a] > f[b]) parity = -parity;
      std::sort(f.begin(), f.end());
      uses.push_back({f, static_cast<uint32_t>(s), (k % 2 ? -1 : 1) * parity});
    }
  }
  std::sort(uses.begin(), uses.end());
  std::int64_t distinct_faces = 0;
  for (size_t g = 0; g < uses.size();) {
    size_t end = g;
    while (end < uses.size() && uses[end].face == uses[g].face) ++end;
    ++distinct_faces;
    const size_t k = end - g;
    if (k != 2) {
      problems.add(kOpen, [&] {
        std::string m = std::string(face_noun<n>()) + " " + tuple_text(uses[g].face) + " is on " +
                        std::to_string(k) + " " +
                        (k == 1 ? simplex_noun<n>() : simplices_noun<n>()) + " (";
        for (size_t i = g; i < end && i < g + 4; ++i)
          m += (i > g ? ", " : "") + std::to_string(uses[i].simplex);
        if (k > 4) m += ", ...";
        return m + "); a closed mesh has exactly 2 on every " + face_noun<n>();
      });
    } else if (uses[g].sign == uses[g + 1].sign) {
      problems.add(kMisoriented, [&] {
        return std::string(simplices_noun<n>()) + " " + std::to_string(uses[g].simplex) + " and " +
               std::to_string(uses[g + 1].simplex) + " induce the same orientation on " +
               face_noun<n>() + " " + tuple_text(uses[g].face) + ": one of them is flipped";
      });
    }
    g = end;
  }
  r.open_faces = problems.count(kOpen);
  r.misoriented_faces = problems.count(kMisoriented);
  problems.more(kOpen, std::string("open ") + (n == 2   ? "vertices"
                                               : n == 3 ? "edges"
                                                        : "triangles"));
  problems.more(kMisoriented, std::string("misoriented ") + face_noun<n>() + "s");

  // 4. Vertex links (CSR: vertex → simplices).
  const size_t nv = mesh.vertices.size();
  std::vector<uint32_t> start(nv + 1, 0);
  for (size_t s = 0; s < count; ++s)
    if (topological[s])
      for (const uint32_t v : mesh.simplices[s]) ++start[v + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> star(start[nv]);
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t s = 0; s < count; ++s)
      if (topological[s])
        for (const uint32_t v : mesh.simplices[s]) star[fill[v]++] = static_cast<uint32_t>(s);
  }
  std::int64_t used = 0, unused = 0;
  uint32_t first_unused = 0;
  std::vector<Face> link;
  for (size_t v = 0; v < nv; ++v) {
    if (start[v] == start[v + 1]) {
      if (unused++ == 0) first_unused = static_cast<uint32_t>(v);
      continue;
    }
    ++used;
    link.clear();
    for (uint32_t k = start[v]; k < start[v + 1]; ++k) {
      const Simplex& x = mesh.simplices[star[k]];
      Face f{};
      size_t m = 0;
      for (const uint32_t w : x)
        if (w != v) f[m++] = w;
      link.push_back(f);
    }
    if (is_sphere<n - 1>(link, nullptr)) continue;
    problems.add(kNonmanifold, [&] {
      std::string why;
      (void)is_sphere<n - 1>(link, &why);
      const std::string on =
          std::to_string(start[v + 1] - start[v]) + " " +
          (start[v + 1] - start[v] == 1 ? simplex_noun<n>() : simplices_noun<n>());
      if constexpr (n == 2) {
        if (link.size() == 2)
          return "vertex " + std::to_string(v) + " is not a manifold vertex: its 2 segments " +
                 "both lead to vertex " + std::to_string(link[0][0]);
        return "vertex " + std::to_string(v) + " is not a manifold vertex: it is on " + on +
               " (a closed curve has 2 at every vertex)";
      } else {
        return "vertex " + std::to_string(v) + " is not a manifold vertex: its link (from its " +
               on + ") is not a " + (n == 3 ? "single circle" : "2-sphere") + ": " + why;
      }
    });
  }
  r.nonmanifold_vertices = problems.count(kNonmanifold);
  problems.more(kNonmanifold, "non-manifold vertices");
  if (unused > 0) {
    r.problems.push_back(std::to_string(unused) + (unused == 1 ? " vertex is" : " vertices are") +
                         " on no simplex (the first: vertex " + std::to_string(first_unused) +
                         "); they are not counted in the Euler characteristic");
  }

  // 5. Euler characteristic.
  std::int64_t top = 0;
  for (size_t s = 0; s < count; ++s) top += topological[s];
  if constexpr (n == 2) {
    r.euler = used - top;
  } else if constexpr (n == 3) {
    r.euler = used - distinct_faces + top;
  } else {
    std::vector<std::array<uint32_t, 2>> edges;
    for (size_t s = 0; s < count; ++s) {
      if (!topological[s]) continue;
      const Simplex& x = mesh.simplices[s];
      for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b)
          edges.push_back({std::min(x[static_cast<size_t>(a)], x[static_cast<size_t>(b)]),
                           std::max(x[static_cast<size_t>(a)], x[static_cast<size_t>(b)])});
    }
    std::sort(edges.begin(), edges.end());
    const auto distinct_edges =
        static_cast<std::int64_t>(std::unique(edges.begin(), edges.end()) - edges.begin());
    r.euler = used - distinct_edges + distinct_faces - top;
  }

  // 6. Orientation as a whole.
  if (r.open_faces == 0 && r.misoriented_faces == 0 && count > 0 && !(r.volume > 0)) {
    r.problems.push_back("the enclosed volume is " + format_number(r.volume) +
                         ", not > 0: the mesh is oriented inward (its normals point in)");
  }

  // 7. Self-intersections.
  if constexpr (n == 3) {
    if (self_intersections) r.self_intersections = count_self_intersections(mesh, usable, problems);
  } else {
    (void)self_intersections;
    (void)usable;
  }
  return r;
}

#define CEDAR_CHECK_MESH_INSTANTIATE(n)                           \
  template MeshReport check_mesh<n>(const Mesh<n>&, bool);        \
  template double simplex_area<n>(const Mesh<n>&, std::size_t);   \
  template Vec<n> simplex_normal<n>(const Mesh<n>&, std::size_t); \
  template double mesh_area<n>(const Mesh<n>&);                   \
  template double mesh_volume<n>(const Mesh<n>&);
CEDAR_CHECK_MESH_INSTANTIATE(2)
CEDAR_CHECK_MESH_INSTANTIATE(3)
CEDAR_CHECK_MESH_INSTANTIATE(4)
#undef CEDAR_CHECK_MESH_INSTANTIATE

}  // namespace cedar
