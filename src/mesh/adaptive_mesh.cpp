// Issue 14 (R): certified adaptive meshes — the plain marching-simplices mesh of a 3-D CDR,
// simplified by quadric-ordered edge collapses (Garland & Heckbert 1997) and improved by edge
// flips and tangential vertex relocation, every change kept only inside the certificate.
//
// Rules (docs/adaptive_mesh.md):
// * A change replaces the triangles around one edge or vertex by new ones. It is kept only if
//   (1) topology: a collapse (u, v) meets the link condition (the neighbours u and v share are
//   exactly the two opposite vertices) and leaves every vertex at least 3 triangles; a flip
//   (a, b) → (c, d) needs no edge (c, d) yet and a, b of degree ≥ 4 — so the mesh stays a closed,
//   oriented 2-manifold of the same topology;
//   (2) shape: every new triangle is non-degenerate, its normal turns by less than 60° from the
//   triangle it replaces (no fold-over), and its smallest angle is at least min(θ, the smallest
//   angle of the triangles replaced) — θ = 20° for collapses; relocations and flips must not lower
//   the smallest angle at all, flips must raise it;
//   (3) no self-intersection: every new triangle is tested exactly (triangle_intersection.hpp)
//   against the triangles near it (a spatial hash of triangle boxes) and against the other new
//   ones;
//   (4) the certificate: BoundField::triangles_within(new triangles, E′) — every point of every
//   new triangle certainly within E′ = (E − γ/16)/(1 + 1/16) ≤ E (decision_target).
// * Start. Where it passes, the collapses begin from the coarse start (coarse_start below): the
//   plain mesh of a k = 8, 4 or 2 times coarser estimate image, its vertices on the plain mesh,
//   the triangles the certificate refuses (chords across sharp features) split until none is,
//   accepted only if check_mesh finds it closed, manifold, oriented and free of
//   self-intersections, its Euler characteristic is the plain mesh's and every triangle passes
//   (4) — what a plain mesh and certified changes would give. Else the plain mesh.
// * Order. Collapses come off a priority queue ordered by (quadric cost, u, v); the position is
//   the quadric's minimiser when it is well conditioned and near the edge, else the better of the
//   midpoint and the two ends; candidates are tried in order of cost. Flip and relocation sweeps
//   visit triangles and vertices in index order. Everything is serial and in a fixed order, so the
//   output is the same for any thread count.

#include "cedar/adaptive_mesh.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <numbers>
#include <queue>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/mesh_bound.hpp"
#include "cedar/mesh_check.hpp"
#include "cedar/mesh_extract.hpp"
#include "core/parallel.hpp"
#include "mesh/coarse_start.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/triangle_intersection.hpp"

