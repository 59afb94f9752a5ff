// Issue 14, SPEC §3.2 [seed §6.2]: the certificate of a mesh — certified upper bounds of
// ε(p) = max(d(p, int K), d(p, ext K)) at points and over whole triangles, whether a triangle
// meets a certified ball, and mesh_bound over a mesh. Proofs: docs/mesh_bound.md.
//
// Certification never depends on which balls are looked at: the distance from p to one ball
// β = B°(c, r) is (‖p − c‖ − r)⁺, and d(p, int K) ≤ that for every interior ball, so any set of
// candidate balls gives an upper bound. The windows below only decide how tight it is (they are
// chosen so that, near the boundary, they hold every ball that could do better). The one place
// where a missed ball would be wrong, the separation test, scans every cell whose ball can reach
// the triangle, with a cell of margin.
//
// Arithmetic: inside one RoundingScope(upward) per call; distances are rounded up (‖v − c‖ from
// the interval enclosure of the centre), radii down (γ(|u| − ½) rounded down), so each
// (‖v − c‖ − r)⁺ is an upper bound of the exact real value. Round-to-nearest appears nowhere in a
// certified value; approximate values (candidate pruning, stopping rules) only steer the search.

#include "cedar/mesh_bound.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "cedar/detail/frame_upward.hpp"
#include "cedar/detail/interval_upward.hpp"
#include "core/errors.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"

namespace cedar {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using V3 = Vec<3>;

/// Points farther than this many cells from the origin are refused (as claims_at does): their
/// cell windows must stay far from int64 and double-precision limits.
constexpr double kMaxCellOffset = 1099511627776.0;  // 2^40

/// A certified ball: the enclosure of its centre and its radius rounded down / up.
struct Ball {
  std::array<Interval, 3> centre;
  double r_lo = 0;
  double r_hi = 0;
};

/// The candidate balls of one query, by side: [0] interior (u < 0), [1] exterior (u > 0).
struct Candidates {
  std::vector<Ball> side[2];
};

/// (‖v − c‖ − r)⁺ rounded up (inside the upward scope): an upper bound of d(v, β).
CEDAR_KERNEL double ball_gap_up(const Ball& b, const V3& v) noexcept {
  const Interval p[3] = {Interval::raw(v[0], v[0]), Interval::raw(v[1], v[1]),
                         Interval::raw(v[2], v[2])};
  const double d = upward::distance(p, b.centre, 3).hi;
  const double g = d - b.r_lo;  // rounded up: the scope is upward
  return g > 0.0 ? g : 0.0;
}

/// The same in plain arithmetic (to steer the search only).
inline double ball_gap_approx(const Ball& b, const V3& v) noexcept {
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    const double c =
        0.5 * (b.centre[static_cast<std::size_t>(i)].lo + b.centre[static_cast<std::size_t>(i)].hi);
    s += (v[i] - c) * (v[i] - c);
  }
  return std::sqrt(s) - b.r_lo;
}

/// ‖a − b‖ rounded up.
CEDAR_KERNEL double distance_up(const V3& a, const V3& b) noexcept {
  const Interval p[3] = {Interval::raw(a[0], a[0]), Interval::raw(a[1], a[1]),
                         Interval::raw(a[2], a[2])};
  const Interval q[3] = {Interval::raw(b[0], b[0]), Interval::raw(b[1], b[1]),
                         Interval::raw(b[2], b[2])};
  return upward::distance(p, q, 3).hi;
}

/// The midpoint (a + b)/2 as computed (within 2^-50·max|coordinate| of the exact one).
inline V3 midpoint(const V3& a, const V3& b) noexcept {
  V3 m;
  for (int i = 0; i < 3; ++i) m[i] = 0.5 * (a[i] + b[i]);
  return m;
}

void check_point(const V3& p, const char* what) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(p[i])) {
      detail::fail("mesh_bound", std::string(what) + "[" + std::to_string(i) + "]",
                   "must be finite");
    }
  }
}

