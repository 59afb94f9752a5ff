#pragma once
// docs/mesh_import.md "Distances": an enclosure [lo, hi] of d(x, T) for every point x of an
// interval box and a triangle T, in outward-rounded interval arithmetic (SPEC §1). Interval, not
// exact: the enclosure is all the certificate needs (lo bounds the distance to the boundary from
// below; hi, used by --thicken, from above), and it costs a few dozen interval operations.
//
// With n = (b − a) × (c − a) and h = n·(x − a)/‖n‖ the distance to T's plane:
//   * d(x, T) ≥ |h| always, with equality when x projects into T (the three edge functions
//     ((v − u) × (x − u))·n are ≥ 0);
//   * d(x, T) = min over the edges of d(x, edge) when x projects outside T, and d(x, T) ≤ that
//     minimum always (the edges are part of T).
// So: certainly inside → |h|; certainly outside → [max(|h|, edges).lo, edges.hi]; undecided →
// [|h|.lo, edges.hi]. A triangle whose vertices are exactly collinear is the union of its edges;
// a nearly degenerate one whose ‖n‖² may be 0 falls back to the distance to its bounding box.
// PRECONDITION: inside RoundingScope(upward) (detail/interval_upward.hpp).

#include <array>
#include <limits>

#include "cedar/detail/interval_upward.hpp"
#include "mesh_import/bvh.hpp"

namespace cedar::mesh_import {

namespace iv = upward::unchecked;

CEDAR_KERNEL Interval point(double x) noexcept {
  return Interval::raw(x, x);
}

/// Lower bound of the squared gap between the box [lo, hi] and the box [tlo, thi] (0 if they
/// meet).
CEDAR_KERNEL double gap_axis_squared(double lo, double hi, double tlo, double thi) noexcept {
  // Lower bounds of tlo − hi and lo − thi.
  const double a = -(upward::opaque(hi) - tlo);
  const double b = -(upward::opaque(thi) - lo);
  const double g = upward::fmax2(upward::fmax2(a, b), 0.0);
  return upward::mul_down(g, g);
}
/// The axes are summed y, z, then x (rounded down), so that a row of cells along x shares the
/// first sum (scan_convert.cpp).
CEDAR_KERNEL double box_gap_squared_yz(const Vec<3>& lo, const Vec<3>& hi, const Vec<3>& tlo,
                                       const Vec<3>& thi) noexcept {
  return upward::add_down(gap_axis_squared(lo[1], hi[1], tlo[1], thi[1]),
                          gap_axis_squared(lo[2], hi[2], tlo[2], thi[2]));
}
CEDAR_KERNEL double box_gap_squared_x(double yz, double lo, double hi, const Vec<3>& tlo,
                                      const Vec<3>& thi) noexcept {
  return upward::add_down(yz, gap_axis_squared(lo, hi, tlo[0], thi[0]));
}
CEDAR_KERNEL double box_gap_squared(const Vec<3>& lo, const Vec<3>& hi, const Vec<3>& tlo,
                                    const Vec<3>& thi) noexcept {
  return box_gap_squared_x(box_gap_squared_yz(lo, hi, tlo, thi), lo[0], hi[0], tlo, thi);
}

/// docs/mesh_import.md "Plane bound": a lower bound of d(x, T)² for every x in the box [lo, hi],
/// or 0 — from T's plane and its three edge planes (the planes through an edge perpendicular to
/// T), in plain doubles with a proven margin. For y ∈ T, ‖x − y‖² = h² + ‖P(x − y)‖² (h the
/// distance of x to T's plane, P the projection onto it), and ‖P(x − y)‖ ≥ m_k·(x − v_k) for every
/// edge plane's outward unit normal m_k (T lies behind it); so d(x, T)² ≥ h² + max(0, max_k
/// m_k·(x − v_k))². Each linear form is evaluated at x̂ = lo with the stored directions; the
/// margin μ·(‖x̂ − v_0‖₁ + span) + Σ(hi − lo) covers the directions' error (≤ plane_error per
/// coordinate, against ‖x̂ − v_k‖₁ ≤ ‖x̂ − v_0‖₁ + span), the rounding of the differences and the
/// dot product (< 2⁻⁴⁹·‖x̂ − v_k‖₁: each of the 3 + 1 roundings is below 2⁻⁵² relative, in any
/// mode, of terms bounded by ‖x̂ − v_k‖₁·(1 + 2⁻³⁰)) and the box (|m·(x − x̂)| ≤ Σ(hi − lo) for a
/// unit m). Every margin term is rounded up and the bounds are rounded down.
/// PRECONDITION: inside RoundingScope(upward).
CEDAR_KERNEL double plane_bound_squared(const Vec<3>& lo, const Vec<3>& hi,
                                        const Triangle& t) noexcept;

/// The plain bounds' parts that depend only on the box's y and z (shared by a row of cells along
/// x, scan_convert.cpp): a_k = x̂ − v_k in y and z (x̂ = lo, rounded in the current mode), the
/// width (hi − lo) in y plus z, ‖a_0‖₁ over y and z, and the linear forms' y and z terms. Each sum
/// is y, z, then x; the same functions serve every caller, so the bounds are the same bits.
struct PlainRow {
  double a[3][2];
  double width, span;
  double dot[4];  // dir[0]·a_0 and dir[1 + k]·a_k over y and z
};
CEDAR_KERNEL void plain_row(const Vec<3>& lo, const Vec<3>& hi, const Triangle& t,
                            PlainRow& r) noexcept {
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 2; ++i) r.a[k][i] = lo[i + 1] - t.v[static_cast<std::size_t>(k)][i + 1];
  r.width = (hi[1] - lo[1]) + (hi[2] - lo[2]);
  r.span = upward::fmax2(r.a[0][0], -r.a[0][0]) + upward::fmax2(r.a[0][1], -r.a[0][1]);
  for (int j = 0; j < 4; ++j) {
    const auto& d = t.dir[static_cast<std::size_t>(j)];
    const auto& a = r.a[j == 0 ? 0 : j - 1];
    r.dot[j] = d[1] * a[0] + d[2] * a[1];
  }
}