namespace cedar {
namespace {

using std::size_t;
using std::uint32_t;
using std::uint64_t;
using V3 = Vec<3>;
using Tri = std::array<uint32_t, 3>;

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
constexpr double kCollapseAngle = 20.0;  // degrees: θ of the rule (2)
constexpr double kFoldCos = 0.5;
constexpr double kGoodAngle = 30.0;  // degrees: flips and relocations leave such rings alone //
                                     // normals may turn by less than 60° per change

V3 sub(const V3& a, const V3& b) {
  return V3{{a[0] - b[0], a[1] - b[1], a[2] - b[2]}};
}
V3 add(const V3& a, const V3& b) {
  return V3{{a[0] + b[0], a[1] + b[1], a[2] + b[2]}};
}
V3 scale(const V3& a, double s) {
  return V3{{a[0] * s, a[1] * s, a[2] * s}};
}
double dot(const V3& a, const V3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
V3 cross(const V3& a, const V3& b) {
  return V3{{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}
double norm(const V3& a) {
  return std::sqrt(dot(a, a));
}

/// The normal (b − a) × (c − a), of length twice the area.
V3 normal(const V3& a, const V3& b, const V3& c) {
  return cross(sub(b, a), sub(c, a));
}

/// The smallest angle in degrees (0 for a degenerate triangle).
double min_angle(const V3& a, const V3& b, const V3& c) {
  const double la = norm(sub(b, c)), lb = norm(sub(c, a)), lc = norm(sub(a, b));
  const double twice_area = norm(normal(a, b, c));
  if (!(twice_area > 0)) return 0.0;
  // The smallest angle is opposite the shortest edge: sin = 2·area / (product of the other two).
  double s, p;
  if (la <= lb && la <= lc) {
    s = twice_area, p = lb * lc;
  } else if (lb <= lc) {
    s = twice_area, p = la * lc;
  } else {
    s = twice_area, p = la * lb;
  }
  return std::asin(std::min(1.0, s / p)) * 180.0 / std::numbers::pi;
}

/// Non-degenerate well above rounding (check_mesh's threshold is 64·2⁻⁵²·ℓ²).
bool usable(const V3& a, const V3& b, const V3& c) {
  const double l =
      std::max({dot(sub(b, a), sub(b, a)), dot(sub(c, b), sub(c, b)), dot(sub(a, c), sub(a, c))});
  const double area2 = norm(normal(a, b, c));
  return std::isfinite(area2) && area2 > 1e-9 * l;
}

/// A symmetric 4×4 quadric: Σ w (n·x + d)² over planes.
struct Quadric {
  std::array<double, 10> q{};  // a², ab, ac, ad, b², bc, bd, c², cd, d²
  void add_plane(const V3& n, double d, double w) {
    const double a = n[0], b = n[1], c = n[2];
    const std::array<double, 10> t{a * a, a * b, a * c, a * d, b * b,
                                   b * c, b * d, c * c, c * d, d * d};
    for (size_t i = 0; i < 10; ++i) q[i] += w * t[i];
  }
  Quadric operator+(const Quadric& o) const {
    Quadric r;
    for (size_t i = 0; i < 10; ++i) r.q[i] = q[i] + o.q[i];
    return r;
  }
  double eval(const V3& x) const {
    const double X = x[0], Y = x[1], Z = x[2];
    return q[0] * X * X + 2 * q[1] * X * Y + 2 * q[2] * X * Z + 2 * q[3] * X + q[4] * Y * Y +
           2 * q[5] * Y * Z + 2 * q[6] * Y + q[7] * Z * Z + 2 * q[8] * Z + q[9];
  }
  /// The minimiser, when the 3×3 system is well conditioned.
  bool minimiser(V3& x) const {
    const double a = q[0], b = q[1], c = q[2], e = q[4], f = q[5], h = q[7];
    const double det = a * (e * h - f * f) - b * (b * h - f * c) + c * (b * f - e * c);
    const double scale_ = std::max({std::abs(a), std::abs(e), std::abs(h)});
    if (!(std::abs(det) > 1e-6 * scale_ * scale_ * scale_)) return false;
    const double r0 = -q[3], r1 = -q[6], r2 = -q[8];
    x[0] = (r0 * (e * h - f * f) - b * (r1 * h - f * r2) + c * (r1 * f - e * r2)) / det;
    x[1] = (a * (r1 * h - f * r2) - r0 * (b * h - f * c) + c * (b * r2 - r1 * c)) / det;
    x[2] = (a * (e * r2 - r1 * f) - b * (b * r2 - r1 * c) + r0 * (b * f - e * c)) / det;
    return std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]);
  }
};

/// Triangle boxes in a uniform hash grid of side h; the candidates near a box.
class SpatialHash {
 public:
  SpatialHash(const V3& origin, double h) : origin_(origin), h_(h) {}
  void insert(uint32_t t, const V3& lo, const V3& hi) {
    visit(lo, hi, [&](uint64_t k) { cells_[k].push_back(t); });
  }
  void erase(uint32_t t, const V3& lo, const V3& hi) {
    visit(lo, hi, [&](uint64_t k) {
      auto& v = cells_[k];
      const auto it = std::find(v.begin(), v.end(), t);
      if (it != v.end()) {
        *it = v.back();
        v.pop_back();
      }
    });
  }
  /// Calls f(t) for every triangle in a cell the box meets (possibly more than once).
  template <class F>
  void query(const V3& lo, const V3& hi, F&& f) const {
    visit(lo, hi, [&](uint64_t k) {
      const auto it = cells_.find(k);
      if (it == cells_.end()) return;
      for (const uint32_t t : it->second) f(t);
    });
  }

 private:
  template <class F>
  void visit(const V3& lo, const V3& hi, F&& f) const {
    std::array<int64_t, 3> a, b;
    for (int i = 0; i < 3; ++i) {
      a[static_cast<size_t>(i)] = static_cast<int64_t>(std::floor((lo[i] - origin_[i]) / h_));
      b[static_cast<size_t>(i)] = static_cast<int64_t>(std::floor((hi[i] - origin_[i]) / h_));
    }
    for (int64_t z = a[2]; z <= b[2]; ++z)
      for (int64_t y = a[1]; y <= b[1]; ++y)
        for (int64_t x = a[0]; x <= b[0]; ++x)
          f((static_cast<uint64_t>(x) & 0x1fffff) | ((static_cast<uint64_t>(y) & 0x1fffff) << 21) |
            ((static_cast<uint64_t>(z) & 0x1fffff) << 42));
  }
  V3 origin_;
  double h_;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
};

/// The closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
V3 closest_on_triangle(const V3& p, const V3& a, const V3& b, const V3& c) {
  const V3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const V3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return add(a, scale(ab, d1 / (d1 - d3)));
  const V3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return add(a, scale(ac, d2 / (d2 - d6)));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
  const double denom = 1.0 / (va + vb + vc);
  return add(a, add(scale(ab, vb * denom), scale(ac, vc * denom)));
}

/// The plain mesh, kept as the estimate of the surface that vertices are moved onto: the
/// marching-simplices mesh interpolates the CDR's distances, so its points are the best estimate
/// of ∂A the CDR gives; simplified vertices placed on it keep the plain mesh's vertex accuracy
/// (a quadric's minimiser lies off a curved surface by about half the sag).
class Surface {
 public:
  Surface(const std::vector<V3>& vertices, const std::vector<Tri>& triangles, const V3& origin,
          double h)
      : vertices_(vertices),
        triangles_(triangles),
        hash_(origin, h),
        h_(h),
        seen_(triangles.size(), 0) {
    for (uint32_t t = 0; t < triangles_.size(); ++t) {
      V3 lo, hi;
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min({vertices_[triangles_[t][0]][i], vertices_[triangles_[t][1]][i],
                          vertices_[triangles_[t][2]][i]});
        hi[i] = std::max({vertices_[triangles_[t][0]][i], vertices_[triangles_[t][1]][i],
                          vertices_[triangles_[t][2]][i]});
      }
      hash_.insert(t, lo, hi);
    }
  }
  /// The closest point of the plain mesh within about h of p, or p itself when none is.
  V3 project(const V3& p) const { return project(p, h_); }
  /// project(p), or when no triangle is within about h of p, the closest point within about
  /// `reach` (the coarse start's vertices and chords across a crease may lie farther off).
  V3 project_far(const V3& p, double reach) const {
    const V3 q = project(p, h_);
    return q == p ? project(p, reach) : q;
  }
  /// The closest point of the plain mesh within about `reach` of p, or p itself when none is.
  V3 project(const V3& p, double reach) const {
    const V3 lo{{p[0] - reach, p[1] - reach, p[2] - reach}},
        hi{{p[0] + reach, p[1] + reach, p[2] + reach}};
    double best = std::numeric_limits<double>::infinity();
    V3 out = p;
    uint32_t best_t = kNone;
    ++query_;  // a triangle listed in several cells of the box is measured once
    hash_.query(lo, hi, [&](uint32_t t) {
      if (seen_[t] == query_) return;
      seen_[t] = query_;
      const Tri& tr = triangles_[t];
      const V3 q = closest_on_triangle(p, vertices_[tr[0]], vertices_[tr[1]], vertices_[tr[2]]);
      const V3 d = sub(q, p);
      const double dd = dot(d, d);
      // Ties (a point on a shared edge) go to the smaller triangle index: the same answer
      // whatever order the hash lists them in.
      if (dd < best || (dd == best && t < best_t)) best = dd, out = q, best_t = t;
    });
    return out;
  }

 private:
  std::vector<V3> vertices_;
  std::vector<Tri> triangles_;
  SpatialHash hash_;
  double h_;
  mutable std::vector<uint64_t> seen_;  // the query a triangle was last measured in
  mutable uint64_t query_ = 0;
};

/// The least coordinates of the vertices (0 for none): the origin of the spatial hashes.
V3 mesh_lower_corner(const std::vector<V3>& pos) {
  V3 lo{{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
         std::numeric_limits<double>::infinity()}};
  for (const V3& p : pos)
    for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], p[i]);
  if (pos.empty()) lo = V3{};
  return lo;
}