/// The cells whose centres may lie in [lo − margin, hi + margin] (world box), with one cell to
/// spare against rounding; false when the box lies too far from the origin.
bool cell_window(const Frame<3>& f, const V3& lo, const V3& hi, double margin, Index<3>& klo,
                 Index<3>& khi) {
  for (int i = 0; i < 3; ++i) {
    const double a = std::floor((lo[i] - margin - f.origin[i]) / f.sigma - 0.5) - 1.0;
    const double b = std::ceil((hi[i] + margin - f.origin[i]) / f.sigma - 0.5) + 1.0;
    if (!(std::fabs(a) <= kMaxCellOffset) || !(std::fabs(b) <= kMaxCellOffset)) return false;
    klo[i] = static_cast<std::int64_t>(a);
    khi[i] = static_cast<std::int64_t>(b) + 1;  // exclusive
  }
  return true;
}

std::int64_t window_cells(const Index<3>& lo, const Index<3>& hi) {
  std::int64_t c = 1;
  for (int i = 0; i < 3; ++i) c *= std::max<std::int64_t>(0, hi[i] - lo[i]);
  return c;
}

/// The certified ball of cell q with value u ≠ 0 (inside the upward scope).
CEDAR_KERNEL Ball ball_of(const Cdr<3>& cdr, const Index<3>& q, std::int32_t u) noexcept {
  Ball b;
  const IBox<3> c = upward::centre<3>(cdr.frame, q);
  for (int i = 0; i < 3; ++i) b.centre[static_cast<std::size_t>(i)] = c[i];
  const double k = std::fabs(static_cast<double>(u)) - 0.5;  // exact for |u| < 2^52
  b.r_lo = upward::mul_down(cdr.quant.gamma, k);
  b.r_hi = upward::mul_up(cdr.quant.gamma, k);
  return b;
}

/// Calls f(ball, side) for every non-zero cell of the window (surround cells included).
template <class F>
void for_each_ball(const Cdr<3>& cdr, const Index<3>& lo, const Index<3>& hi, F&& f) {
  detail::for_each_index<3>(lo, hi, [&](const Index<3>& q) {
    const std::int32_t u = cdr.value(q);
    if (u != 0) f(ball_of(cdr, q, u), u > 0 ? 1 : 0);
  });
}

/// Keeps the balls that can matter for a point within `rho` of g once the bound is ≤ `bound`:
/// d(q, β) ≥ (‖g − c‖ − r) − ρ for such q (approximate; pruning only loosens).
void prune(std::vector<Ball>& balls, const V3& g, double rho, double bound) {
  const double keep = bound + rho;
  std::erase_if(balls, [&](const Ball& b) {
    const double x = ball_gap_approx(b, g);
    return x > keep + 1e-9 * (std::fabs(keep) + 1.0);
  });
}

// ---- the triangle term -------------------------------------------------------------------------

struct TriangleSearch {
  double tolerance_relative = 1.0 / 16.0;  // stop refining when within this of the vertices' ε
  double tolerance_absolute = 0;           // … or within this (γ/16)
  double enough = 0;                       // … or when the bound is ≤ this anyway
  int max_depth = 4;                       // at most 4^4 = 256 leaves per triangle
  double eta = 0;                          // midpoint rounding per level (2^-50·max|coordinate|)
};

