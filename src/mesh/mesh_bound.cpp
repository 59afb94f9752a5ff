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
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "cedar/detail/frame_upward.hpp"
#include "cedar/detail/interval_upward.hpp"
#include "core/errors.hpp"
#include "core/huge_pages.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/sabotage.hpp"
#include "core/window.hpp"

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
  double mid[3] = {0, 0, 0};  // the centre rounded (for plain-arithmetic judgements)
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
  const double x = v[0] - b.mid[0], y = v[1] - b.mid[1], z = v[2] - b.mid[2];
  return std::sqrt(x * x + y * y + z * z) - b.r_lo;
}

/// ball_gap_approx(b, v) when it may be ≤ `limit`, else +∞ (no square root for the balls
/// clearly farther: ‖v − c‖² against (r + limit)², with a relative margin of 10⁻⁹ so that no
/// ball whose plain-arithmetic gap is ≤ limit is turned away; steering only, as above).
inline double ball_gap_within(const Ball& b, const V3& v, double limit) noexcept {
  const double x = v[0] - b.mid[0], y = v[1] - b.mid[1], z = v[2] - b.mid[2];
  const double d2 = x * x + y * y + z * z;
  const double t = b.r_lo + limit;
  if (t < 0.0 || d2 > t * t * (1.0 + 1e-9)) return kInf;
  return std::sqrt(d2) - b.r_lo;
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
  for (int i = 0; i < 3; ++i) {
    b.centre[static_cast<std::size_t>(i)] = c[i];
    b.mid[i] = 0.5 * (c[i].lo + c[i].hi);
  }
  const double k = std::fabs(static_cast<double>(u)) - 0.5;  // exact for |u| < 2^52
  b.r_lo = upward::mul_down(cdr.quant.gamma, k);
  b.r_hi = upward::mul_up(cdr.quant.gamma, k);
  return b;
}

/// The image's values, read cell by cell (surround included).
struct ImageValues {
  const Cdr<3>* cdr;
  std::int32_t operator()(const Index<3>& q) const noexcept { return cdr->value(q); }
  bool covers(const Index<3>&, const Index<3>&) const noexcept { return true; }
};

/// A window of them read once for many queries (mesh_bound's buckets).
struct WindowValues {
  const detail::Window<3>* w;
  std::int32_t operator()(const Index<3>& q) const noexcept { return w->at(q); }
  bool covers(const Index<3>& lo, const Index<3>& hi) const noexcept {
    for (int i = 0; i < 3; ++i) {
      if (lo[i] < w->lo[i] || hi[i] > w->lo[i] + w->extent[i]) return false;
    }
    return true;
  }
};