/// The target of the certificate's decisions for an error E: (E − γ/16) / (1 + 1/16), a
/// little below E. mesh_bound stops refining a triangle once its bound is within 1/16 (relative)
/// or γ/16 of its vertices' ε (docs/mesh_bound.md), so a triangle decided ≤ this target gets a
/// mesh_bound value ≤ E, and the reported bound of the result stays ≤ E.
double decision_target(const Cdr<3>& cdr, double e) {
  return std::max(0.0, (e - cdr.quant.gamma / 16.0) / (1.0 + 1.0 / 16.0));
}

class Adapter {
 public:
  Adapter(const Cdr<3>& cdr, Mesh<3>&& mesh, const Surface& surface, double max_error,
          const Exec& exec)
      : field_(cdr),
        max_error_(max_error),
        target_(decision_target(cdr, max_error)),
        exec_(exec),
        pos_(std::move(mesh.vertices)),
        tri_(std::move(mesh.simplices)),
        alive_(tri_.size(), 1),
        vertex_alive_(pos_.size(), 0),
        incident_(pos_.size()),
        version_(pos_.size(), 0),
        hash_(lower_corner(), 2 * cdr.frame.sigma),
        surface_(surface) {
    for (uint32_t t = 0; t < tri_.size(); ++t) {
      for (const uint32_t v : tri_[t]) {
        incident_[v].push_back(t);
        vertex_alive_[v] = 1;
      }
      const auto [lo, hi] = box(tri_[t]);
      hash_.insert(t, lo, hi);
    }
    seen_.assign(tri_.size(), 0);
    ring_stamp_.assign(pos_.size(), 0);
    moved_stamp_.assign(pos_.size(), 0);
    removed_mark_.assign(tri_.size(), 0);
    quadric_.resize(pos_.size());
    for (uint32_t v = 0; v < pos_.size(); ++v) quadric_[v] = plane_quadric(v);
    for (const Tri& t : tri_) volume_ += det(points(t));
    start_volume_ = volume_;
  }

  void run(AdaptiveStats& stats) {
    // Collapses, then shape, then collapses again where the better shape allows more (on the
    // ball the second round adds ~1.5 % of the collapses, on the bracket example most of them:
    // one round left 6 666 triangles where two leave under 1 000).
    for (int round = 0; round < 2; ++round) {
      stats.collapses += collapse_pass();
      for (int sweep = 0; sweep < 3; ++sweep) {
        stats.flips += flip_pass();
        stats.relocations += relocate_pass();
      }
      progress(0.5 * (round + 1));
    }
    stats.flips += flip_pass();
    stats.proposals += stats_.proposals;
    stats.certificate_asked += stats_.certificate_asked;
    stats.certified += stats_.certified;
  }

  Mesh<3> result() && {
    Mesh<3> out;
    std::vector<uint32_t> number(pos_.size(), kNone);
    for (uint32_t v = 0; v < pos_.size(); ++v)
      if (vertex_alive_[v] && !incident_[v].empty()) {
        number[v] = static_cast<uint32_t>(out.vertices.size());
        out.vertices.push_back(pos_[v]);
      }
    for (uint32_t t = 0; t < tri_.size(); ++t)
      if (alive_[t])
        out.simplices.push_back({number[tri_[t][0]], number[tri_[t][1]], number[tri_[t][2]]});
    return out;
  }

