#pragma once
// src/verify: what the checks against a mesh share (check_mesh_correct.cpp, check_mesh_tight.cpp;
// issue 13, docs/mesh_import.md "Checking") — an evaluation that shares no code with the builder
// (src/mesh_import): triangles in a uniform grid of buckets instead of a BVH; the point–triangle
// distance by the closest point's barycentric region instead of the plane/edge enclosure; the
// winding number by a ray tilted off the z axis, decided in interval arithmetic and cast again in
// another direction when a crossing cannot be decided, instead of an x ray with exact predicates
// and symbolic perturbation. Only cedar's Interval (SPEC §1, tested against MPFI) is shared.
// Everything here is read-only after construction: safe to use from many threads.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "cedar/interval.hpp"
#include "cedar/mesh.hpp"

namespace cedar::verify::mesh {

using IV = Interval;
using IP = std::array<Interval, 3>;

inline IV dot(const IP& a, const IP& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline IP cross(const IP& a, const IP& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline IP minus(const IP& a, const IP& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline IP point(const Vec<3>& v) {
  return {IV(v[0]), IV(v[1]), IV(v[2])};
}

// Enclosure of the distance from the box p to the segment [a, b].
inline IV segment(const IP& p, const IP& a, const IP& b) {
  const IP e = minus(b, a), ap = minus(p, a);
  const IV ee = dot(e, e);
  IV t(0.0, 1.0);  // clamp((x − a)·e / e·e, 0, 1), or anything in [0, 1] for a point segment
  if (ee.lo > 0) t = max(min(dot(ap, e) / ee, IV(1.0)), IV(0.0));
  const IP r = {ap[0] - t * e[0], ap[1] - t * e[1], ap[2] - t * e[2]};
  return sqrt(dot(r, r));
}

// Enclosure of d(x, T) over the box p. The barycentric coordinates of the projection, v = V/D and
// w = W/D with D = d00·d11 − d01² > 0 (Cramer's rule), classify it by the signs of V, W and
// D − V − W: certainly inside — the distance to the projected point a + v·e0 + w·e1; certainly
// outside — the nearest edge; undecided (slivers) — at least the distance to the plane
// |(x − a)·n|/‖n‖ and to the triangle's box (`gap`, a lower bound), at most the nearest edge.
inline IV triangle(const IP& p, const std::array<IP, 3>& t, double gap) {
  const IV edges = min(min(segment(p, t[0], t[1]), segment(p, t[1], t[2])), segment(p, t[2], t[0]));
  const IP e0 = minus(t[1], t[0]), e1 = minus(t[2], t[0]), ap = minus(p, t[0]);
  const IV d00 = dot(e0, e0), d01 = dot(e0, e1), d11 = dot(e1, e1);
  const IV d20 = dot(ap, e0), d21 = dot(ap, e1);
  const IV den = d00 * d11 - sqr(d01);
  if (!(den.lo > 0)) return IV(std::min(gap, edges.hi), edges.hi);  // (near-)degenerate
  const IV vn = d11 * d20 - d01 * d21, wn = d00 * d21 - d01 * d20, un = den - vn - wn;
  if (vn.hi < 0 || wn.hi < 0 || un.hi < 0) return edges;
  const IP n = cross(e0, e1);
  const IV plane = abs(dot(ap, n)) / sqrt(dot(n, n));
  if (vn.lo >= 0 && wn.lo >= 0 && un.lo >= 0) {
    const IV v = vn / den, w = wn / den;
    const IP r = {ap[0] - v * e0[0] - w * e1[0], ap[1] - v * e0[1] - w * e1[1],
                  ap[2] - v * e0[2] - w * e1[2]};
    const IV foot = sqrt(dot(r, r));
    return IV(std::max(plane.lo, foot.lo), std::min({plane.hi, foot.hi, edges.hi}));
  }
  const double lo = std::max(plane.lo, gap);
  return IV(std::min(lo, edges.hi), edges.hi);
}

class Buckets {
 public:
  Buckets(const Mesh<3>& mesh, double size) : mesh_(mesh), size_(size) {
    lo_ = hi_ = mesh.vertices[mesh.simplices[0][0]];
    for (const auto& s : mesh.simplices)
      for (const auto k : s)
        for (int i = 0; i < 3; ++i) {
          lo_[i] = std::min(lo_[i], mesh.vertices[k][i]);
          hi_[i] = std::max(hi_[i], mesh.vertices[k][i]);
        }
    for (int i = 0; i < 3; ++i)
      n_[i] = std::max<std::int64_t>(1, static_cast<std::int64_t>((hi_[i] - lo_[i]) / size_) + 1);
    for (std::uint32_t t = 0; t < mesh.simplices.size(); ++t) {
      Vec<3> a = mesh.vertices[mesh.simplices[t][0]], b = a;
      for (const auto k : mesh.simplices[t])
        for (int i = 0; i < 3; ++i) {
          a[i] = std::min(a[i], mesh.vertices[k][i]);
          b[i] = std::max(b[i], mesh.vertices[k][i]);
        }
      boxes_.push_back({a, b});
      const auto l = cell(a), h = cell(b);
      for (std::int64_t z = l[2]; z <= h[2]; ++z)
        for (std::int64_t y = l[1]; y <= h[1]; ++y)
          for (std::int64_t x = l[0]; x <= h[0]; ++x) map_[key(x, y, z)].push_back(t);
    }
  }
  /// A lower bound of the gap between the box p and triangle t's bounding box (interval
  /// subtraction, rounded outward).
  double box_gap(const IP& p, std::uint32_t t) const {
    const auto& [a, b] = boxes_[t];
    IV s(0.0);
    for (int i = 0; i < 3; ++i) {
      const double g = std::max({(IV(a[i]) - p[i]).lo, (p[i] - IV(b[i])).lo, 0.0});
      s = s + sqr(IV(g));
    }
    return sqrt(s).lo;
  }
  /// Whether triangle t's box may meet the line p + s·d, s ≥ 0 (d_z = 1), judged in intervals
  /// over the box's z range.
  bool may_cross(const IP& p, const IP& d, std::uint32_t t) const {
    const auto& [a, b] = boxes_[t];
    if (b[2] < p[2].lo) return false;
    const IV s = IV(std::max(0.0, (IV(a[2]) - p[2]).lo), std::max(0.0, (IV(b[2]) - p[2]).hi));
    for (int i = 0; i < 2; ++i) {
      const IV x = p[i] + s * d[i];
      if (x.hi < a[i] || x.lo > b[i]) return false;
    }
    return true;
  }
  // The triangles of the buckets meeting the box [a, b] (each once, in index order).
  void query(const Vec<3>& a, const Vec<3>& b, std::vector<std::uint32_t>& out) const {
    out.clear();
    for (int i = 0; i < 3; ++i)
      if (b[i] < lo_[i] - size_ || a[i] > hi_[i] + size_) return;
    const auto l = cell(a), h = cell(b);
    for (std::int64_t z = l[2]; z <= h[2]; ++z)
      for (std::int64_t y = l[1]; y <= h[1]; ++y)
        for (std::int64_t x = l[0]; x <= h[0]; ++x) {
          const auto it = map_.find(key(x, y, z));
          if (it != map_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
        }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }
  std::array<IP, 3> tri(std::uint32_t t) const {
    const auto& s = mesh_.simplices[t];
    return {point(mesh_.vertices[s[0]]), point(mesh_.vertices[s[1]]), point(mesh_.vertices[s[2]])};
  }
  const Vec<3>& lo() const { return lo_; }
  const Vec<3>& hi() const { return hi_; }

 private:
  std::array<std::int64_t, 3> cell(const Vec<3>& p) const {
    std::array<std::int64_t, 3> c;
    for (int i = 0; i < 3; ++i) {
      const double f = std::floor((p[i] - lo_[i]) / size_);
      c[static_cast<std::size_t>(i)] = std::clamp<std::int64_t>(
          static_cast<std::int64_t>(std::clamp(f, -1.0, 1e15)), 0, n_[i] - 1);
    }
    return c;
  }
  static std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x) << 42) ^ (static_cast<std::uint64_t>(y) << 21) ^
           static_cast<std::uint64_t>(z);
  }
  const Mesh<3>& mesh_;
  double size_;
  Vec<3> lo_, hi_;
  Index<3> n_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> map_;
  std::vector<std::pair<Vec<3>, Vec<3>>> boxes_;
};

enum class Side { inside, outside, unknown };

// The side of the box p (every point of it, when the answer is not unknown) by a ray in one of a
// few tilted directions off +z; each crossing decided in intervals.
inline Side side_of(const IP& p, const Buckets& b, std::vector<std::uint32_t>& scratch) {
  static constexpr std::array<std::array<double, 2>, 4> kTilt = {{{0.0625, 0.03125},
                                                                  {-0.046875, 0.0546875},
                                                                  {0.0390625, -0.0703125},
                                                                  {-0.0234375, -0.0390625}}};
  for (const auto& tilt : kTilt) {
    const IP d = {IV(tilt[0]), IV(tilt[1]), IV(1.0)};
    const double len = std::max(0.0, b.hi()[2] - p[2].lo) + 1.0;
    Vec<3> a{p[0].lo - std::abs(tilt[0]) * len - 1e-9, p[1].lo - std::abs(tilt[1]) * len - 1e-9,
             p[2].lo};
    Vec<3> c{p[0].hi + std::abs(tilt[0]) * len + 1e-9, p[1].hi + std::abs(tilt[1]) * len + 1e-9,
             b.hi()[2] + 1.0};
    if (a[2] > b.hi()[2]) return Side::outside;
    b.query(a, c, scratch);
    int w = 0;
    bool undecided = false;
    for (const std::uint32_t t : scratch) {
      if (!b.may_cross(p, d, t)) continue;
      const auto v = b.tri(t);
      const IP e0 = minus(v[1], v[0]), e1 = minus(v[2], v[0]), ap = minus(p, v[0]);
      const IP n = cross(e0, e1);
      const IV nd = dot(n, d);
      const IP mnd = {-d[0], -d[1], -d[2]};
      const IV det = -nd;
      const IV un = dot(ap, cross(e1, mnd)), vn = dot(e0, cross(ap, mnd)),
               sn = dot(e0, cross(e1, ap));
      if (det.lo > 0 || det.hi < 0) {
        const IV u = un / det, vv = vn / det, s = sn / det, r = IV(1.0) - u - vv;
        if (u.hi < 0 || vv.hi < 0 || r.hi < 0 || s.hi < 0) continue;  // certainly missed
        if (u.lo > 0 && vv.lo > 0 && r.lo > 0 && s.lo > 0) {
          w += nd.lo > 0 ? 1 : -1;
          continue;
        }
      } else if (dot(n, n).hi == 0) {
        continue;  // an exactly degenerate triangle: no area, no crossing
      }
      undecided = true;
      break;
    }
    if (!undecided) return w != 0 ? Side::inside : Side::outside;
  }
  return Side::unknown;
}

/// The least enclosure of d(p, S) over the triangles that may come within `need` of the box p
/// (those farther are skipped: their distance is > need). Returns [min lo, min hi], each capped
/// by `need` (a triangle not evaluated is farther than need); `near` is scratch.
inline IV distance_within(const IP& p, double need, const Buckets& buckets,
                          std::vector<std::uint32_t>& near) {
  Vec<3> a, b;
  for (int i = 0; i < 3; ++i) a[i] = (p[i] - IV(need)).lo, b[i] = (p[i] + IV(need)).hi;
  buckets.query(a, b, near);
  double dlo = std::numeric_limits<double>::infinity(), dhi = dlo;
  for (const std::uint32_t t : near) {
    const double gap = buckets.box_gap(p, t);
    if (gap > need) continue;
    const IV e = triangle(p, buckets.tri(t), gap);
    dlo = std::min(dlo, e.lo);
    dhi = std::min(dhi, e.hi);
  }
  return IV::raw(std::min(dlo, need), std::min(dhi, std::numeric_limits<double>::max()));
}

}  // namespace cedar::verify::mesh