/// Calls f(ball, side) for every non-zero cell of lo ≤ q < hi whose ball may come within `reach`
/// of g: ‖g − ċ(q)‖ ≤ r + reach, judged in plain arithmetic with a margin far above its error
/// (skipping a ball only loosens a bound; the separation test passes the full reach it needs).
template <class Values, class F>
void for_each_near_ball(const Cdr<3>& cdr, const Values& values, const Index<3>& lo,
                        const Index<3>& hi, const V3& g, double reach, F&& f) {
  const double sigma = cdr.frame.sigma, gamma = cdr.quant.gamma;
  const double margin = 1e-9 * (reach + sigma) +
                        1e-12 * (std::fabs(g[0]) + std::fabs(g[1]) + std::fabs(g[2]) + sigma);
  // No ball is larger than rad(m) = γ(m − ½): a cell farther than that plus the reach from g
  // fails the test below, so each row is scanned only where it can pass (with a cell to spare).
  const double largest = gamma * (static_cast<double>(cdr.quant.m) - 0.5) + reach + margin;
  const double largest2 = largest * largest;
  Index<3> q;
  for (q[2] = lo[2]; q[2] < hi[2]; ++q[2]) {
    const double dz = g[2] - (cdr.frame.origin[2] + sigma * (static_cast<double>(q[2]) + 0.5));
    for (q[1] = lo[1]; q[1] < hi[1]; ++q[1]) {
      const double dy = g[1] - (cdr.frame.origin[1] + sigma * (static_cast<double>(q[1]) + 0.5));
      const double dyz = dy * dy + dz * dz;
      if (dyz > largest2 * (1 + 1e-9)) continue;
      const double half = std::sqrt(std::max(0.0, largest2 - dyz)) / sigma + 1.0;
      const double mid = (g[0] - cdr.frame.origin[0]) / sigma - 0.5;
      const auto x0 = std::max(lo[0], static_cast<std::int64_t>(std::floor(mid - half)));
      const auto x1 = std::min(hi[0], static_cast<std::int64_t>(std::ceil(mid + half)) + 1);
      for (q[0] = x0; q[0] < x1; ++q[0]) {
        const std::int32_t u = values(q);
        if (u == 0) continue;
        const double dx = g[0] - (cdr.frame.origin[0] + sigma * (static_cast<double>(q[0]) + 0.5));
        const double lim = gamma * (std::fabs(static_cast<double>(u)) - 0.5) + reach + margin;
        if (dx * dx + dyz > lim * lim) continue;
        f(ball_of(cdr, q, u), u > 0 ? 1 : 0);
      }
    }
  }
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
  // Judge every ball in plain arithmetic, then certify the winners only: the ball with the
  // smallest largest gap, and each vertex's nearest ball (for the Lipschitz bound). A ball that
  // loses only by rounding would improve the bound by a few ulps at most.
  std::size_t win = 0, near[3] = {0, 0, 0};
  double win_gap = kInf, near_gap[3] = {kInf, kInf, kInf};
  for (std::size_t k = 0; k < balls.size(); ++k) {
    const Ball& ball = balls[k];
    const double g[3] = {ball_gap_approx(ball, a), ball_gap_approx(ball, b),
                         ball_gap_approx(ball, c)};
    const double worst = std::max(g[0], std::max(g[1], g[2]));
    if (worst < win_gap) {
      win_gap = worst;
      win = k;
    }
    for (int v = 0; v < 3; ++v) {
      if (g[v] < near_gap[v]) {
        near_gap[v] = g[v];
        near[v] = k;
      }
    }
  }
  const V3* vertex[3] = {&a, &b, &c};
  double best = std::max(ball_gap_up(balls[win], a),
                         std::max(ball_gap_up(balls[win], b), ball_gap_up(balls[win], c)));
  double at[3];  // each vertex's certified nearest gap (upper bounds of d(v, ·))
  for (int v = 0; v < 3; ++v) at[v] = ball_gap_up(balls[near[v]], *vertex[v]);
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

// ---- the decision "≤ e?" ------------------------------------------------------------------------

/// The state of one decision: the balls of one side gathered once for the whole triangle, and a
/// pool of (ball, its approximate gap at the piece's centroid) lists: each subdivision level
/// appends its children's lists and drops them after.
struct WithinSearch {
  struct Entry {
    std::uint32_t ball;
    double gap;  // ball_gap_approx at the centroid of the piece the list is for
  };
  const std::vector<Ball>* balls = nullptr;
  std::vector<Entry> pool;
  double e = 0;       // the target
  double eta = 0;     // midpoint rounding per level
  double margin = 0;  // far above the plain arithmetic's error in the pruning judgements
  int max_depth = 4;
};

V3 centroid(const V3& a, const V3& b, const V3& c) noexcept {
  V3 g;
  for (int i = 0; i < 3; ++i) g[i] = (a[i] + b[i] + c[i]) / 3.0;
  return g;
}

/// True only when max over the closed triangle abc of d(·, ∪ balls) ≤ e is certified, for the
/// balls of pool[begin, end): those that may come within e of some point of abc (any other ball
/// is farther than e from all of it and cannot help). As side_bound: the single-ball convexity
/// bound max_v g_β(v), or the Lipschitz bound d(v, β) + max_w ‖v − w‖, plus level·η; otherwise
/// the four children, each of which must pass (stopping at the first that does not). A ball can
/// give a bound ≤ e only if g_β(centroid) ≤ e (g_β is convex, so its value at the centroid is at
/// most the largest at the vertices; and it is 1-Lipschitz, and the centroid is within the
/// longest edge of every vertex), so only those are judged (approximately: a misjudged ball only
/// makes the answer more often false, never a wrong true).
bool side_within(WithinSearch& s, std::size_t begin, std::size_t end, const V3& a, const V3& b,
                 const V3& c, int level) {
  const std::vector<Ball>& balls = *s.balls;
  const double limit = s.e + s.margin;
  const double ab = distance_up(a, b), bc = distance_up(b, c), ca = distance_up(c, a);
  const double reach[3] = {std::max(ab, ca), std::max(ab, bc), std::max(bc, ca)};
  const V3* vertex[3] = {&a, &b, &c};
  const double slack = level * s.eta;  // rounded up (upward scope)
  std::uint32_t win = 0, near[3] = {0, 0, 0};
  double win_gap = kInf, near_gap[3] = {kInf, kInf, kInf};
  const auto judge = [&](std::size_t k, bool nearest) {
    const std::uint32_t id = s.pool[k].ball;
    const Ball& ball = balls[id];
    const double gv[3] = {ball_gap_approx(ball, a), ball_gap_approx(ball, b),
                          ball_gap_approx(ball, c)};
    if (nearest) {
      for (int v = 0; v < 3; ++v) {
        if (gv[v] < near_gap[v]) {
          near_gap[v] = gv[v];
          near[v] = id;
        }
      }
    }
    const double worst = std::max(gv[0], std::max(gv[1], gv[2]));
    if (worst < win_gap) {
      win_gap = worst;
      win = id;
    }
  };
  if (std::min(reach[0], std::min(reach[1], reach[2])) <= limit) {
    // The Lipschitz bound may decide (a vertex within e of the others): every ball is judged.
    for (std::size_t k = begin; k < end; ++k) {
      if (s.pool[k].gap > limit) continue;  // cannot give a bound ≤ e here
      judge(k, true);
    }
  } else {
    // Only the single-ball bound can decide. A ball's largest gap at the vertices is at least
    // its gap at the centroid (convexity), so once a ball of largest gap W is found, a ball
    // whose centroid gap is ≥ W cannot beat it: start from the ball nearest the centroid and
    // skip those (approximate values; a misjudged ball only changes which ball is certified).
    std::size_t first = end;
    double nearest = kInf;
    for (std::size_t k = begin; k < end; ++k) {
      if (s.pool[k].gap < nearest) {
        nearest = s.pool[k].gap;
        first = k;
      }
    }
    if (first != end && nearest <= limit) {
      judge(first, false);
      for (std::size_t k = begin; k < end; ++k) {
        if (k == first || s.pool[k].gap > limit || s.pool[k].gap >= win_gap) continue;
        judge(k, false);
      }
    }
  }
  if (win_gap <= limit) {
    const Ball& w = balls[win];
    const double best = std::max(ball_gap_up(w, a), std::max(ball_gap_up(w, b), ball_gap_up(w, c)));
    if (best + slack <= s.e) return true;
  }
  for (int v = 0; v < 3; ++v) {
    if (!(near_gap[v] + reach[v] <= limit)) continue;
    if (ball_gap_up(balls[near[v]], *vertex[v]) + reach[v] + slack <= s.e) return true;
  }
  if (level >= s.max_depth) return false;
  const V3 mab = midpoint(a, b), mbc = midpoint(b, c), mca = midpoint(c, a);
  const std::array<std::array<V3, 3>, 4> children{
      {{a, mab, mca}, {mab, b, mbc}, {mca, mbc, c}, {mab, mbc, mca}}};
  for (const auto& t : children) {
    const V3 cg = centroid(t[0], t[1], t[2]);
    double rho = 0;
    for (const V3& v : t) rho = std::max(rho, distance_up(cg, v));
    const std::size_t first = s.pool.size();
    bool any = false;  // some ball may give this child a bound ≤ e
    for (std::size_t k = begin; k < end; ++k) {
      const std::uint32_t id = s.pool[k].ball;
      const double gap = ball_gap_within(balls[id], cg, limit + rho);
      if (gap - rho <= limit) {
        s.pool.push_back({id, gap});
        any = any || gap <= limit;
      }
    }
    const std::size_t last = s.pool.size();
    const bool ok = any && side_within(s, first, last, t[0], t[1], t[2], level + 1);
    s.pool.resize(first);
    if (!ok) return false;
  }
  return true;
}

/// The decision for the closed triangle abc from `cand`, balls that hold every ball within e of
/// it (inside the upward scope): per side, the balls that may come within e of it (g_β at the
/// centroid g minus ρ, g's farthest vertex rounded up, at most e), then side_within.
bool decide_triangle(const Cdr<3>& cdr, const Candidates& cand, const V3& a, const V3& b,
                     const V3& c, double e, WithinSearch& s) {
  const V3 g = centroid(a, b, c);
  double scale = 0;
  for (int i = 0; i < 3; ++i)
    scale = std::max(scale, std::max(std::fabs(a[i]), std::max(std::fabs(b[i]), std::fabs(c[i]))));
  const double rho = std::max(distance_up(g, a), std::max(distance_up(g, b), distance_up(g, c)));
  s.e = e;
  s.eta = scale * 0x1p-50;
  s.margin = 1e-9 * (e + rho + cdr.frame.sigma) + 1e-12 * (scale + cdr.frame.sigma);
  const double limit = e + s.margin;
  for (int k = 0; k < 2; ++k) {
    const std::vector<Ball>& balls = cand.side[k];
    s.balls = &balls;
    s.pool.clear();
    for (std::size_t i = 0; i < balls.size(); ++i) {
      const double gap = ball_gap_within(balls[i], g, limit + rho);
      if (gap - rho <= limit) s.pool.push_back({static_cast<std::uint32_t>(i), gap});
    }
    const std::size_t n = s.pool.size();
    if (n == 0 || !side_within(s, 0, n, a, b, c, 0)) return false;
  }
  return true;
}

/// triangles_within (inside the upward scope; vertices checked): one gather of the balls within
/// e + R of the triangles' vertex mean C (R: C's farthest vertex, rounded up), so every ball
/// that comes within e of one of them is there; then each triangle in order, stopping at the
/// first that fails.
template <class Values>
bool triangles_within_in(const Cdr<3>& cdr, double reach, const Values& values,
                         const std::vector<std::array<V3, 3>>& ts, double e) {
  if (!(e >= 0.0)) return false;
  if (ts.empty()) return true;
  V3 centre{};
  for (const auto& t : ts)
    for (const V3& v : t)
      for (int i = 0; i < 3; ++i) centre[i] += v[i];
  for (int i = 0; i < 3; ++i) centre[i] /= static_cast<double>(3 * ts.size());
  double radius = 0;
  for (const auto& t : ts)
    for (const V3& v : t) radius = std::max(radius, distance_up(centre, v));
  Index<3> lo, hi;
  if (!cell_window(cdr.frame, centre, centre, reach + e + radius, lo, hi)) return false;
  if (window_cells(lo, hi) > (std::int64_t{1} << 21)) return false;  // undecided: too large
  if (!values.covers(lo, hi)) return triangles_within_in(cdr, reach, ImageValues{&cdr}, ts, e);
  Candidates cand;
  for_each_near_ball(cdr, values, lo, hi, centre, e + radius,
                     [&](const Ball& ball, int side) { cand.side[side].push_back(ball); });
  WithinSearch s;
  s.pool.reserve(8 * std::max(cand.side[0].size(), cand.side[1].size()));
  for (const auto& t : ts)
    if (!decide_triangle(cdr, cand, t[0], t[1], t[2], e, s)) return false;
  return true;
}

/// A certified upper bound of ε(p) from the balls near p, read through `values` (inside the
/// upward scope; p checked). Windows of growing threshold t: the balls skipped (outside the
/// window, or filtered by for_each_near_ball) are more than t from p, so once both sides are ≤ t
/// the result is ε(p) up to rounding.
/// `nearest` (when given) receives the ball of each side that gave the bound (r_hi < 0 for none).
template <class Values>
double point_in(const Cdr<3>& cdr, double reach, const Values& values, const V3& p,
                Ball* nearest = nullptr) {
  const double sigma = cdr.frame.sigma;
  const double cap = BoundField::kMaxReachCells * sigma;
  for (double t = 0.25 * sigma;; t = std::min(2.0 * t, cap)) {
    Index<3> lo, hi;
    if (!cell_window(cdr.frame, p, p, reach + t, lo, hi)) {
      detail::fail("mesh_bound", "point", "lies more than 2^40 cells from the image's origin");
    }
    if (!values.covers(lo, hi)) return point_in(cdr, reach, ImageValues{&cdr}, p, nearest);
    double best[2] = {kInf, kInf};
    Ball found[2];
    found[0].r_hi = found[1].r_hi = -1;
    for_each_near_ball(cdr, values, lo, hi, p, t, [&](const Ball& b, int side) {
      const double gap = ball_gap_up(b, p);
      if (gap < best[side]) best[side] = gap, found[side] = b;
    });
    if ((best[0] <= t && best[1] <= t) || t >= cap) {
      if (nearest) nearest[0] = found[0], nearest[1] = found[1];
      return std::max(best[0], best[1]);
    }
  }
}

/// A cell and its value, 16 bytes: the ball a vertex's bound came from, kept for mesh_bound's
/// pass 2 (u = 0: none).
struct BallCell {
  std::int32_t q[3] = {0, 0, 0};
  std::int32_t u = 0;
};

/// The cell of ball b of `side` (found by for_each_near_ball from the image's values), when its
/// index fits and the image holds that value there; else u = 0. Checked against the image, so a
/// ball rebuilt from it (ball_of) is one of the CDR's own.
BallCell cell_of(const Cdr<3>& cdr, const Ball& b, int side) {
  BallCell out;
  if (!(b.r_hi >= 0)) return out;
  Index<3> q;
  for (int i = 0; i < 3; ++i) {
    const double x = std::round((b.mid[i] - cdr.frame.origin[i]) / cdr.frame.sigma - 0.5);
    if (!(std::fabs(x) < 2.0e9)) return out;
    q[i] = static_cast<std::int64_t>(x);
  }
  const double k = std::round(b.r_hi / cdr.quant.gamma + 0.5);
  if (!(k >= 1 && k < 2.0e9)) return out;
  const auto u = static_cast<std::int32_t>(side == 1 ? k : -k);
  if (cdr.value(q) != u) return out;
  const Ball again = ball_of(cdr, q, u);
  for (int i = 0; i < 3; ++i) {
    if (!(again.centre[static_cast<std::size_t>(i)].lo ==
              b.centre[static_cast<std::size_t>(i)].lo &&
          again.centre[static_cast<std::size_t>(i)].hi == b.centre[static_cast<std::size_t>(i)].hi))
      return out;
  }
  if (again.r_hi != b.r_hi || again.r_lo != b.r_lo) return out;
  for (int i = 0; i < 3; ++i) out.q[i] = static_cast<std::int32_t>(q[i]);
  out.u = u;
  return out;
}

/// A certified upper bound of max ε over the closed triangle abc (inside the upward scope;
/// vertices checked). Candidates: the balls within t + ρ of the centroid g (ρ: g's farthest
/// vertex), so a skipped ball is more than t from every point of the triangle; once both sides
/// are ≤ t no skipped ball could lower any part of the bound.
template <class Values>
double triangle_in(const Cdr<3>& cdr, double reach, const Values& values, const V3& a, const V3& b,
                   const V3& c, double enough, int max_depth = 4) {
  if (detail::sabotage_bound_vertices_only()) {  // a planted defect (test builds only)
    return std::max(point_in(cdr, reach, values, a),
                    std::max(point_in(cdr, reach, values, b), point_in(cdr, reach, values, c)));
  }
  const double sigma = cdr.frame.sigma;
  const double cap = BoundField::kMaxReachCells * sigma;
  V3 g;
  double scale = 0;
  for (int i = 0; i < 3; ++i) {
    g[i] = (a[i] + b[i] + c[i]) / 3.0;
    scale = std::max(scale, std::max(std::fabs(a[i]), std::max(std::fabs(b[i]), std::fabs(c[i]))));
  }
  const double rho = std::max(distance_up(g, a), std::max(distance_up(g, b), distance_up(g, c)));
  TriangleSearch s;
  s.tolerance_absolute = cdr.quant.gamma / 16.0;
  s.enough = enough;
  s.max_depth = max_depth;
  s.eta = scale * 0x1p-50;
  // The first threshold: what the caller would be content with, or a quarter cell.
  const double first = enough > 0.0 ? std::max(enough, sigma / 16.0) : sigma / 4.0;
  for (double t = first;; t = std::min(2.0 * t, cap)) {
    Index<3> lo, hi;
    if (!cell_window(cdr.frame, g, g, reach + t + rho, lo, hi)) {
      detail::fail("mesh_bound", "triangle", "lies more than 2^40 cells from the image's origin");
    }
    if (window_cells(lo, hi) > (std::int64_t{1} << 21)) {
      // A huge triangle: its vertices' bounds plus the Lipschitz term (certified, loose).
      const double pa = point_in(cdr, reach, values, a), pb = point_in(cdr, reach, values, b),
                   pc = point_in(cdr, reach, values, c);
      const double ab = distance_up(a, b), bc = distance_up(b, c), ca = distance_up(c, a);
      return std::min(pa + std::max(ab, ca),
                      std::min(pb + std::max(ab, bc), pc + std::max(bc, ca)));
    }
    if (!values.covers(lo, hi))
      return triangle_in(cdr, reach, ImageValues{&cdr}, a, b, c, enough, max_depth);
    Candidates cand;
    for_each_near_ball(cdr, values, lo, hi, g, t + rho,
                       [&](const Ball& ball, int side) { cand.side[side].push_back(ball); });
    double side[2];
    for (int k = 0; k < 2; ++k) side[k] = side_bound(std::move(cand.side[k]), a, b, c, 0, s);
    if ((side[0] <= t && side[1] <= t) || t >= cap) return std::max(side[0], side[1]);
  }
}

/// True when the closed triangle abc certainly meets no ball (inside the upward scope).
template <class Values>
bool separates_in(const Cdr<3>& cdr, double reach, const Values& values, const V3& a, const V3& b,
                  const V3& c) {
  V3 lo, hi, g;
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::min(a[i], std::min(b[i], c[i]));
    hi[i] = std::max(a[i], std::max(b[i], c[i]));
    g[i] = (a[i] + b[i] + c[i]) / 3.0;
  }
  // Every point of the triangle is within ρ (rounded up) of g, so a ball that meets it has
  // ‖g − ċ(q)‖ < r + ρ: for_each_near_ball with reach ρ passes every such ball (its margin is far
  // above the error of its plain arithmetic), and its centre lies within rad(m) of the box.
  const double rho = std::max(distance_up(g, a), std::max(distance_up(g, b), distance_up(g, c)));
  Index<3> klo, khi;
  if (!cell_window(cdr.frame, lo, hi, reach, klo, khi)) return false;
  if (window_cells(klo, khi) > (std::int64_t{1} << 24)) return false;  // undecided: too large
  if (!values.covers(klo, khi)) return separates_in(cdr, reach, ImageValues{&cdr}, a, b, c);
  // The triangle's geometry, enclosed: the normal N = (b − a) × (c − a), and per edge the
  // in-plane outward direction m = e × N (for a → b, b → c, c → a).
  using I3 = std::array<Interval, 3>;
  const auto iv = [](const V3& p) {
    return I3{Interval::raw(p[0], p[0]), Interval::raw(p[1], p[1]), Interval::raw(p[2], p[2])};
  };
  const I3 P[3] = {iv(a), iv(b), iv(c)};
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
  for_each_near_ball(cdr, values, klo, khi, g, rho, [&](const Ball& ball, int) {
    if (!separated) return;
    const double r2 = ball.r_hi * ball.r_hi;  // rounded up
    // The box's distance first: a lower bound of the distance to the triangle.
    double box2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const Interval& ci = ball.centre[static_cast<std::size_t>(i)];
      const double gap =
          std::max(0.0, std::max(upward::sub_down(lo[i], ci.hi), upward::sub_down(ci.lo, hi[i])));
      box2 = upward::add_down(box2, upward::mul_down(gap, gap));
    }
    if (box2 >= r2) return;
    if (!planar) {
      separated = false;  // undecided
      return;
    }
    // d(c, T)² ≥ h² + max_e (s_e⁺)²: h the distance to the plane, s_e the signed distance of the
    // centre's projection from edge e's line, positive outside (T lies in each edge's half-plane).
    const Interval hn = dot(sub3(ball.centre, P[0]), N);
    const Interval h2 = upward::div(upward::sqr(hn), N2);
    double outside = 0.0;  // lower bound of max_e (s_e⁺)²
    for (int e = 0; e < 3; ++e) {
      const Interval sn = dot(sub3(ball.centre, P[e]), M[e]);
      if (sn.lo > 0.0 && M2[e].lo > 0.0) {
        outside = std::max(outside, upward::div(upward::sqr(sn), M2[e]).lo);
      }
    }
    const double lower = upward::add_down(std::max(h2.lo, 0.0), outside);
    if (!(lower >= r2)) separated = false;  // meets the ball, or too close to decide
  });
  return separated;
}

}  // namespace