 private:
  // ---- helpers ----------------------------------------------------------------------------
  V3 lower_corner() const { return mesh_lower_corner(pos_); }
  std::pair<V3, V3> box(const std::array<V3, 3>& p) const {
    V3 lo, hi;
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min({p[0][i], p[1][i], p[2][i]});
      hi[i] = std::max({p[0][i], p[1][i], p[2][i]});
    }
    return {lo, hi};
  }
  std::pair<V3, V3> box(const Tri& t) const { return box(points(t)); }
  std::array<V3, 3> points(const Tri& t) const { return {pos_[t[0]], pos_[t[1]], pos_[t[2]]}; }

  void tick() {
    if ((++ticks_ & 1023) == 0) detail::throw_if_cancelled(exec_);
  }
  void progress(double f) {
    if (exec_.progress) exec_.progress(f);
  }

  /// The sorted neighbours of v.
  void neighbours(uint32_t v, std::vector<uint32_t>& out) const {
    out.clear();
    for (const uint32_t t : incident_[v])
      for (const uint32_t w : tri_[t])
        if (w != v) out.push_back(w);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  /// A proposed change: the triangles it removes and the ones it adds (vertex ids; positions
  /// from pos_ except `moved` at `moved_to`), each new one paired with the old one it replaces
  /// (kNone: compare with the old triangles' summed normal).
  struct Proposal {
    std::vector<uint32_t> removed;
    std::vector<Tri> added;
    std::vector<V3> old_normal;  // per added triangle: the normal it must keep
    uint32_t moved = kNone;
    V3 moved_to{};
  };
  V3 where(uint32_t v, const Proposal& p) const { return v == p.moved ? p.moved_to : pos_[v]; }

  /// Rules (2)–(4) of the file comment. `angle_floor`: every new triangle's smallest angle must
  /// be at least this; `must_raise`: and the new smallest angle above the old.
  bool acceptable(const Proposal& p, double angle_floor, double old_min, bool must_raise) {
    tick();
    ++stats_.proposals;

    std::vector<std::array<V3, 3>> pts(p.added.size());
    double new_min = 180.0;
    for (size_t k = 0; k < p.added.size(); ++k) {
      const Tri& t = p.added[k];
      pts[k] = {where(t[0], p), where(t[1], p), where(t[2], p)};
      if (!usable(pts[k][0], pts[k][1], pts[k][2])) return false;
      const V3 nn = normal(pts[k][0], pts[k][1], pts[k][2]);
      const V3& on = p.old_normal[k];
      if (!(dot(nn, on) >= kFoldCos * norm(nn) * norm(on))) return false;
      new_min = std::min(new_min, min_angle(pts[k][0], pts[k][1], pts[k][2]));
    }
    if (new_min < angle_floor) return false;
    if (must_raise && !(new_min > old_min + 1e-9)) return false;
    // The enclosed volume keeps its sign: a few large triangles can each turn by less than 60°
    // and still turn a thin part inside out, without any self-intersection (a random CSG scene,
    // 464 plain triangles → 4, volume 0.99 → −0.053, seed 20261214).
    if (!(keeps_volume_sign(volume_ + volume_change(p, pts)))) return false;
    // (3) self-intersections: against the others near each new triangle, then among the new.
    ++change_;
    for (const uint32_t r : p.removed) removed_mark_[r] = change_;  // replaced: not tested
    for (size_t k = 0; k < p.added.size(); ++k) {
      const mesh_detail::Triangle a{pts[k], p.added[k]};
      // Not a structured binding: clang (C++20 as implemented) cannot capture one in a lambda.
      const auto bounds = box(pts[k]);
      const auto& lo = bounds.first;
      const auto& hi = bounds.second;
      bool hit = false;
      ++query_;
      hash_.query(lo, hi, [&](uint32_t t) {
        if (hit || removed_mark_[t] == change_ || seen_[t] == query_) return;
        seen_[t] = query_;
        const auto q = points(tri_[t]);
        const auto [qlo, qhi] = box(q);
        for (int i = 0; i < 3; ++i)
          if (qlo[i] > hi[i] || lo[i] > qhi[i]) return;
        if (mesh_detail::triangles_intersect(a, mesh_detail::Triangle{q, tri_[t]}).intersect)
          hit = true;
      });
      if (hit) {
        outside_hit_ = true;  // depends on triangles beyond the change: not cached
        return false;
      }
      for (size_t j = 0; j < k; ++j)
        if (mesh_detail::triangles_intersect(a, mesh_detail::Triangle{pts[j], p.added[j]})
                .intersect)
          return false;
    }
    // (4) the certificate, last: the most expensive. The triangles' decisions, serially,
    // stopping at the first that fails: the largest first (it is the likeliest to fail), ties by
    // position in the proposal.
    ++stats_.certificate_asked;
    certificate_failed_ = true;  // until it passes
    std::vector<std::pair<double, size_t>> order(p.added.size());
    for (size_t k = 0; k < p.added.size(); ++k)
      order[k] = {-norm(normal(pts[k][0], pts[k][1], pts[k][2])), k};
    std::sort(order.begin(), order.end());
    std::vector<std::array<V3, 3>> ordered;
    ordered.reserve(order.size());
    for (const auto& [area, k] : order) ordered.push_back(pts[k]);
    // The moved vertex's own bound first: a triangle's bound covers its vertices, so a vertex
    // above E rejects without the triangles.
    if (p.moved != kNone && !field_.point_within(p.moved_to, target_)) return false;
    const bool yes = field_.triangles_within(ordered, target_);
    stats_.certified += yes ? 1 : 0;
    certificate_failed_ = !yes;
    return yes;
  }

  /// Applies an accepted proposal: the removed triangles' slots take the added ones (extra
  /// removed slots die), in order.
  void apply(const Proposal& p) {
    {
      std::vector<std::array<V3, 3>> pts(p.added.size());
      for (size_t k = 0; k < p.added.size(); ++k)
        pts[k] = {where(p.added[k][0], p), where(p.added[k][1], p), where(p.added[k][2], p)};
      volume_ += volume_change(p, pts);
    }
    ++clock_;
    for (const uint32_t r : p.removed)
      for (const uint32_t v : tri_[r]) ring_stamp_[v] = clock_;
    for (const Tri& t : p.added)
      for (const uint32_t v : t) ring_stamp_[v] = clock_;
    if (p.moved != kNone) moved_stamp_[p.moved] = clock_;
    for (const uint32_t r : p.removed) {
      const auto [lo, hi] = box(tri_[r]);
      hash_.erase(r, lo, hi);
      for (const uint32_t v : tri_[r]) {
        auto& inc = incident_[v];
        inc.erase(std::find(inc.begin(), inc.end(), r));
      }
    }
    if (p.moved != kNone) {
      pos_[p.moved] = p.moved_to;
      ++version_[p.moved];
    }
    for (size_t k = 0; k < p.removed.size(); ++k) {
      const uint32_t r = p.removed[k];
      if (k >= p.added.size()) {
        alive_[r] = 0;
        continue;
      }
      tri_[r] = p.added[k];
      for (const uint32_t v : tri_[r]) incident_[v].push_back(r);
      const auto [lo, hi] = box(tri_[r]);
      hash_.insert(r, lo, hi);
    }
  }

  /// 6× the signed volume under a triangle (a · (b × c)); their sum over a closed mesh is 6× the
  /// enclosed volume.
  static long double det(const std::array<V3, 3>& t) {
    const V3 n = cross(t[1], t[2]);
    return static_cast<long double>(t[0][0]) * n[0] + static_cast<long double>(t[0][1]) * n[1] +
           static_cast<long double>(t[0][2]) * n[2];
  }
  long double volume_change(const Proposal& p, const std::vector<std::array<V3, 3>>& added) const {
    long double d = 0;
    for (const auto& t : added) d += det(t);
    for (const uint32_t r : p.removed) d -= det(points(tri_[r]));
    return d;
  }
  /// The same sign as the start's volume, and not within 10⁻⁶ of it of zero.
  bool keeps_volume_sign(long double v) const {
    return start_volume_ > 0 ? v > 1e-6L * start_volume_ : v < 1e-6L * start_volume_;
  }

  /// Whether a proposal that failed (cached in `failed` under `key`) would be the same now: no
  /// triangle at `ends` replaced since, and no vertex of them (`ends` and their neighbour lists
  /// `a`, `b`) moved.
  bool unchanged_since_failure(const std::unordered_map<uint64_t, uint64_t>& failed, uint64_t key,
                               std::array<uint32_t, 2> ends, const std::vector<uint32_t>& a,
                               const std::vector<uint32_t>& b) const {
    const auto it = failed.find(key);
    if (it == failed.end()) return false;
    const uint64_t at = it->second;
    for (const uint32_t w : ends)
      if (ring_stamp_[w] > at || moved_stamp_[w] > at) return false;
    for (const uint32_t w : a)
      if (moved_stamp_[w] > at) return false;
    for (const uint32_t w : b)
      if (moved_stamp_[w] > at) return false;
    return true;
  }

  double min_angle_of(const std::vector<uint32_t>& tris) const {
    double m = 180.0;
    for (const uint32_t t : tris) {
      const auto p = points(tri_[t]);
      m = std::min(m, min_angle(p[0], p[1], p[2]));
    }
    return m;
  }

  // ---- edge collapses ----------------------------------------------------------------------
  Quadric plane_quadric(uint32_t v) const {
    Quadric q;
    for (const uint32_t t : incident_[v]) {
      const auto p = points(tri_[t]);
      const V3 nn = normal(p[0], p[1], p[2]);
      const double len = norm(nn);
      if (!(len > 0)) continue;
      const V3 unit = scale(nn, 1.0 / len);
      q.add_plane(unit, -dot(unit, p[0]), 0.5 * len);  // weighted by area
    }
    return q;
  }

  /// The queue's order: the least quadric error over the minimiser, the midpoint and the ends.
  double cost_of(uint32_t u, uint32_t v) const {
    const Quadric q = quadric_[u] + quadric_[v];
    const V3 a = pos_[u], b = pos_[v];
    const V3 mid = scale(add(a, b), 0.5);
    double c = std::min({q.eval(mid), q.eval(a), q.eval(b)});
    V3 x;
    if (q.minimiser(x) && norm(sub(x, mid)) <= norm(sub(a, b))) c = std::min(c, q.eval(x));
    return std::max(0.0, c);
  }

  /// The candidate positions of collapsing (u, v), cheapest first, with the cheapest cost.
  std::vector<V3> candidates(uint32_t u, uint32_t v, double& cost) const {
    const Quadric q = quadric_[u] + quadric_[v];
    const V3 a = pos_[u], b = pos_[v];
    const V3 mid = scale(add(a, b), 0.5);
    const double len = norm(sub(a, b));
    std::vector<std::pair<double, V3>> c;
    V3 x;
    if (q.minimiser(x) && norm(sub(x, mid)) <= len) {
      x = surface_.project(x);
      c.emplace_back(q.eval(x), x);
    }
    const V3 on = surface_.project(mid);
    c.emplace_back(q.eval(on), on);
    c.emplace_back(q.eval(a), a);
    c.emplace_back(q.eval(b), b);
    std::stable_sort(c.begin(), c.end(),
                     [](const auto& l, const auto& r) { return l.first < r.first; });
    cost = std::max(0.0, c.front().first);
    std::vector<V3> out;
    for (const auto& e : c) out.push_back(e.second);
    return out;
  }

  struct Entry {
    double cost;
    uint32_t u, v;
    uint64_t vu, vv;                        // versions when queued
    bool operator<(const Entry& o) const {  // the queue's top is the smallest (cost, u, v)
      if (cost != o.cost) return cost > o.cost;
      if (u != o.u) return u > o.u;
      return v > o.v;
    }
  };

  void push_edges(uint32_t u, std::priority_queue<Entry>& queue) {
    neighbours(u, scratch_);
    const std::vector<uint32_t> ns = scratch_;
    for (const uint32_t w : ns) {
      const uint32_t a = std::min(u, w), b = std::max(u, w);
      queue.push({cost_of(a, b), a, b, version_[a], version_[b]});
    }
  }

  /// Collapses (u, v) into u if some candidate position passes; returns whether it did.
  bool try_collapse(uint32_t u, uint32_t v) {
    // (1) the link condition, and degree ≥ 3 everywhere after.
    std::vector<uint32_t> nu, nv, common;
    neighbours(u, nu);
    neighbours(v, nv);
    std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
    if (common.size() != 2) return false;
    for (const uint32_t w : common)
      if (incident_[w].size() < 4) return false;
    if (incident_[u].size() + incident_[v].size() < 7) return false;  // keeps both ≥ 3 after
    const uint64_t key = (static_cast<uint64_t>(u) << 32) | v;
    if (unchanged_since_failure(collapse_failed_, key, {u, v}, nu, nv)) return false;
    outside_hit_ = false;
    Proposal p;
    std::vector<uint32_t> touched;
    for (const uint32_t t : incident_[u]) touched.push_back(t);
    for (const uint32_t t : incident_[v])
      if (std::find(touched.begin(), touched.end(), t) == touched.end()) touched.push_back(t);
    std::sort(touched.begin(), touched.end());
    // Survivors first, so that the removed slots beyond the added ones are the two that die.
    std::vector<uint32_t> dying;
    for (const uint32_t t : touched) {
      const Tri& tr = tri_[t];
      const bool has_u = tr[0] == u || tr[1] == u || tr[2] == u;
      const bool has_v = tr[0] == v || tr[1] == v || tr[2] == v;
      if (has_u && has_v) {
        dying.push_back(t);
        continue;
      }
      Tri n = tr;
      for (uint32_t& x : n)
        if (x == v) x = u;
      p.removed.push_back(t);
      p.added.push_back(n);
      const auto q = points(tr);
      p.old_normal.push_back(normal(q[0], q[1], q[2]));
    }
    if (dying.size() != 2) return false;
    for (const uint32_t t : dying) p.removed.push_back(t);
    p.moved = u;
    const double old_min = min_angle_of(touched);
    const double floor = std::min(kCollapseAngle, old_min);
    double cost = 0;
    const V3 end_u = pos_[u], end_v = pos_[v];
    bool refused = false;
    for (const V3& x : candidates(u, v, cost)) {
      const bool end = x == end_u || x == end_v;
      // Once the certificate refused a candidate, the other interior positions (projected
      // minimiser, projected midpoint) rarely pass and each would cost a decision; the two ends
      // are still tried (they keep a vertex where it is: at a sharp feature, the corner).
      if (refused && !end) continue;
      p.moved_to = x;
      certificate_failed_ = false;
      if (acceptable(p, floor, old_min, false)) {
        apply(p);
        quadric_[u] = quadric_[u] + quadric_[v];
        vertex_alive_[v] = 0;
        ++version_[v];
        return true;
      }
      refused = refused || certificate_failed_;
    }
    if (!outside_hit_) collapse_failed_[key] = clock_;
    return false;
  }

  std::int64_t collapse_pass() {
    std::priority_queue<Entry> queue;
    for (uint32_t t = 0; t < tri_.size(); ++t) {
      if (!alive_[t]) continue;
      for (size_t k = 0; k < 3; ++k) {
        const uint32_t a = tri_[t][k], b = tri_[t][(k + 1) % 3];
        if (a > b) continue;  // each edge once (from the triangle where it runs a → b, a < b)
        queue.push({cost_of(a, b), a, b, version_[a], version_[b]});
      }
    }
    std::int64_t done = 0;
    while (!queue.empty()) {
      const Entry e = queue.top();
      queue.pop();
      if (!vertex_alive_[e.u] || !vertex_alive_[e.v] || version_[e.u] != e.vu ||
          version_[e.v] != e.vv)
        continue;
      if (try_collapse(e.u, e.v)) {
        ++done;
        push_edges(e.u, queue);
      }
    }
    return done;
  }

  // ---- edge flips ----------------------------------------------------------------------------
  std::int64_t flip_pass() {
    std::int64_t done = 0;
    for (uint32_t t = 0; t < tri_.size(); ++t) {
      for (size_t k = 0; k < 3 && alive_[t]; ++k) {
        const uint32_t a = tri_[t][k], b = tri_[t][(k + 1) % 3], c = tri_[t][(k + 2) % 3];
        // The other triangle on edge (a, b): it runs b → a.
        uint32_t s = kNone, d = kNone;
        for (const uint32_t o : incident_[a]) {
          if (o == t) continue;
          const Tri& q = tri_[o];
          for (size_t j = 0; j < 3; ++j)
            if (q[j] == b && q[(j + 1) % 3] == a) s = o, d = q[(j + 2) % 3];
        }
        if (s == kNone || s < t || c == d) continue;       // each edge once
        if (min_angle_of({t, s}) >= kGoodAngle) continue;  // nothing to improve here
        if (incident_[a].size() < 4 || incident_[b].size() < 4) continue;
        bool exists = false;
        for (const uint32_t o : incident_[c]) {
          const Tri& q = tri_[o];
          if (q[0] == d || q[1] == d || q[2] == d) exists = true;
        }
        if (exists) continue;
        Proposal p;
        p.removed = {t, s};
        p.added = {Tri{a, d, c}, Tri{d, b, c}};
        const auto pt = points(tri_[t]), ps = points(tri_[s]);
        const V3 nt = normal(pt[0], pt[1], pt[2]), ns = normal(ps[0], ps[1], ps[2]);
        // Each new triangle must keep both old orientations: compare with the worse of the two.
        const double old_min = min_angle_of({t, s});
        p.old_normal = {nt, nt};
        if (!acceptable_flip(p, ns, old_min)) continue;
        apply(p);
        ++done;
      }
    }
    return done;
  }

  bool acceptable_flip(Proposal& p, const V3& ns, double old_min) {
    // Rule (2) against both old normals, then the common checks (normals vs nt).
    for (const Tri& tr : p.added) {
      const V3 nn = normal(pos_[tr[0]], pos_[tr[1]], pos_[tr[2]]);
      if (!(dot(nn, ns) >= kFoldCos * norm(nn) * norm(ns))) return false;
    }
    return acceptable(p, old_min, old_min, true);
  }

  // ---- vertex relocation ---------------------------------------------------------------------
  std::int64_t relocate_pass() {
    std::int64_t done = 0;
    for (uint32_t v = 0; v < pos_.size(); ++v) {
      if (!vertex_alive_[v] || incident_[v].empty()) continue;
      if (min_angle_of(incident_[v]) >= kGoodAngle) continue;  // nothing to improve here
      // The area-weighted normal and centroid of the triangles around v.
      V3 nsum{}, csum{};
      double wsum = 0;
      for (const uint32_t t : incident_[v]) {
        const auto p = points(tri_[t]);
        const V3 nn = normal(p[0], p[1], p[2]);
        const double w = norm(nn);
        nsum = add(nsum, nn);
        csum = add(csum, scale(add(add(p[0], p[1]), p[2]), w / 3));
        wsum += w;
      }
      const double nl = norm(nsum);
      if (!(wsum > 0) || !(nl > 0)) continue;
      const V3 unit = scale(nsum, 1.0 / nl);
      const V3 c = scale(csum, 1.0 / wsum);
      V3 step = sub(c, pos_[v]);
      step = sub(step, scale(unit, dot(step, unit)));  // tangential
      Proposal p;
      p.removed = incident_[v];
      std::sort(p.removed.begin(), p.removed.end());
      for (const uint32_t t : p.removed) {
        p.added.push_back(tri_[t]);
        const auto q = points(tri_[t]);
        p.old_normal.push_back(normal(q[0], q[1], q[2]));
      }
      p.moved = v;
      neighbours(v, scratch_);
      if (unchanged_since_failure(relocation_failed_, v, {v, v}, scratch_, {})) continue;
      outside_hit_ = false;
      const double old_min = min_angle_of(p.removed);
      bool moved = false;
      for (const double f : {1.0, 0.5}) {
        p.moved_to = surface_.project(add(pos_[v], scale(step, f)));
        if (acceptable(p, old_min, old_min, true)) {
          apply(p);
          ++done;
          moved = true;
          break;
        }
      }
      if (!moved && !outside_hit_) relocation_failed_[v] = clock_;
    }
    return done;
  }

  BoundField field_;
  double max_error_;
  double target_;  // what the decisions ask for (decision_target)
  const Exec& exec_;
  std::vector<V3> pos_;
  std::vector<Tri> tri_;
  std::vector<char> alive_, vertex_alive_;
  std::vector<std::vector<uint32_t>> incident_;
  std::vector<uint64_t> version_;
  SpatialHash hash_;
  const Surface& surface_;        // the plain mesh: where moved vertices go
  std::vector<Quadric> quadric_;  // Garland–Heckbert: of the original planes, summed on collapse
  std::vector<uint64_t> seen_, removed_mark_;
  uint64_t query_ = 0, change_ = 0;
  std::vector<uint32_t> scratch_;
  // Failed proposals not retried while nothing they depend on changed (the same answer): a
  // proposal around u and v (v = u for a relocation) depends on the triangles at u and v and
  // the positions of their vertices. ring_stamp_[w] is the clock_ of the last change that
  // replaced a triangle at w, moved_stamp_[w] of the last that moved w; a failure is cached
  // (key → clock_ then) unless a self-intersection with a triangle beyond the change decided it
  // (outside_hit_), which depends on more than that.
  std::vector<uint64_t> ring_stamp_, moved_stamp_;
  uint64_t clock_ = 0;
  bool outside_hit_ = false;
  long double volume_ = 0, start_volume_ = 0;  // 6× the enclosed volume: now, at the start
  bool certificate_failed_ = false;  // the last acceptable() was refused by the certificate
  std::unordered_map<uint64_t, uint64_t> collapse_failed_, relocation_failed_;
  uint64_t ticks_ = 0;

 public:
  AdaptiveStats stats_;  // the proposal counters, copied out by run()
};

