// SPEC §7: the exact triangle–triangle intersection test of triangle_intersection.hpp.

#include "triangle_intersection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include "core/exact_predicates.hpp"
#include "simplex_geometry.hpp"

namespace cedar::mesh_detail {
namespace {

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

}  // namespace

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

}  // namespace cedar::mesh_detail