// ---- BoundField
// ----------------------------------------------------------------------------------

namespace {

std::atomic<std::uint64_t> next_field_id{1};

/// The cells one thread read last for a BoundField (point_within, triangle_within): queries
/// come in groups around one place (the triangles of one proposed change), so a window with a
/// few cells to spare serves most of them. A copy of the CDR's values: answers never depend on it.
struct CachedCells {
  std::uint64_t owner = 0;
  detail::Window<3> window;
};
thread_local CachedCells cached_cells;

/// The values for the cells lo ≤ q < hi of `field`'s CDR: the thread's cached window when it
/// covers them, else a new one read around them (nullptr when the box is too large to cache).
const detail::Window<3>* cells_for(const Cdr<3>& cdr, std::uint64_t id, const Index<3>& lo,
                                   const Index<3>& hi) {
  CachedCells& c = cached_cells;
  if (c.owner == id && WindowValues{&c.window}.covers(lo, hi)) return &c.window;
  constexpr std::int64_t kSpare = 2;  // cells on every side, for the next queries nearby
  Index<3> wlo, extent;
  std::int64_t cells = 1;
  for (int i = 0; i < 3; ++i) {
    wlo[i] = lo[i] - kSpare;
    extent[i] = hi[i] - lo[i] + 2 * kSpare;
    cells *= extent[i];
  }
  if (cells > (std::int64_t{1} << 18)) return nullptr;
  c.owner = 0;  // invalid while it is refilled (fill_window may throw)
  detail::fill_window<3>(cdr, wlo, extent, c.window);
  c.owner = id;
  return &c.window;
}

}  // namespace