/// V − E + F of a closed triangle mesh (E = 3F/2), counting the vertices triangles use.
std::int64_t closed_euler(const Mesh<3>& m) {
  std::vector<char> used(m.vertices.size(), 0);
  for (const Tri& t : m.simplices)
    for (const uint32_t v : t) used[v] = 1;
  const auto v = static_cast<std::int64_t>(std::count(used.begin(), used.end(), 1));
  return v - static_cast<std::int64_t>(m.simplices.size()) / 2;
}

/// True when no two vertices share a position (two coarse vertices projected onto one point of
/// the plain mesh would make triangles that the exact checks, which identify vertices by their
/// coordinates, could take for neighbours).
bool distinct_positions(std::vector<V3> p) {
  std::sort(p.begin(), p.end(), [](const V3& x, const V3& y) {
    return x[0] != y[0] ? x[0] < y[0] : x[1] != y[1] ? x[1] < y[1] : x[2] < y[2];
  });
  return std::adjacent_find(p.begin(), p.end()) == p.end();
}

/// The repair of a coarse start (docs/adaptive_mesh.md "The coarse start"): every triangle of
/// `mesh` (closed, manifold, oriented, non-degenerate) is decided within `target`; the refused
/// ones, and once none is refused both triangles of every exactly intersecting pair, have an
/// edge split at its midpoint moved onto the surface estimate (the edge whose midpoint moves
/// farthest: the chord across a crease; mesh_detail::split_sagging_edges), and only the
/// triangles replaced or added are decided again. True when a round ends with every triangle
/// certified, check_mesh content and no self-intersection: the acceptance of the coarse start.
/// False when a round refuses more than an eighth of the triangles (the repair is for local
/// failures: the sharp features the coarse lattice cuts across), the
/// refusals do not fall over kPatience rounds, the mesh reaches half of `plain_count` triangles, a
/// split leaves a degenerate triangle, or kRounds rounds do not end it. Every answer is a yes/no
/// per triangle or a conjunction of such, and the splits are serial: the same mesh for any thread
/// count.
bool repair_coarse_start(Mesh<3>& mesh, const BoundField& field, const Surface& surface,
                         double target, double reach, size_t plain_count, const Exec& exec,
                         std::int64_t& splits) {
  splits = 0;
  constexpr int kRounds = 16, kPatience = 3;
  std::vector<std::int64_t> history;  // the refusals of each round
  std::vector<char> fresh(mesh.simplices.size(), 1), certified(mesh.simplices.size(), 0);
  const auto place = [&](const V3& p) { return surface.project_far(p, reach); };
  for (int round = 0; round < kRounds; ++round) {
    detail::throw_if_cancelled(exec);
    const auto count = static_cast<std::int64_t>(mesh.simplices.size());
    if (round > 0 && 2 * mesh.simplices.size() >= plain_count) return false;
    certified.resize(mesh.simplices.size(), 0);
    // Stop as soon as the refusals certainly exceed the budget: the answer (too many) is then
    // the same whatever the order the chunks ran in.
    const std::int64_t budget = count / 8;
    std::atomic<std::int64_t> refused{0};
    const std::int64_t chunk = 256;
    detail::parallel_chunks_in_arena((count + chunk - 1) / chunk, exec, [&](std::int64_t c) {
      for (std::int64_t t = c * chunk; t < std::min(count, (c + 1) * chunk); ++t) {
        const auto ts = static_cast<size_t>(t);
        if (!fresh[ts]) continue;
        if (refused.load(std::memory_order_relaxed) > budget) return;
        const Tri& tr = mesh.simplices[ts];
        certified[ts] = field.triangle_within(mesh.vertices[tr[0]], mesh.vertices[tr[1]],
                                              mesh.vertices[tr[2]], target)
                            ? 1
                            : 0;
        if (!certified[ts]) ++refused;
      }
    });
    if (refused.load() > budget) return false;
    history.push_back(refused.load());
    // No progress over kPatience rounds: what is left is not what splits fix.
    if (history.size() > kPatience && history.back() > 0 &&
        history.back() >= history[history.size() - 1 - kPatience])
      return false;
    std::vector<uint32_t> bad;
    for (uint32_t t = 0; t < mesh.simplices.size(); ++t)
      if (!certified[t]) bad.push_back(t);
    if (bad.empty()) {
      MeshCheckOptions check;
      check.exec = exec;
      const MeshReport report = check_mesh<3>(mesh, check);
      if (!report.ok()) return false;
      const std::vector<char> usable(mesh.simplices.size(), 1);
      for (const mesh_detail::IntersectingPair& pair :
           mesh_detail::self_intersections(mesh, usable)) {
        bad.push_back(pair.s);
        bad.push_back(pair.t);
      }
      if (bad.empty()) return true;
      std::sort(bad.begin(), bad.end());
      bad.erase(std::unique(bad.begin(), bad.end()), bad.end());
    }
    std::fill(fresh.begin(), fresh.end(), 0);
    const std::int64_t split = mesh_detail::split_sagging_edges(mesh, bad, place, fresh);
    if (split == 0) return false;
    splits += split;
  }
  return false;
}