/// Certified upper bound of max over the closed triangle abc of d(·, ∪ balls), for one side:
/// min over the balls of their largest gap at the three vertices (convexity), and the Lipschitz
/// bound min_v (d(v) + max_w ‖v − w‖); refined by splitting into four at the midpoints where that
/// is far above the vertices' own values. `level` subdivisions deep, the computed sub-triangle
/// is within level·η of the exact one, which is added (ε is 1-Lipschitz).
double side_bound(std::vector<Ball> balls, const V3& a, const V3& b, const V3& c, int level,
                  const TriangleSearch& s) {
  if (balls.empty()) return kInf;
  double best = kInf;
  double at[3] = {kInf, kInf, kInf};  // min over balls at each vertex (upper bounds)
  for (const Ball& ball : balls) {
    const double ga = ball_gap_up(ball, a), gb = ball_gap_up(ball, b), gc = ball_gap_up(ball, c);
    best = std::min(best, std::max(ga, std::max(gb, gc)));
    at[0] = std::min(at[0], ga);
    at[1] = std::min(at[1], gb);
    at[2] = std::min(at[2], gc);
  }
  const double ab = distance_up(a, b), bc = distance_up(b, c), ca = distance_up(c, a);
  best = std::min(best, at[0] + std::max(ab, ca));  // upward: sums rounded up
  best = std::min(best, at[1] + std::max(ab, bc));
  best = std::min(best, at[2] + std::max(bc, ca));
  const double vertices = std::max(at[0], std::max(at[1], at[2]));
  const double slack = level * s.eta;  // rounded up (upward scope)
  const bool close = best - vertices <= s.tolerance_relative * vertices + s.tolerance_absolute;
  if (level >= s.max_depth || close || best <= s.enough) return best + slack;
  // Split at the midpoints; each child keeps the balls that may still matter for it.
  const V3 mab = midpoint(a, b), mbc = midpoint(b, c), mca = midpoint(c, a);
  const std::array<std::array<V3, 3>, 4> children{
      {{a, mab, mca}, {mab, b, mbc}, {mca, mbc, c}, {mab, mbc, mca}}};
  double out = 0;
  for (const auto& t : children) {
    std::vector<Ball> keep = balls;
    V3 g;
    for (int i = 0; i < 3; ++i) g[i] = (t[0][i] + t[1][i] + t[2][i]) / 3.0;
    double rho = 0;
    for (const V3& v : t) rho = std::max(rho, distance_up(g, v));
    prune(keep, g, rho, best);
    out = std::max(out, side_bound(std::move(keep), t[0], t[1], t[2], level + 1, s));
  }
  // The parent's own bound is certified too: never return more than it.
  return std::min(best + slack, out);
}

}  // namespace

// ---- BoundField
// ----------------------------------------------------------------------------------

BoundField::BoundField(const Cdr<3>& cdr) : cdr_(&cdr), reach_(cdr.quant.rad(cdr.quant.m).hi) {}

double BoundField::point(const Vec<3>& p) const {
  check_point(p, "point");
  const Cdr<3>& cdr = *cdr_;
  const double sigma = cdr.frame.sigma;
  RoundingScope scope(RoundingScope::Mode::upward);
  double best[2] = {kInf, kInf};
  // Windows of growing radius: a ball whose centre lies outside a window of radius R around p
  // is at least R − rad(m) away, so once both sides are below that, no other ball can win.
  double margin = reach_ + 0.5 * sigma;
  while (true) {
    Index<3> lo, hi;
    if (!cell_window(cdr.frame, p, p, margin, lo, hi)) {
      detail::fail("mesh_bound", "point", "lies more than 2^40 cells from the image's origin");
    }
    best[0] = best[1] = kInf;
    for_each_ball(cdr, lo, hi, [&](const Ball& b, int side) {
      best[side] = std::min(best[side], ball_gap_up(b, p));
    });
    const double clear = margin - reach_;
    if ((best[0] <= clear && best[1] <= clear) || margin >= kMaxReachCells * sigma) break;
    margin = std::min(2.0 * margin, kMaxReachCells * sigma);
  }
  return std::max(best[0], best[1]);
}

double BoundField::triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c) const {
  return triangle(a, b, c, 0.0);
}