/// The box's x part: a_k's x, the width and ‖a_0‖₁.
struct PlainCell {
  double ax[3];
  double width, span;
};
CEDAR_KERNEL PlainCell plain_cell(const PlainRow& r, double lo, double hi,
                                  const Triangle& t) noexcept {
  PlainCell c;
  for (int k = 0; k < 3; ++k) c.ax[k] = lo - t.v[static_cast<std::size_t>(k)][0];
  c.width = r.width + (hi - lo);
  c.span = r.span + upward::fmax2(c.ax[0], -c.ax[0]);
  return c;
}

/// plane_bound_squared from the row and cell parts; q[k] gets edge plane k's plain value m_k·a_k
/// (before the margin). PRECONDITION: t.planes.
CEDAR_KERNEL double plane_bound_squared(const PlainRow& r, const PlainCell& c, const Triangle& t,
                                        double (&q)[3]) noexcept {
  const double margin = t.plane_mu * (c.span + t.plane_span) + c.width;
  const auto& d = t.dir;
  const double p = r.dot[0] + d[0][0] * c.ax[0];
  const double h = upward::fmax2(upward::sub_down(upward::fmax2(p, -p), margin), 0.0);
  double s = 0.0;
  for (int k = 0; k < 3; ++k) {
    q[k] = r.dot[k + 1] + d[static_cast<std::size_t>(k + 1)][0] * c.ax[k];
    s = upward::fmax2(s, upward::sub_down(q[k], margin));
  }
  return upward::add_down(upward::mul_down(h, h), upward::mul_down(s, s));
}

CEDAR_KERNEL double plane_bound_squared(const Vec<3>& lo, const Vec<3>& hi,
                                        const Triangle& t) noexcept {
  if (!t.planes) return 0.0;
  PlainRow r;
  plain_row(lo, hi, t, r);
  double q[3];
  return plane_bound_squared(r, plain_cell(r, lo[0], hi[0], t), t, q);
}