/// The coarse start (docs/adaptive_mesh.md "The coarse start"): the plain mesh of the coarse
/// estimate (src/mesh/coarse_start.hpp) at k = 8, else 4, else 2, its vertices moved onto the
/// fine plain mesh (the surface estimate) and repaired where it cuts across sharp features
/// (repair_coarse_start), accepted only if it is closed, manifold, oriented, free of
/// degenerate triangles and self-intersections (check_mesh, exact), has the plain mesh's Euler
/// characteristic, and every triangle is certified within `target`
/// (BoundField::triangle_within) — the same promises a plain mesh brings to adapt_mesh, and
/// every triangle as a collapse would have left it. Else the plain mesh itself (factor 1).
Mesh<3> coarse_start(const Cdr<3>& cdr, Mesh<3>&& plain, Surface& surface, double target,
                     const Exec& exec, AdaptiveStats& stats) {
  stats.coarse_factor = 1;
  const std::int64_t euler = closed_euler(plain);
  const BoundField field(cdr);
  for (const int k : {8, 4, 2}) {
    bool small = false;
    for (int i = 0; i < 3; ++i) small = small || cdr.frame.size[i] < 2 * k;
    if (small) continue;
    detail::throw_if_cancelled(exec);
    const Cdr<3> coarse = mesh_detail::coarse_estimate(cdr, plain.vertices, k, exec);
    MeshOptions options;
    options.exec = exec;
    Mesh<3> mesh = to_mesh<3>(coarse, options);
    if (mesh.simplices.empty() || mesh.simplices.size() >= plain.simplices.size()) continue;
    // A coarse vertex where the coarse lattice rounds off a sharp feature may lie more than σ
    // from the plain mesh: then the nearest point within kσ.
    for (V3& p : mesh.vertices) p = surface.project_far(p, k * cdr.frame.sigma);
    if (!distinct_positions(mesh.vertices)) continue;
    if (closed_euler(mesh) != euler) continue;
    // Cheap checks first, then the certificate of every triangle and the exact
    // self-intersection search, with the repair between them.
    MeshCheckOptions check;
    check.exec = exec;
    if (!check_mesh<3>(mesh, check).ok()) continue;
    std::int64_t splits = 0;
    if (!repair_coarse_start(mesh, field, surface, target, k * cdr.frame.sigma,
                             plain.simplices.size(), exec, splits))
      continue;
    const auto count = static_cast<std::int64_t>(mesh.simplices.size());
    stats.coarse_splits = splits;
    stats.coarse_factor = k;
    stats.coarse_triangles = count;
    return mesh;
  }
  return std::move(plain);
}

}  // namespace