double BoundField::triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c,
                            double enough) const {
  check_point(a, "a");
  check_point(b, "b");
  check_point(c, "c");
  const Cdr<3>& cdr = *cdr_;
  const double sigma = cdr.frame.sigma;
  RoundingScope scope(RoundingScope::Mode::upward);
  V3 lo, hi, g;
  double scale = 0;
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::min(a[i], std::min(b[i], c[i]));
    hi[i] = std::max(a[i], std::max(b[i], c[i]));
    g[i] = (a[i] + b[i] + c[i]) / 3.0;
    scale = std::max(scale, std::max(std::fabs(lo[i]), std::fabs(hi[i])));
  }
  const double rho = std::max(distance_up(g, a), std::max(distance_up(g, b), distance_up(g, c)));
  TriangleSearch s;
  s.tolerance_absolute = cdr.quant.gamma / 16.0;
  s.enough = enough;
  s.eta = scale * 0x1p-50;
  double margin = reach_ + 0.5 * sigma;
  double result = kInf;
  while (true) {
    Index<3> klo, khi;
    if (!cell_window(cdr.frame, lo, hi, margin, klo, khi)) {
      detail::fail("mesh_bound", "triangle", "lies more than 2^40 cells from the image's origin");
    }
    if (window_cells(klo, khi) > (std::int64_t{1} << 21)) {
      // A huge triangle: its vertices' bounds plus the Lipschitz term (certified, loose).
      const double pa = point(a), pb = point(b), pc = point(c);
      const double ab = distance_up(a, b), bc = distance_up(b, c), ca = distance_up(c, a);
      return std::min(pa + std::max(ab, ca),
                      std::min(pb + std::max(ab, bc), pc + std::max(bc, ca)));
    }
    Candidates cand;
    for_each_ball(cdr, klo, khi,
                  [&](const Ball& ball, int side) { cand.side[side].push_back(ball); });
    // A ball outside the window is farther than `margin` from the bounding box, so its gap at
    // every point of the triangle exceeds margin − rad(m): once both sides are below that, no
    // other ball can lower any part of the bound.
    const double clear = margin - reach_;
    double side[2];
    for (int k = 0; k < 2; ++k) {
      // Keep what can matter anywhere on the triangle (approximate: d ≥ (‖g − c‖ − r) − ρ).
      double first = kInf;
      for (const Ball& ball : cand.side[k]) {
        first =
            std::min(first, std::max(ball_gap_approx(ball, a),
                                     std::max(ball_gap_approx(ball, b), ball_gap_approx(ball, c))));
      }
      prune(cand.side[k], g, rho, first);
      side[k] = side_bound(std::move(cand.side[k]), a, b, c, 0, s);
    }
    result = std::max(side[0], side[1]);
    if ((side[0] <= clear && side[1] <= clear) || margin >= kMaxReachCells * sigma) break;
    margin = std::min(2.0 * margin, kMaxReachCells * sigma);
  }
  return result;
}