BoundField::BoundField(const Cdr<3>& cdr)
    : cdr_(&cdr), reach_(cdr.quant.rad(cdr.quant.m).hi), id_(next_field_id.fetch_add(1)) {}

double BoundField::point(const Vec<3>& p) const {
  check_point(p, "point");
  RoundingScope scope(RoundingScope::Mode::upward);
  return point_in(*cdr_, reach_, ImageValues{cdr_}, p);
}

double BoundField::triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c) const {
  return triangle(a, b, c, 0.0);
}

double BoundField::triangle(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c,
                            double enough) const {
  check_point(a, "a");
  check_point(b, "b");
  check_point(c, "c");
  RoundingScope scope(RoundingScope::Mode::upward);
  return triangle_in(*cdr_, reach_, ImageValues{cdr_}, a, b, c, enough);
}

bool BoundField::point_within(const Vec<3>& p, double e) const {
  check_point(p, "point");
  if (!(e >= 0.0)) return false;
  RoundingScope scope(RoundingScope::Mode::upward);
  Index<3> lo, hi;
  if (!cell_window(cdr_->frame, p, p, reach_ + e, lo, hi)) {
    detail::fail("mesh_bound", "point", "lies more than 2^40 cells from the image's origin");
  }
  if (window_cells(lo, hi) > (std::int64_t{1} << 21)) return false;  // undecided: too large
  bool found[2] = {false, false};
  const auto look = [&](const Ball& b, int side) {
    if (!found[side] && ball_gap_up(b, p) <= e) found[side] = true;
  };
  if (const detail::Window<3>* w = cells_for(*cdr_, id_, lo, hi)) {
    for_each_near_ball(*cdr_, WindowValues{w}, lo, hi, p, e, look);
  } else {
    for_each_near_ball(*cdr_, ImageValues{cdr_}, lo, hi, p, e, look);
  }
  return found[0] && found[1];
}