/// docs/mesh_import.md "Vertex bound": a lower bound of d(x, T) for every x in the box, exact (up
/// to the margin) when x̂'s nearest point of T is v_k, or 0. For any unit u, d(x, T) ≥ u·x −
/// max_j u·v_j (T's support function); with u = (x̂ − v_k)/r, r = ‖x̂ − v_k‖, that is r − max(0,
/// (x̂ − v_k)·(v_j − v_k), j ≠ k)/r at x̂, and at most ‖x − x̂‖ ≤ Σ(hi − lo) less at x. It is used
/// only when both plain dot products are ≤ 0 (x̂ in v_k's Voronoi region, up to rounding), as r
/// less the margin 2⁻⁴⁶·(r + 2·plane_span) + Σ(hi − lo): the plain r is within 2⁻⁵⁰·r of the
/// exact one, and each exact dot product within 5.0001·2⁻⁵²·r·‖v_j − v_k‖ of its plain value
/// (five roundings below 2⁻⁵² relative: the two differences, the product and two sums), so
/// max(0, ·)/r is below 2⁻⁴⁹·2·plane_span (‖v_j − v_k‖ ≤ 2·plane_span). Rounded up (the margin)
/// and down (the bound); 0 when r² is below 2⁻¹⁰⁰⁰ or above 2¹⁰⁰⁰. PRECONDITION: t.planes,
/// inside RoundingScope(upward).
CEDAR_KERNEL double vertex_bound(const PlainRow& row, const PlainCell& c, const Triangle& t,
                                 int k) noexcept {
  const auto& a = row.a[k];
  const double ax = c.ax[k];
  const Vec<3>& v = t.v[static_cast<std::size_t>(k)];
  const Vec<3>& next = t.v[static_cast<std::size_t>((k + 1) % 3)];
  const Vec<3>& prev = t.v[static_cast<std::size_t>((k + 2) % 3)];
  const double d1 = (a[0] * (next[1] - v[1]) + a[1] * (next[2] - v[2])) + ax * (next[0] - v[0]);
  const double d2 = (a[0] * (prev[1] - v[1]) + a[1] * (prev[2] - v[2])) + ax * (prev[0] - v[0]);
  if (upward::fmax2(d1, d2) > 0.0) return 0.0;
  const double r2 = (a[0] * a[0] + a[1] * a[1]) + ax * ax;
  // (No underflow above 2⁻¹⁰⁰⁰: r ≥ 2⁻⁵⁰⁰; and no overflow, which would make the margin ∞.)
  if (!(r2 >= 0x1p-1000 && r2 <= 0x1p1000)) return 0.0;
  const double r = upward::sqrt_up(r2);
  const double margin = 0x1p-46 * (r + 2.0 * t.plane_span) + c.width;
  return upward::sub_down(r, margin);
}

/// A closed CDR's term for triangles with planes (docs/mesh_import.md "Plain bound"): the
/// largest of the plane bound's root and the vertex bounds of the vertices beyond one of whose
/// edge planes x̂ lies (plain values > 0: x̂ in the face's prism is nearest to the face) — a lower
/// bound of d(x, T) over the box, exact up to the margins wherever x̂'s nearest point of T lies
/// (the face: |h|; an edge: √(h² + p_k²); a vertex: ‖x̂ − v_k‖). Returns some value ≥ enough when
/// the bound is (the caller keeps the minimum over triangles). PRECONDITION: t.planes, inside
/// RoundingScope(upward).
CEDAR_KERNEL double plain_lower_bound(const PlainRow& row, double lo, double hi, const Triangle& t,
                                      double enough) noexcept {
  const PlainCell c = plain_cell(row, lo, hi, t);
  double q[3];
  const double planes = plane_bound_squared(row, c, t, q);
  if (planes >= upward::mul_up(enough, enough)) return enough;
  double best = upward::sqrt_down(planes);
  // Vertex k lies on edges k and k − 1.
  for (int k = 0; k < 3; ++k)
    if (upward::fmax2(q[k], q[(k + 2) % 3]) > 0.0)
      best = upward::fmax2(best, vertex_bound(row, c, t, k));
  return best;
}
CEDAR_KERNEL double plain_lower_bound(const Vec<3>& lo, const Vec<3>& hi, const Triangle& t,
                                      double enough) noexcept {
  PlainRow row;
  plain_row(lo, hi, t, row);
  return plain_lower_bound(row, lo[0], hi[0], t, enough);
}

