#pragma once
// The exact oracle for meshes (issue 13, docs/mesh_import.md): squared point–triangle distances
// and winding numbers in exact rational arithmetic (GMP). Independent of cedar: it includes no
// cedar header and shares no code with src/mesh_import — the distance by the closest point's
// barycentric region (not cedar's plane/edge enclosure), the winding number by a ray in a random
// generic direction (not cedar's axis-parallel ray with symbolic perturbation), retried in
// another direction whenever the ray meets an edge or a vertex exactly.
//
// Speed: a triangle is skipped without exact arithmetic only when a double-precision test of its
// bounding box shows it far away with a margin of 1e-9 (the callers' coordinates are below 100,
// so every double rounding involved is below 1e-13: the skip is certain). Everything that is not
// skipped is decided exactly.

#include <gmpxx.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

namespace oracle {

using Q = mpq_class;
struct QPoint {
  Q x, y, z;
};
struct DPoint {
  double x, y, z;
};
/// A triangle soup: vertex coordinates (doubles, exact as rationals) and index triples.
struct SoupMesh {
  std::vector<DPoint> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

inline QPoint to_q(const DPoint& p) {
  return QPoint{Q(p.x), Q(p.y), Q(p.z)};
}
inline QPoint sub(const QPoint& a, const QPoint& b) {
  return QPoint{a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Q dot(const QPoint& a, const QPoint& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline QPoint cross(const QPoint& a, const QPoint& b) {
  return QPoint{a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// Exact squared distance from p to the segment [a, b].
inline Q segment_distance2(const QPoint& p, const QPoint& a, const QPoint& b) {
  const QPoint e = sub(b, a), ap = sub(p, a);
  const Q ee = dot(e, e);
  Q t = 0;
  if (ee > 0) {
    t = dot(ap, e) / ee;
    if (t < 0) t = 0;
    if (t > 1) t = 1;
  }
  const QPoint r{ap.x - t * e.x, ap.y - t * e.y, ap.z - t * e.z};
  return dot(r, r);
}

/// Exact squared distance from p to the closed triangle (a, b, c): the closest point of the plane
/// when its barycentric coordinates are all ≥ 0, else the closest point of the three edges.
inline Q triangle_distance2(const QPoint& p, const QPoint& a, const QPoint& b, const QPoint& c) {
  const QPoint e0 = sub(b, a), e1 = sub(c, a), ap = sub(p, a);
  const Q d00 = dot(e0, e0), d01 = dot(e0, e1), d11 = dot(e1, e1);
  const Q d20 = dot(ap, e0), d21 = dot(ap, e1);
  const Q den = d00 * d11 - d01 * d01;
  if (den > 0) {
    const Q v = (d11 * d20 - d01 * d21) / den;
    const Q w = (d00 * d21 - d01 * d20) / den;
    if (v >= 0 && w >= 0 && v + w <= 1) {
      const QPoint r{ap.x - v * e0.x - w * e1.x, ap.y - v * e0.y - w * e1.y,
                     ap.z - v * e0.z - w * e1.z};
      return dot(r, r);
    }
  }
  Q best = segment_distance2(p, a, b);
  const Q d1 = segment_distance2(p, b, c), d2 = segment_distance2(p, c, a);
  if (d1 < best) best = d1;
  if (d2 < best) best = d2;
  return best;
}

/// Exact squared distance from p to a box [lo, hi].
inline Q box_distance2(const QPoint& p, const QPoint& lo, const QPoint& hi) {
  Q s = 0;
  const Q* pc[3] = {&p.x, &p.y, &p.z};
  const Q* lc[3] = {&lo.x, &lo.y, &lo.z};
  const Q* hc[3] = {&hi.x, &hi.y, &hi.z};
  for (int i = 0; i < 3; ++i) {
    Q g = 0;
    if (*pc[i] < *lc[i]) g = *lc[i] - *pc[i];
    if (*pc[i] > *hc[i]) g = *pc[i] - *hc[i];
    s += g * g;
  }
  return s;
}

/// The mesh with its triangles' vertices and boxes as rationals (built once per mesh).
class ExactMesh {
 public:
  explicit ExactMesh(const SoupMesh& m) {
    for (const auto& t : m.triangles) {
      Tri r;
      for (int k = 0; k < 3; ++k) r.v[k] = to_q(m.vertices[t[k]]);
      r.dlo = r.dhi = m.vertices[t[0]];
      for (int k = 1; k < 3; ++k) {
        const DPoint& q = m.vertices[t[k]];
        r.dlo = DPoint{std::min(r.dlo.x, q.x), std::min(r.dlo.y, q.y), std::min(r.dlo.z, q.z)};
        r.dhi = DPoint{std::max(r.dhi.x, q.x), std::max(r.dhi.y, q.y), std::max(r.dhi.z, q.z)};
      }
      if (tris_.empty()) dhi_ = r.dhi;
      dhi_ =
          DPoint{std::max(dhi_.x, r.dhi.x), std::max(dhi_.y, r.dhi.y), std::max(dhi_.z, r.dhi.z)};
      tris_.push_back(r);
    }
  }

  /// Whether d(p, S)² ≥ r2 (exact). `approx` is p rounded to doubles and `r` ≥ √r2 roughly
  /// (for the filter only).
  bool distance2_at_least(const QPoint& p, const DPoint& approx, const Q& r2, double r) const {
    for (const Tri& t : tris_) {
      if (approx_box_distance(approx, t.dlo, t.dhi) > r * (1 + kMargin) + kMargin) continue;
      if (triangle_distance2(p, t.v[0], t.v[1], t.v[2]) < r2) return false;
    }
    return true;
  }
  /// Whether d(p, S)² ≤ r2 (exact; r as above).
  bool distance2_at_most(const QPoint& p, const DPoint& approx, const Q& r2, double r) const {
    for (const Tri& t : tris_) {
      if (approx_box_distance(approx, t.dlo, t.dhi) > r * (1 + kMargin) + kMargin) continue;
      if (triangle_distance2(p, t.v[0], t.v[1], t.v[2]) <= r2) return true;
    }
    return false;
  }

  /// Whether some triangle meets the closed box [lo, hi] (exact: the separating axis test with
  /// the box's 3 face normals, the triangle's normal and the 9 cross products of their edges,
  /// zero axes skipped — complete for zero-area triangles too). `dlo`, `dhi` are the box in
  /// doubles, enlarged by any rounding (for the filter only).
  bool box_meets(const QPoint& lo, const QPoint& hi, const DPoint& dlo, const DPoint& dhi) const {
    for (const Tri& t : tris_) {
      if (t.dhi.x < dlo.x - kMargin || t.dlo.x > dhi.x + kMargin || t.dhi.y < dlo.y - kMargin ||
          t.dlo.y > dhi.y + kMargin || t.dhi.z < dlo.z - kMargin || t.dlo.z > dhi.z + kMargin)
        continue;
      if (!separated(lo, hi, t)) return true;
    }
    return false;
  }

  /// The exact winding number of p (sum over the triangles crossed by a ray from p of the sign
  /// of n·d), or nothing when p lies on a triangle.
  std::optional<int> winding_number(const QPoint& p, const DPoint& approx,
                                    std::uint64_t seed = 1) const {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int> small(-997, 997);
    for (int attempt = 0; attempt < 64; ++attempt) {
      // Mostly along +x, tilted by a random rational: a new generic direction each attempt.
      const QPoint d{Q(1), Q(small(rng), 64 * 1009), Q(small(rng), 64 * 1013)};
      bool degenerate = false, on_surface = false;
      const int w = cast(p, approx, d, degenerate, on_surface);
      if (on_surface) return std::nullopt;
      if (!degenerate) return w;
    }
    return std::nullopt;  // not reached for points off the surface in practice
  }

 private:
  struct Tri {
    std::array<QPoint, 3> v;
    DPoint dlo, dhi;  // the same box in doubles (exact: the vertices are doubles)
  };
  static constexpr double kMargin = 1e-9;

  static bool separated(const QPoint& lo, const QPoint& hi, const Tri& t) {
    const QPoint e[3] = {sub(t.v[1], t.v[0]), sub(t.v[2], t.v[1]), sub(t.v[0], t.v[2])};
    const QPoint unit[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    std::vector<QPoint> axes(unit, unit + 3);
    axes.push_back(cross(e[0], e[1]));
    for (const QPoint& u : unit)
      for (const QPoint& k : e) axes.push_back(cross(u, k));
    for (const QPoint& a : axes) {
      if (a.x == 0 && a.y == 0 && a.z == 0) continue;
      // The box's projection: the corner that minimises (maximises) each term.
      const Q bmin = (a.x > 0 ? lo.x : hi.x) * a.x + (a.y > 0 ? lo.y : hi.y) * a.y +
                     (a.z > 0 ? lo.z : hi.z) * a.z;
      const Q bmax = (a.x > 0 ? hi.x : lo.x) * a.x + (a.y > 0 ? hi.y : lo.y) * a.y +
                     (a.z > 0 ? hi.z : lo.z) * a.z;
      Q tmin = dot(t.v[0], a), tmax = tmin;
      for (int k = 1; k < 3; ++k) {
        const Q x = dot(t.v[k], a);
        if (x < tmin) tmin = x;
        if (x > tmax) tmax = x;
      }
      if (tmax < bmin || bmax < tmin) return true;
    }
    return false;
  }
  static double approx_box_distance(const DPoint& p, const DPoint& lo, const DPoint& hi) {
    const double c[3] = {p.x, p.y, p.z}, l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
    double s = 0;
    for (int i = 0; i < 3; ++i) {
      const double g = c[i] < l[i] ? l[i] - c[i] : c[i] > h[i] ? c[i] - h[i] : 0.0;
      s += g * g;
    }
    return std::sqrt(s);
  }

  int cast(const QPoint& p, const DPoint& a, const QPoint& d, bool& degenerate,
           bool& on_surface) const {
    int w = 0;
    // The ray's y and z over x ∈ [p.x, hi.x] stay within |d.y|·L, |d.z|·L of p (d.x = 1).
    const double len = std::max(0.0, dhi_.x - a.x) + kMargin;
    const double ry = std::abs(d.y.get_d()) * len + kMargin,
                 rz = std::abs(d.z.get_d()) * len + kMargin;
    for (const Tri& t : tris_) {
      if (t.dhi.x < a.x - kMargin) continue;
      if (t.dhi.y < a.y - ry || t.dlo.y > a.y + ry || t.dhi.z < a.z - rz || t.dlo.z > a.z + rz)
        continue;
      // p + s·d = a + u·e0 + v·e1 by Cramer's rule: [e0, e1, −d]·(u, v, s) = p − a.
      const QPoint e0 = sub(t.v[1], t.v[0]), e1 = sub(t.v[2], t.v[0]), ap = sub(p, t.v[0]);
      const QPoint n = cross(e0, e1);
      const Q det = -dot(n, d);  // det[e0, e1, −d]
      if (dot(n, n) == 0) {
        // A zero-area triangle: a segment, which a ray through it meets only where it also meets
        // an edge of the proper triangles sharing its edges (flagged there); only p on it counts.
        if (triangle_distance2(p, t.v[0], t.v[1], t.v[2]) == 0) return on_surface = true, 0;
        continue;
      }
      if (det == 0) {
        // The ray is parallel to the plane: it can meet the triangle only inside the plane,
        // through its edges; retry in another direction then.
        if (dot(n, ap) == 0) {
          if (triangle_distance2(p, t.v[0], t.v[1], t.v[2]) == 0) return on_surface = true, 0;
          degenerate = true;
          return 0;
        }
        continue;
      }
      const QPoint mnd{-d.x, -d.y, -d.z};
      const Q u = dot(ap, cross(e1, mnd)) / det;
      const Q v = dot(e0, cross(ap, mnd)) / det;
      const Q s = dot(e0, cross(e1, ap)) / det;
      if (u < 0 || v < 0 || u + v > 1 || s < 0) continue;
      if (s == 0) return on_surface = true, 0;
      if (u == 0 || v == 0 || u + v == 1) {
        degenerate = true;  // through an edge or a vertex
        return 0;
      }
      w += dot(n, d) > 0 ? 1 : -1;
    }
    return w;
  }

  std::vector<Tri> tris_;
  DPoint dhi_{};
};

}  // namespace oracle