bool BoundField::triangle_separates(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c) const {
  check_point(a, "a");
  check_point(b, "b");
  check_point(c, "c");
  const Cdr<3>& cdr = *cdr_;
  RoundingScope scope(RoundingScope::Mode::upward);
  V3 lo, hi;
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::min(a[i], std::min(b[i], c[i]));
    hi[i] = std::max(a[i], std::max(b[i], c[i]));
  }
  // Every ball that meets the triangle has its centre within rad(m) of it.
  Index<3> klo, khi;
  if (!cell_window(cdr.frame, lo, hi, reach_, klo, khi)) return false;
  if (window_cells(klo, khi) > (std::int64_t{1} << 24)) return false;  // undecided: too large
  // The triangle's geometry, enclosed: edges, the normal N = (b − a) × (c − a), and per edge the
  // in-plane outward direction m = e × N (for a → b, b → c, c → a).
  const auto iv = [](const V3& p) {
    return std::array<Interval, 3>{Interval::raw(p[0], p[0]), Interval::raw(p[1], p[1]),
                                   Interval::raw(p[2], p[2])};
  };
  const std::array<Interval, 3> P[3] = {iv(a), iv(b), iv(c)};
  using I3 = std::array<Interval, 3>;
  const auto sub3 = [](const I3& x, const I3& y) {
    return I3{upward::sub(x[0], y[0]), upward::sub(x[1], y[1]), upward::sub(x[2], y[2])};
  };
  const auto cross = [](const I3& x, const I3& y) {
    return I3{upward::sub(upward::mul(x[1], y[2]), upward::mul(x[2], y[1])),
              upward::sub(upward::mul(x[2], y[0]), upward::mul(x[0], y[2])),
              upward::sub(upward::mul(x[0], y[1]), upward::mul(x[1], y[0]))};
  };
  const auto dot = [](const I3& x, const I3& y) {
    return upward::add(upward::add(upward::mul(x[0], y[0]), upward::mul(x[1], y[1])),
                       upward::mul(x[2], y[2]));
  };
  const I3 N = cross(sub3(P[1], P[0]), sub3(P[2], P[0]));
  const Interval N2 = dot(N, N);
  const bool planar = N2.lo > 0.0;  // certainly not degenerate
  I3 M[3];
  Interval M2[3];
  for (int e = 0; e < 3; ++e) {
    M[e] = cross(sub3(P[(e + 1) % 3], P[e]), N);
    M2[e] = dot(M[e], M[e]);
  }
  bool separated = true;
  detail::for_each_index<3>(klo, khi, [&](const Index<3>& q) {
    const std::int32_t u = cdr.value(q);
    if (u == 0) return true;
    const Ball ball = ball_of(cdr, q, u);
    const double r2 = ball.r_hi * ball.r_hi;  // rounded up
    // The box's distance first: a lower bound of the distance to the triangle.
    Interval box2 = Interval::raw(0.0, 0.0);
    for (int i = 0; i < 3; ++i) {
      const Interval& ci = ball.centre[static_cast<std::size_t>(i)];
      const double gap =
          std::max(0.0, std::max(upward::sub_down(lo[i], ci.hi), upward::sub_down(ci.lo, hi[i])));
      box2 = upward::add(box2, Interval::raw(upward::mul_down(gap, gap), gap * gap));
    }
    if (box2.lo >= r2) return true;
    if (!planar) {
      separated = false;  // undecided
      return false;
    }
    // d(c, T)² ≥ h² + max_e (s_e⁺)²: h the distance to the plane, s_e the signed distance of the
    // centre's projection from edge e's line, positive outside (T lies in each edge's half-plane).
    const I3 w = sub3(ball.centre, P[0]);
    const Interval hn = dot(w, N);
    const Interval h2 = upward::div(upward::sqr(hn), N2);
    double outside = 0.0;  // lower bound of max_e (s_e⁺)²
    for (int e = 0; e < 3; ++e) {
      const Interval sn = dot(sub3(ball.centre, P[e]), M[e]);
      if (sn.lo > 0.0 && M2[e].lo > 0.0) {
        outside = std::max(outside, upward::div(upward::sqr(sn), M2[e]).lo);
      }
    }
    const double lower = upward::add_down(h2.lo, outside);
    if (!(lower >= r2)) {
      separated = false;  // meets the ball, or too close to decide
      return false;
    }
    return true;
  });
  return separated;
}

// ---- mesh_bound
// ----------------------------------------------------------------------------------

double min_angle_percentile(const Mesh<3>& mesh, double percent) {
  const std::size_t count = mesh.simplices.size();
  if (count == 0) return 0.0;
  std::vector<double> smallest(count, 0.0);
  for (std::size_t t = 0; t < count; ++t) {
    const auto& s = mesh.simplices[t];
    bool ok = true;
    for (const auto v : s) ok = ok && v < mesh.vertices.size();
    if (!ok) continue;
    const V3 p[3] = {mesh.vertices[s[0]], mesh.vertices[s[1]], mesh.vertices[s[2]]};
    double angle = 180.0;
    for (int k = 0; k < 3; ++k) {
      const V3& o = p[k];
      const V3& x = p[(k + 1) % 3];
      const V3& y = p[(k + 2) % 3];
      double u[3], w[3];
      for (int i = 0; i < 3; ++i) {
        u[i] = x[i] - o[i];
        w[i] = y[i] - o[i];
      }
      const double cx = u[1] * w[2] - u[2] * w[1], cy = u[2] * w[0] - u[0] * w[2],
                   cz = u[0] * w[1] - u[1] * w[0];
      const double d = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
      const double a = std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), d) * (180.0 / M_PI);
      angle = std::min(angle, std::isfinite(a) ? a : 0.0);
    }
    smallest[t] = angle;
  }
  const double p = std::clamp(percent, 0.0, 100.0);
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(count)));
  rank = std::clamp<std::size_t>(rank, 1, count);
  std::nth_element(smallest.begin(), smallest.begin() + static_cast<std::ptrdiff_t>(rank - 1),
                   smallest.end());
  return smallest[rank - 1];
}