bool BoundField::triangle_within(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c,
                                 double e) const {
  return triangles_within({{a, b, c}}, e);
}

bool BoundField::triangles_within(const std::vector<std::array<Vec<3>, 3>>& ts, double e) const {
  for (const auto& t : ts) {
    check_point(t[0], "a");
    check_point(t[1], "b");
    check_point(t[2], "c");
  }
  RoundingScope scope(RoundingScope::Mode::upward);
  if (detail::sabotage_bound_vertices_only()) {  // a planted defect (test builds only)
    const ImageValues v{cdr_};
    for (const auto& t : ts)
      for (const V3& p : t)
        if (!(point_in(*cdr_, reach_, v, p) <= e)) return false;
    return true;
  }
  if (!(e >= 0.0)) return false;
  // The window the decision reads (as triangles_within_in computes it), from the cache.
  V3 centre{};
  for (const auto& t : ts)
    for (const V3& v : t)
      for (int i = 0; i < 3; ++i) centre[i] += v[i];
  if (ts.empty()) return true;
  for (int i = 0; i < 3; ++i) centre[i] /= static_cast<double>(3 * ts.size());
  double radius = 0;
  for (const auto& t : ts)
    for (const V3& v : t) radius = std::max(radius, distance_up(centre, v));
  Index<3> lo, hi;
  if (cell_window(cdr_->frame, centre, centre, reach_ + e + radius, lo, hi)) {
    if (const detail::Window<3>* w = cells_for(*cdr_, id_, lo, hi))
      return triangles_within_in(*cdr_, reach_, WindowValues{w}, ts, e);
  }
  return triangles_within_in(*cdr_, reach_, ImageValues{cdr_}, ts, e);
}