/// Enclosure of d(x, segment [a, b]) over x ∈ p: t = clamp((x − a)·e / e·e, 0, 1) lies in the
/// clamped enclosure, and ‖x − a − t·e‖ is evaluated over it.
CEDAR_KERNEL Interval segment_distance(const IBox<3>& p, const Vec<3>& a,
                                       const Vec<3>& b) noexcept {
  Interval ap[3], e[3];
  Interval ee = point(0.0), ape = point(0.0);
  for (int i = 0; i < 3; ++i) {
    ap[i] = iv::sub(p[i], point(a[i]));
    e[i] = iv::sub(point(b[i]), point(a[i]));
    ee = iv::add(ee, iv::sqr(e[i]));
    ape = iv::add(ape, iv::mul(ap[i], e[i]));
  }
  Interval t = Interval::raw(0.0, 1.0);
  if (ee.lo > 0.0) {
    const Interval q = iv::div(ape, ee);
    t = iv::max(iv::min(q, point(1.0)), point(0.0));
  }
  Interval s = point(0.0);
  for (int i = 0; i < 3; ++i) s = iv::add(s, iv::sqr(iv::sub(ap[i], iv::mul(t, e[i]))));
  return iv::sqrt(s);
}

CEDAR_KERNEL void cross(const Interval u[3], const Interval v[3], Interval w[3]) noexcept {
  w[0] = iv::sub(iv::mul(u[1], v[2]), iv::mul(u[2], v[1]));
  w[1] = iv::sub(iv::mul(u[2], v[0]), iv::mul(u[0], v[2]));
  w[2] = iv::sub(iv::mul(u[0], v[1]), iv::mul(u[1], v[0]));
}

CEDAR_KERNEL Interval dot(const Interval u[3], const Interval v[3]) noexcept {
  return iv::add(iv::add(iv::mul(u[0], v[0]), iv::mul(u[1], v[1])), iv::mul(u[2], v[2]));
}

/// Enclosure of d(x, T) over x ∈ p (see the file comment).
CEDAR_KERNEL Interval point_triangle_distance(const IBox<3>& p, const Triangle& t) noexcept {
  const Interval edges =
      iv::min(iv::min(segment_distance(p, t.v[0], t.v[1]), segment_distance(p, t.v[1], t.v[2])),
              segment_distance(p, t.v[2], t.v[0]));
  if (t.collinear) return edges;
  Interval e0[3], e1[3], n[3];
  for (int i = 0; i < 3; ++i) {
    e0[i] = iv::sub(point(t.v[1][i]), point(t.v[0][i]));
    e1[i] = iv::sub(point(t.v[2][i]), point(t.v[0][i]));
  }
  cross(e0, e1, n);
  const Interval nn = dot(n, n);
  if (!(nn.lo > 0.0)) {
    Vec<3> lo, hi;
    for (int i = 0; i < 3; ++i) lo[i] = p[i].lo, hi[i] = p[i].hi;
    return Interval::raw(upward::sqrt_down(box_gap_squared(lo, hi, t.lo, t.hi)), edges.hi);
  }
  bool inside = true, outside = false;
  for (int k = 0; k < 3; ++k) {
    const Vec<3>& u = t.v[static_cast<std::size_t>(k)];
    const Vec<3>& v = t.v[static_cast<std::size_t>((k + 1) % 3)];
    Interval uv[3], up[3], w[3];
    for (int i = 0; i < 3; ++i) {
      uv[i] = iv::sub(point(v[i]), point(u[i]));
      up[i] = iv::sub(p[i], point(u[i]));
    }
    cross(uv, up, w);
    const Interval side = dot(w, n);
    inside = inside && side.lo >= 0.0;
    outside = outside || side.hi < 0.0;
  }
  Interval ap[3];
  for (int i = 0; i < 3; ++i) ap[i] = iv::sub(p[i], point(t.v[0][i]));
  const Interval h = iv::div(iv::abs(dot(n, ap)), iv::sqrt(nn));
  if (inside) return h;
  if (outside) return Interval::raw(upward::fmax2(h.lo, edges.lo), edges.hi);
  return Interval::raw(h.lo, upward::fmax2(edges.hi, h.lo));
}

/// The product enclosure without sign cases: the hull of the four products, each rounded
/// outward (min of the rounded-down, max of the rounded-up). The same interval as Moore's cases
/// (rounding is monotone, so the extreme rounded product is the rounded extreme product), but
/// branch free: the signs vary from triangle to triangle and cell to cell, and mispredicted
/// branches dominated the lower bound's cost. Finite operands only.
CEDAR_KERNEL Interval mul_hull(Interval a, Interval b) noexcept {
  using upward::fmax2;
  using upward::opaque;
  const double hi = fmax2(fmax2(a.lo * b.lo, a.lo * b.hi), fmax2(a.hi * b.lo, a.hi * b.hi));
  const double na = opaque(-a.lo), nb = opaque(-a.hi);
  const double lo = -fmax2(fmax2(na * b.lo, na * b.hi), fmax2(nb * b.lo, nb * b.hi));
  return Interval::raw(lo, hi);
}