double default_max_error(const Cdr<3>& cdr, double plain_bound) noexcept {
  return std::max(1.5 * plain_bound, cdr.frame.sigma / 4);
}

namespace {
/// E above min(4δ, the image box's diagonal) is taken as that: a mesh certified within the
/// smaller bound is within the larger, and every decision gathers the balls within E of its
/// triangles, so an enormous E made each decision read the whole image (and --max-error 1e308
/// failed in mesh_bound with "lies more than 2^40 cells from the image's origin"). 4δ is twice
/// the reach of the largest ball beyond the clip distance: far more than the plain mesh's bound
/// (about 0.2σ) and than any E a coarse mesh of the CDR needs.
double capped_max_error(const Cdr<3>& cdr, double e) noexcept {
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    const double side = cdr.frame.sigma * static_cast<double>(cdr.frame.size[i]);
    d2 += side * side;
  }
  return std::min({e, std::sqrt(d2), 4 * cdr.quant.gamma * cdr.quant.m});
}
}  // namespace

Mesh<3> adapt_mesh(const Cdr<3>& cdr, Mesh<3> mesh, double max_error, const Exec& exec,
                   AdaptiveStats* stats) {
  if (!(max_error >= 0) || !std::isfinite(max_error))
    throw Error("to_mesh: max_error " + detail::format_number(max_error) +
                " is not a finite non-negative length");
  max_error = capped_max_error(cdr, max_error);
  AdaptiveStats local;
  AdaptiveStats& s = stats ? *stats : local;
  s.max_error = max_error;
  s.plain_triangles = static_cast<std::int64_t>(mesh.simplices.size());
  if (mesh.simplices.empty()) return mesh;
  Surface surface(mesh.vertices, mesh.simplices, mesh_lower_corner(mesh.vertices), cdr.frame.sigma);
  Mesh<3> start =
      coarse_start(cdr, std::move(mesh), surface, decision_target(cdr, max_error), exec, s);
  Adapter adapter(cdr, std::move(start), surface, max_error, exec);
  adapter.run(s);
  return std::move(adapter).result();
}

Mesh<3> adaptive_mesh(const Cdr<3>& cdr, const MeshOptions& options, AdaptiveStats* stats) {
  if (!(options.max_error >= 0) || !std::isfinite(options.max_error))
    throw Error("to_mesh: max_error " + detail::format_number(options.max_error) +
                " is not a finite non-negative length");
  MeshOptions plain = options;
  plain.adaptive = false;
  Mesh<3> mesh = to_mesh<3>(cdr, plain);
  AdaptiveStats local;
  AdaptiveStats& s = stats ? *stats : local;
  double e = options.max_error;
  if (e == 0) {
    s.plain_bound = mesh_bound(cdr, mesh, options.exec, /*reverse=*/false).hausdorff_bound;
    e = default_max_error(cdr, s.plain_bound);
  }
  return detail::in_arena(options.exec,
                          [&] { return adapt_mesh(cdr, std::move(mesh), e, options.exec, &s); });
}

}  // namespace cedar