bool BoundField::triangle_separates(const Vec<3>& a, const Vec<3>& b, const Vec<3>& c) const {
  check_point(a, "a");
  check_point(b, "b");
  check_point(c, "c");
  RoundingScope scope(RoundingScope::Mode::upward);
  return separates_in(*cdr_, reach_, ImageValues{cdr_}, a, b, c);
}

// ---- mesh_bound
// ----------------------------------------------------------------------------------

namespace {

/// The angle at corner o of triangle (o, x, y), in degrees (NaN for a zero edge).
double corner_angle(const V3& o, const V3& x, const V3& y) {
  double u[3], w[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = x[i] - o[i];
    w[i] = y[i] - o[i];
  }
  const double cx = u[1] * w[2] - u[2] * w[1], cy = u[2] * w[0] - u[0] * w[2],
               cz = u[0] * w[1] - u[1] * w[0];
  const double d = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), d) * (180.0 / M_PI);
}

/// The smallest of a triangle's three corner angles (a non-finite one counts as 0), computed only
/// at the corners that can hold it: the smallest angle is opposite the shortest edge, so a corner
/// whose opposite edge is longer by more than a relative 10⁻³ (in squared length) is skipped —
/// its angle is then larger by far more than the formula's rounding error. Below 0.01° (where
/// cancellation in the cross product grows) and for degenerate edges all three are computed. The
/// result is the same double as the minimum over all three corners.
double smallest_angle(const V3 (&p)[3]) {
  double e[3];  // e[k]: the squared length of the edge opposite corner k
  for (int k = 0; k < 3; ++k) {
    const V3& x = p[(k + 1) % 3];
    const V3& y = p[(k + 2) % 3];
    e[k] = 0;
    for (int i = 0; i < 3; ++i) e[k] += (x[i] - y[i]) * (x[i] - y[i]);
  }
  const double shortest = std::min({e[0], e[1], e[2]});
  const auto all_three = [&p] {
    double angle = 180.0;
    for (int k = 0; k < 3; ++k) {
      const double a = corner_angle(p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
      angle = std::min(angle, std::isfinite(a) ? a : 0.0);
    }
    return angle;
  };
  if (!(shortest > 0) || !std::isfinite(e[0] + e[1] + e[2])) return all_three();
  double angle = 180.0;
  for (int k = 0; k < 3; ++k) {
    if (e[k] > shortest * (1.0 + 1e-3)) continue;
    const double a = corner_angle(p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
    angle = std::min(angle, std::isfinite(a) ? a : 0.0);
  }
  return angle < 0.01 ? all_three() : angle;
}

}  // namespace

namespace {

/// The order key of a smallest angle (a double in [0, 180]): its float's bits. Rounding to float
/// is monotone (x ≤ y ⇒ float(x) ≤ float(y)), and the bits of non-negative floats order as
/// unsigned integers, so the keys order the angles up to ties within one float.
std::uint32_t angle_key(double angle) {
  const float f = static_cast<float>(angle);
  if (!(f > 0.0F)) return 0;  // 0 and −0 alike
  std::uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof bits);
  return bits;
}

/// The smallest angle of triangle t (0 when a vertex index is out of range).
double smallest_angle_of(const Mesh<3>& mesh, std::size_t t) {
  const auto& s = mesh.simplices[t];
  for (const auto v : s) {
    if (v >= mesh.vertices.size()) return 0.0;
  }
  const V3 p[3] = {mesh.vertices[s[0]], mesh.vertices[s[1]], mesh.vertices[s[2]]};
  return smallest_angle(p);
}

/// Counts of keys by 16-bit digit, one histogram a thread (integer sums: the same for any order).
using DigitCounts = std::vector<std::uint64_t>;

DigitCounts merged(tbb::enumerable_thread_specific<DigitCounts>& per_thread) {
  DigitCounts total(std::size_t{1} << 16, 0);
  for (const DigitCounts& h : per_thread) {
    for (std::size_t d = 0; d < total.size(); ++d) total[d] += h[d];
  }
  return total;
}

/// The digit holding the `rank`-th smallest (1-based) and how many lie in lower digits.
std::pair<std::uint32_t, std::uint64_t> digit_of_rank(const DigitCounts& counts,
                                                      std::uint64_t rank) {
  std::uint64_t below = 0;
  for (std::uint32_t d = 0; d < counts.size(); ++d) {
    if (below + counts[d] >= rank) return {d, below};
    below += counts[d];
  }
  return {static_cast<std::uint32_t>(counts.size() - 1), below};  // not reached: rank ≤ total
}

}  // namespace