CEDAR_KERNEL Interval dot_hull(const Interval u[3], const Interval v[3]) noexcept {
  return iv::add(iv::add(mul_hull(u[0], v[0]), mul_hull(u[1], v[1])), mul_hull(u[2], v[2]));
}

/// Enclosure of d(x, edge k) over x ∈ p, from the triangle's precomputed edge.
CEDAR_KERNEL Interval edge_distance(const IBox<3>& p, const Triangle& t, const Enclosure& c,
                                    int k) noexcept {
  const Vec<3>& a = t.v[static_cast<std::size_t>(k)];
  const auto& e = c.edge[static_cast<std::size_t>(k)];
  const Interval ee = c.edge_length2[static_cast<std::size_t>(k)];
  Interval ap[3];
  Interval ape = point(0.0);
  for (int i = 0; i < 3; ++i) {
    ap[i] = iv::sub(p[i], point(a[i]));
    ape = iv::add(ape, mul_hull(ap[i], e[static_cast<std::size_t>(i)]));
  }
  Interval s = Interval::raw(0.0, 1.0);
  if (ee.lo > 0.0) s = iv::max(iv::min(iv::div(ape, ee), point(1.0)), point(0.0));
  Interval r = point(0.0);
  for (int i = 0; i < 3; ++i)
    r = iv::add(r, iv::sqr(iv::sub(ap[i], mul_hull(s, e[static_cast<std::size_t>(i)]))));
  return iv::sqrt(r);
}

/// A lower bound of d(x, T) over x ∈ p, or some value ≥ `enough` when d(x, T) ≥ enough is all
/// that matters (the caller keeps the minimum over triangles). The same case analysis as
/// point_triangle_distance, evaluated lazily: the plane distance first (d ≥ |h|), and when x
/// certainly projects outside T only the edges whose edge function may be negative — the nearest
/// point of T then lies on such an edge (or on one of its ends), so the minimum over them is
/// still a lower bound.
CEDAR_KERNEL double point_triangle_lower_bound(const IBox<3>& p, const Triangle& t,
                                               const Enclosure& c, double enough) noexcept {
  if (t.collinear) {
    return upward::fmin2(upward::fmin2(edge_distance(p, t, c, 0).lo, edge_distance(p, t, c, 1).lo),
                         edge_distance(p, t, c, 2).lo);
  }
  if (!(c.normal_length.lo > 0.0)) {
    Vec<3> lo, hi;
    for (int i = 0; i < 3; ++i) lo[i] = p[i].lo, hi[i] = p[i].hi;
    return upward::sqrt_down(box_gap_squared(lo, hi, t.lo, t.hi));
  }
  Interval ap[3];
  for (int i = 0; i < 3; ++i) ap[i] = iv::sub(p[i], point(t.v[0][i]));
  const double h = iv::abs(dot_hull(c.unit_normal.data(), ap)).lo;
  if (h >= enough) return h;
  bool outside = false;
  std::array<bool, 3> maybe_negative{};
  for (int k = 0; k < 3; ++k) {
    const Vec<3>& u = t.v[static_cast<std::size_t>(k)];
    Interval up[3];
    for (int i = 0; i < 3; ++i) up[i] = iv::sub(p[i], point(u[i]));
    // ((v − u) × (x − u))·n = (n × (v − u))·(x − u), with n × (v − u) enclosed once (bvh.cpp).
    const Interval side = dot_hull(c.side[static_cast<std::size_t>(k)].data(), up);
    maybe_negative[static_cast<std::size_t>(k)] = side.lo < 0.0;
    outside = outside || side.hi < 0.0;
  }
  if (!outside) return h;  // inside, or undecided: d ≥ |h| is what is certain
  double edges = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k)
    if (maybe_negative[static_cast<std::size_t>(k)])
      edges = upward::fmin2(edges, edge_distance(p, t, c, k).lo);
  return upward::fmax2(h, edges);
}

}  // namespace cedar::mesh_import