MeshBound mesh_bound(const Cdr<3>& cdr, const Mesh<3>& mesh, const Exec& exec) {
  const std::size_t count = mesh.simplices.size();
  for (std::size_t t = 0; t < count; ++t) {
    for (const auto v : mesh.simplices[t]) {
      if (v >= mesh.vertices.size()) {
        detail::fail("mesh_bound", "triangle " + std::to_string(t),
                     "has vertex index " + std::to_string(v) + " out of range (" +
                         std::to_string(mesh.vertices.size()) + " vertices)");
      }
      for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(mesh.vertices[v][i])) {
          detail::fail("mesh_bound", "vertex " + std::to_string(v),
                       "has a coordinate that is not finite");
        }
      }
    }
  }
  MeshBound out;
  out.triangles = static_cast<std::int64_t>(count);
  out.min_angle_p1 = min_angle_percentile(mesh, 1.0);
  const BoundField field(cdr);
  constexpr std::int64_t kPiece = 1024;
  const auto total = static_cast<std::int64_t>(count);
  const std::int64_t pieces = (total + kPiece - 1) / kPiece;
  // Pass 1: every used vertex's ε; the largest is a floor under the result, so a triangle whose
  // bound is already below it needs no refinement (the maximum cannot change).
  std::vector<double> vertex_bound(mesh.vertices.size(), 0.0);
  std::vector<char> used(mesh.vertices.size(), 0);
  for (const auto& s : mesh.simplices)
    for (const auto v : s) used[v] = 1;
  const auto vertices = static_cast<std::int64_t>(mesh.vertices.size());
  detail::parallel_chunks_in_arena((vertices + kPiece - 1) / kPiece, exec, [&](std::int64_t k) {
    for (std::int64_t v = k * kPiece; v < std::min(vertices, (k + 1) * kPiece); ++v) {
      const auto s = static_cast<std::size_t>(v);
      if (used[s]) vertex_bound[s] = field.point(mesh.vertices[s]);
    }
  });
  double floor_bound = 0;
  for (const double e : vertex_bound) floor_bound = std::max(floor_bound, e);
  std::vector<double> piece_bound(static_cast<std::size_t>(pieces), 0.0);
  std::vector<char> piece_separates(static_cast<std::size_t>(pieces), 1);
  // Once one triangle meets a ball the answer is false whatever the rest give: stop testing.
  std::atomic<bool> met{false};
  detail::parallel_chunks_in_arena(pieces, exec, [&](std::int64_t k) {
    double worst = 0;
    bool separates = true;
    for (std::int64_t t = k * kPiece; t < std::min(total, (k + 1) * kPiece); ++t) {
      const auto& s = mesh.simplices[static_cast<std::size_t>(t)];
      const V3& a = mesh.vertices[s[0]];
      const V3& b = mesh.vertices[s[1]];
      const V3& c = mesh.vertices[s[2]];
      worst = std::max(worst, field.triangle(a, b, c, floor_bound));
      if (separates && !met.load(std::memory_order_relaxed)) {
        separates = field.triangle_separates(a, b, c);
        if (!separates) met = true;
      }
    }
    piece_bound[static_cast<std::size_t>(k)] = worst;
    piece_separates[static_cast<std::size_t>(k)] = separates ? 1 : 0;
  });
  out.hausdorff_bound = floor_bound;
  out.separates = true;
  for (std::int64_t k = 0; k < pieces; ++k) {
    out.hausdorff_bound = std::max(out.hausdorff_bound, piece_bound[static_cast<std::size_t>(k)]);
    out.separates = out.separates && piece_separates[static_cast<std::size_t>(k)] != 0;
  }
  return out;
}

}  // namespace cedar