// The nearest-rank value is selected without sorting or storing doubles: each triangle's smallest
// angle is computed once, in parallel, and kept as a 32-bit order key (angle_key); two parallel
// histogram passes (high, then low 16 bits) find the key K holding the rank and how many angles
// lie below it; only the triangles whose key is K have their angle computed again (the same
// double: the same code on the same inputs) and are selected exactly. So the result is the double
// nth_element over all the angles gave, for any thread count, with 4 bytes a triangle instead of
// 8 and no serial pass over the mesh.
double min_angle_percentile(const Mesh<3>& mesh, double percent, const Exec& exec) {
  const std::size_t count = mesh.simplices.size();
  if (count == 0) return 0.0;
  const double p = std::clamp(percent, 0.0, 100.0);
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(count)));
  rank = std::clamp<std::size_t>(rank, 1, count);
  constexpr std::int64_t kPiece = 1 << 14;  // triangles a task
  const auto pieces = static_cast<std::int64_t>((count + kPiece - 1) / kPiece);
  const auto piece_range = [count](std::int64_t piece) {
    const auto first = static_cast<std::size_t>(piece * kPiece);
    return std::pair{first, std::min(count, first + static_cast<std::size_t>(kPiece))};
  };
  Exec quiet = exec;
  quiet.progress = nullptr;
  // Uninitialised: every key is written by its piece, so the pages are first touched in parallel.
  detail::HugeArray<std::uint32_t> keys = detail::HugeArray<std::uint32_t>::uninitialised(count);
  const auto histograms = [] {
    return tbb::enumerable_thread_specific<DigitCounts>(
        [] { return DigitCounts(std::size_t{1} << 16, 0); });
  };
  return detail::in_arena(quiet, [&] {
    auto high = histograms();
    detail::parallel_chunks(pieces, quiet, [&](std::int64_t piece) {
      DigitCounts& h = high.local();
      const auto [first, last] = piece_range(piece);
      for (std::size_t t = first; t < last; ++t) {
        keys[t] = angle_key(smallest_angle_of(mesh, t));
        ++h[keys[t] >> 16];
      }
    });
    const auto [high_found, high_below] = digit_of_rank(merged(high), rank);
    const std::uint32_t high_digit = high_found;
    const std::uint64_t below_high = high_below;
    auto low = histograms();
    detail::parallel_chunks(pieces, quiet, [&](std::int64_t piece) {
      DigitCounts& h = low.local();
      const auto [first, last] = piece_range(piece);
      for (std::size_t t = first; t < last; ++t) {
        if (keys[t] >> 16 == high_digit) ++h[keys[t] & 0xFFFFU];
      }
    });
    const auto [low_digit, below_low] = digit_of_rank(merged(low), rank - below_high);
    const std::uint32_t key = high_digit << 16 | low_digit;
    // The angles of key K, piece by piece (their order does not matter to the selection).
    std::vector<std::vector<double>> tied(static_cast<std::size_t>(pieces));
    detail::parallel_chunks(pieces, quiet, [&](std::int64_t piece) {
      const auto [first, last] = piece_range(piece);
      for (std::size_t t = first; t < last; ++t) {
        if (keys[t] == key)
          tied[static_cast<std::size_t>(piece)].push_back(smallest_angle_of(mesh, t));
      }
    });
    std::vector<double> angles;
    for (const auto& piece : tied) angles.insert(angles.end(), piece.begin(), piece.end());
    const std::size_t at = rank - below_high - below_low - 1;  // 0-based within key K
    std::nth_element(angles.begin(), angles.begin() + static_cast<std::ptrdiff_t>(at),
                     angles.end());
    return angles[at];
  });
}

namespace {

/// Items (vertices or triangles) grouped by the 8³-cell block of a point of theirs, in a fixed
/// order (block, then item): each group's values are read once into a window around its block.
struct Buckets {
  std::vector<std::uint32_t> items;  // item indices, grouped
  std::vector<std::size_t> start;    // group g is items[start[g], start[g + 1])
  std::vector<Index<3>> block;       // group g's block
};

Buckets bucket(const Frame<3>& f, std::size_t count, const std::function<V3(std::size_t)>& at) {
  std::vector<std::pair<Index<3>, std::uint32_t>> keyed(count);
  for (std::size_t k = 0; k < count; ++k) {
    const V3 p = at(k);
    Index<3> key;
    for (int i = 0; i < 3; ++i) {
      const double t = std::floor((p[i] - f.origin[i]) / f.sigma);
      const auto cell = static_cast<std::int64_t>(std::clamp(t, -kMaxCellOffset, kMaxCellOffset));
      key[i] = detail::floor_div(cell, 8);
    }
    keyed[k] = {key, static_cast<std::uint32_t>(k)};
  }
  const auto less = [](const std::pair<Index<3>, std::uint32_t>& x,
                       const std::pair<Index<3>, std::uint32_t>& y) {
    for (int i = 2; i >= 0; --i) {
      if (x.first[i] != y.first[i]) return x.first[i] < y.first[i];
    }
    return x.second < y.second;
  };
  std::sort(keyed.begin(), keyed.end(), less);
  Buckets b;
  b.items.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    if (k == 0 || !(keyed[k].first == keyed[k - 1].first)) {
      b.start.push_back(k);
      b.block.push_back(keyed[k].first);
    }
    b.items.push_back(keyed[k].second);
  }
  b.start.push_back(count);
  return b;
}

/// The values of block `key`'s cells grown by `margin` cells on every side.
void read_block(const Cdr<3>& cdr, const Index<3>& key, std::int64_t margin, detail::Window<3>& w) {
  Index<3> lo, extent;
  for (int i = 0; i < 3; ++i) {
    lo[i] = key[i] * 8 - margin;
    extent[i] = 8 + 2 * margin;
  }
  detail::fill_window<3>(cdr, lo, extent, w);
}

}  // namespace

namespace {

/// max over the sides of min over the vertices' balls of that side (pass 1's) of the ball's
/// largest gap at the three vertices, rounded up (inside the upward scope): a certified upper
/// bound of max ε over the closed triangle abc (+∞ when a vertex has no ball of a side).
double vertex_balls_bound(const Cdr<3>& cdr, const std::vector<std::array<BallCell, 2>>& balls,
                          const std::array<std::uint32_t, 3>& tri, const V3& a, const V3& b,
                          const V3& c) {
  double out = 0;
  for (std::size_t side = 0; side < 2; ++side) {
    double best = kInf;
    for (const std::uint32_t v : tri) {
      const BallCell& cell = balls[v][side];
      if (cell.u == 0) continue;
      const Ball ball = ball_of(cdr, Index<3>{cell.q[0], cell.q[1], cell.q[2]}, cell.u);
      best = std::min(best,
                      std::max({ball_gap_up(ball, a), ball_gap_up(ball, b), ball_gap_up(ball, c)}));
    }
    out = std::max(out, best);
  }
  return out;
}

}  // namespace

void detail::check_mesh_for_bound(const Mesh<3>& mesh) {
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
}

MeshBound mesh_bound(const Cdr<3>& cdr, const Mesh<3>& mesh, const Exec& exec, bool reverse) {
  const std::size_t count = mesh.simplices.size();
  detail::check_mesh_for_bound(mesh);
  MeshBound out;
  out.triangles = static_cast<std::int64_t>(count);
  out.min_angle_p1 = min_angle_percentile(mesh, 1.0, exec);
  if (count == 0) {
    out.separates = true;  // no triangle meets a ball
    return out;
  }
  const double reach = cdr.quant.rad(cdr.quant.m).hi;
  const double sigma = cdr.frame.sigma;
  // The window around a block holds what the first search of a point or a triangle of about a
  // cell needs (rad(m) + σ + 2ρ); anything larger falls back to reading the image cell by cell.
  const auto margin = static_cast<std::int64_t>(std::ceil(reach / sigma)) + 6;

  // Pass 1: every used vertex's ε; the largest is a floor under the result, so a triangle whose
  // bound is already below it needs no refinement (the maximum cannot change).
  std::vector<char> used(mesh.vertices.size(), 0);
  for (const auto& s : mesh.simplices)
    for (const auto v : s) used[v] = 1;
  std::vector<std::uint32_t> used_vertices;
  for (std::size_t v = 0; v < used.size(); ++v)
    if (used[v]) used_vertices.push_back(static_cast<std::uint32_t>(v));
  const Buckets vb = bucket(cdr.frame, used_vertices.size(),
                            [&](std::size_t k) { return mesh.vertices[used_vertices[k]]; });
  std::vector<double> vertex_bound(used_vertices.size(), 0.0);
  // The ball of each side each vertex's bound came from (by vertex index): pass 2's cheap bound.
  std::vector<std::array<BallCell, 2>> vertex_balls(mesh.vertices.size());
  detail::parallel_chunks_in_arena(
      static_cast<std::int64_t>(vb.block.size()), exec, [&](std::int64_t g) {
        const auto gs = static_cast<std::size_t>(g);
        detail::Window<3> w;
        read_block(cdr, vb.block[gs], margin, w);
        RoundingScope scope(RoundingScope::Mode::upward);
        for (std::size_t k = vb.start[gs]; k < vb.start[gs + 1]; ++k) {
          const std::uint32_t item = vb.items[k];
          Ball nearest[2];
          vertex_bound[item] =
              point_in(cdr, reach, WindowValues{&w}, mesh.vertices[used_vertices[item]], nearest);
          for (int side = 0; side < 2; ++side)
            vertex_balls[used_vertices[item]][static_cast<std::size_t>(side)] =
                cell_of(cdr, nearest[side], side);
        }
      });
  double floor_bound = 0;
  for (const double e : vertex_bound) floor_bound = std::max(floor_bound, e);

  // Pass 2: every triangle's coarse bound (one level: convexity and Lipschitz, no subdivision),
  // and separation, by the block of its first vertex.
  const Buckets tb =
      bucket(cdr.frame, count, [&](std::size_t t) { return mesh.vertices[mesh.simplices[t][0]]; });
  std::vector<double> coarse(count, 0.0);
  // Once one triangle meets a ball the answer is false whatever the rest give: stop testing.
  std::atomic<bool> met{false};
  detail::parallel_chunks_in_arena(
      static_cast<std::int64_t>(tb.block.size()), exec, [&](std::int64_t g) {
        const auto gs = static_cast<std::size_t>(g);
        detail::Window<3> w;
        read_block(cdr, tb.block[gs], margin, w);
        RoundingScope scope(RoundingScope::Mode::upward);
        const WindowValues values{&w};
        for (std::size_t k = tb.start[gs]; k < tb.start[gs + 1]; ++k) {
          const std::uint32_t t = tb.items[k];
          const auto& s = mesh.simplices[t];
          const V3& a = mesh.vertices[s[0]];
          const V3& b = mesh.vertices[s[1]];
          const V3& c = mesh.vertices[s[2]];
          // A cheap certified bound first: for each side, the ball one vertex's bound came
          // from covers the whole triangle within its largest gap at the three vertices (the
          // distance to a ball is convex). If that is no more than the vertices' largest ε, the
          // triangle cannot raise the maximum — whatever its refined bound, it is at most
          // this — so the gather of its own candidates is skipped (the result is the same).
          const double cheap = vertex_balls_bound(cdr, vertex_balls, s, a, b, c);
          coarse[t] = cheap <= floor_bound
                          ? cheap
                          : triangle_in(cdr, reach, values, a, b, c, floor_bound, 0);
          if (!met.load(std::memory_order_relaxed) && !separates_in(cdr, reach, values, a, b, c)) {
            met = true;
          }
        }
      });
  // Pass 3: refine (subdivide) triangles in decreasing order of their coarse bound, until the
  // next coarse bound is no more than the largest refined one R: a triangle skipped then has
  // refined ≤ coarse ≤ R, so the result is the maximum R* of every triangle's refined bound
  // (refined with enough = the floor). A batch refines with enough = the R before it: a
  // subdivision stopped early returns a value ≤ that R ≤ R*, and the rest of the tree is the
  // same, so each triangle's value lies between its own refined bound and max(R, it), and the
  // result is still R*, whatever the batches and threads.
  std::vector<std::uint32_t> order(count);
  for (std::size_t t = 0; t < count; ++t) order[t] = static_cast<std::uint32_t>(t);
  std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) {
    return coarse[x] != coarse[y] ? coarse[x] > coarse[y] : x < y;
  });
  double refined_max = floor_bound;
  constexpr std::size_t kBatch = 256;
  std::vector<double> refined(kBatch, 0.0);
  for (std::size_t first = 0; first < count && coarse[order[first]] > refined_max;
       first += kBatch) {
    const std::size_t n = std::min(kBatch, count - first);
    const double skip_below = refined_max;
    detail::parallel_chunks_in_arena(static_cast<std::int64_t>(n), exec, [&](std::int64_t k) {
      const std::uint32_t t = order[first + static_cast<std::size_t>(k)];
      double r = coarse[t];
      if (r > skip_below) {
        const auto& s = mesh.simplices[t];
        RoundingScope scope(RoundingScope::Mode::upward);
        r = triangle_in(cdr, reach, ImageValues{&cdr}, mesh.vertices[s[0]], mesh.vertices[s[1]],
                        mesh.vertices[s[2]], skip_below);
      }
      refined[static_cast<std::size_t>(k)] = std::min(r, coarse[t]);
    });
    for (std::size_t k = 0; k < n; ++k) refined_max = std::max(refined_max, refined[k]);
  }
  out.hausdorff_bound = refined_max;
  out.separates = !met.load();
  if (reverse) out.hausdorff_bound_reverse = hausdorff_bound_reverse(cdr, mesh, exec);
  return out;
}

}  // namespace cedar
