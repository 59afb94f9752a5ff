#pragma once
// Cell-by-cell checks of images against the independent oracles of tests/oracles/ (SPEC §3.1,
// §4, §5.2). Every cell of the domain and a ring of surround cells around it is checked.
//
// Centres must be exact doubles (dyadic σ and origin), so that the oracle is asked about the
// very point the claim is about; check_exact_centres() verifies that for a frame.

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/frame.hpp"
#include "oracles/scene_oracle.hpp"

namespace cedar::test {

struct CheckReport {
  std::size_t checked = 0;                         ///< claims checked
  std::size_t violated = 0;                        ///< claims certainly false
  std::size_t undecided = 0;                       ///< the oracle's bracket could not decide
  std::string first;                               ///< the first violation, described
  std::map<std::int64_t, std::size_t> lost_steps;  ///< tightness: cells by steps they could gain
  std::size_t loose = 0;                           ///< tightness: cells that could gain a step

  void violation(const std::string& what) {
    if (violated++ == 0) first = what;
  }
};

/// Calls f(p) for every cell of the domain grown by `ring` cells on every side.
template <int n, class F>
void for_each_cell(const Frame<n>& frame, int ring, F&& f) {
  Index<n> p;
  for (int i = 0; i < n; ++i) p[i] = -ring;
  while (true) {
    f(p);
    int i = 0;
    for (; i < n; ++i) {
      if (++p[i] < frame.size[i] + ring) break;
      p[i] = -ring;
    }
    if (i == n) return;
  }
}

template <int n>
std::vector<double> as_vector(const Vec<n>& v) {
  return std::vector<double>(v.c.begin(), v.c.end());
}

template <int n>
std::string cell_text(const Index<n>& p, const Vec<n>& c, std::int32_t u) {
  std::string s = "cell (";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + std::to_string(p[i]);
  s += ") centre (";
  for (int i = 0; i < n; ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", c[i]);
    s += (i ? ", " : "") + std::string(buf);
  }
  return s + ") value " + std::to_string(u);
}

/// True when every centre of the frame (and of a ring around it) is an exact double.
template <int n>
bool check_exact_centres(const Frame<n>& frame, int ring = 1) {
  bool exact = true;
  for_each_cell<n>(frame, ring, [&](const Index<n>& p) {
    const IBox<n> c = frame.centre(p);
    for (int i = 0; i < n; ++i) exact = exact && c[i].is_point();
  });
  return exact;
}

/// SPEC §3.1 validity of a CDR against an exact shape: u > 0 ⇒ d ≥ rad(u), u < 0 ⇒ −d ≥ rad(u).
/// Also SPEC §5.2 tightness for |u| < m: γ(|u| + ½) > |d| (no value could grow by a step), with
/// u = 0 tight when |d| < γ/2; loose cells are counted with the number of steps they could gain.
template <int n>
CheckReport check_cdr_exact(const Frame<n>& frame, const Quant& q,
                            const std::function<std::int32_t(const Index<n>&)>& value,
                            const oracle::Oracle& exact, int ring = 1) {
  CheckReport r;
  for_each_cell<n>(frame, ring, [&](const Index<n>& p) {
    const std::int32_t u = value(p);
    const Vec<n> c = frame.centre_point(p);
    const oracle::Bracket d = exact.exact_distance(as_vector<n>(c));
    if (u != 0) {
      ++r.checked;
      const Interval rad = q.rad(u);
      const bool ok = u > 0 ? d.lo >= rad.hi : d.hi <= -rad.hi;
      const bool bad = u > 0 ? d.hi < rad.lo : d.lo > -rad.lo;
      if (bad) {
        char buf[160];
        std::snprintf(buf, sizeof buf, ": distance [%.17g, %.17g] but rad(u) = %.17g", d.lo, d.hi,
                      rad.lo);
        r.violation(cell_text<n>(p, c, u) + buf);
      } else if (!ok) {
        ++r.undecided;
      }
    }
    // Tightness: could |u| grow by one step and stay valid? It could if the sign is certain
    // and |d| ≥ rad(|u| + 1) = γ(|u| + ½) certainly.
    const bool sign_known = u > 0 ? d.lo > 0 : u < 0 ? d.hi < 0 : (d.lo > 0 || d.hi < 0);
    if (std::abs(u) < q.m && sign_known) {
      const double magnitude = d.lo > 0 ? d.lo : -d.hi;  // a lower bound of |d|
      if (magnitude >= q.rad(std::abs(u) + 1).hi) {
        ++r.loose;
        const double best = std::fmin(std::floor(magnitude / q.gamma + 0.5), q.m);
        ++r.lost_steps[static_cast<std::int64_t>(best) - std::abs(u)];
      }
    }
  });
  return r;
}

/// SPEC §3.1 validity of a CDR against a weak (CSG) shape, with the brute-force refuter: the
/// claimed ball's centre and distance, and membership at points inside the ball (refutes_ball).
template <int n>
CheckReport check_cdr_weak(const Frame<n>& frame, const Quant& q,
                           const std::function<std::int32_t(const Index<n>&)>& value,
                           const oracle::BoundarySampler& boundary, int ring = 1) {
  CheckReport r;
  for_each_cell<n>(frame, ring, [&](const Index<n>& p) {
    const std::int32_t u = value(p);
    if (u == 0) return;
    ++r.checked;
    const Vec<n> c = frame.centre_point(p);
    if (boundary.refutes_ball(as_vector<n>(c), u > 0 ? 1 : -1, q.rad(u).lo)) {
      r.violation(cell_text<n>(p, c, u) + ": refuted by the boundary sampler (boundary within " +
                  std::to_string(boundary.upper_distance(as_vector<n>(c))) + ")");
    }
  });
  return r;
}

/// SPEC §3 / seed Alg 9: a TIR cell of −1 (+1) claims the closed cell inside (outside). With the
/// exact distance: a cell whose centre is farther than its half-diagonal from the boundary, on
/// the claimed side, holds; any other is checked on the lattice of k points per axis over the
/// closed cell (k = 5 in 1-D and 2-D, 3 above: corners, centre, and points of every face and
/// edge — issue 18: corners and centre alone miss a convex part bulging into a face), and at the
/// nearest boundary points of the centre and the face centres (a step along the oracle's
/// gradient), clamped into the cell. A weak shape: membership at the corners, the centre and 8
/// random points, and the inscribed ball with the refuter.
template <int n>
CheckReport check_tir(const Frame<n>& frame,
                      const std::function<std::int32_t(const Index<n>&)>& value,
                      const oracle::Oracle& shape, const oracle::BoundarySampler* boundary,
                      std::mt19937_64& rng, int ring = 1) {
  CheckReport r;
  const bool exact = shape.has_exact_distance();
  const double half_diagonal = 0.5 * frame.sigma * std::sqrt(static_cast<double>(n));
  const int k = n <= 2 ? 5 : 3;
  for_each_cell<n>(frame, ring, [&](const Index<n>& p) {
    const std::int32_t t = value(p);
    if (t == 0) return;
    ++r.checked;
    const IBox<n> box = frame.cell_box(p);
    const auto wrong = [&](const Vec<n>& v) {
      if (!exact) return shape.membership(as_vector<n>(v)) == -t;
      const oracle::Bracket d = shape.exact_distance(as_vector<n>(v));
      return t < 0 ? d.lo >= 0 : d.hi <= 0;
    };
    const auto fail = [&] {
      r.violation(cell_text<n>(p, frame.centre_point(p), t) +
                  ": a point of the cell is on the wrong side");
    };
    std::vector<Vec<n>> points;
    if (exact) {
      const Vec<n> c = frame.centre_point(p);
      const oracle::Bracket dc = shape.exact_distance(as_vector<n>(c));
      const bool far =
          t > 0 ? dc.lo > half_diagonal * (1 + 1e-9) : dc.hi < -half_diagonal * (1 + 1e-9);
      if (far) return;  // the whole closed cell lies within |d(c)| of c, on the claimed side
      int count = 1;
      for (int i = 0; i < n; ++i) count *= k;
      for (int j = 0; j < count; ++j) {
        Vec<n> v;
        for (int i = 0, rest = j; i < n; ++i, rest /= k) {
          const double f = static_cast<double>(rest % k) / (k - 1);
          v[i] = rest % k == k - 1 ? box[i].hi : box[i].lo + f * (box[i].hi - box[i].lo);
        }
        points.push_back(v);
      }
      // Nearest boundary points, from the centre and every face centre: v − d(v)·∇d(v), a
      // little beyond, clamped into the cell.
      std::vector<Vec<n>> from{c};
      for (int i = 0; i < n; ++i) {
        Vec<n> lo = c, hi = c;
        lo[i] = box[i].lo;
        hi[i] = box[i].hi;
        from.push_back(lo);
        from.push_back(hi);
      }
      const double eps = 1e-7 * frame.sigma;
      for (const Vec<n>& v : from) {
        const double d = shape.approx_distance(as_vector<n>(v));
        Vec<n> g;
        double len = 0;
        for (int i = 0; i < n; ++i) {
          Vec<n> a = v, b = v;
          a[i] += eps;
          b[i] -= eps;
          g[i] = (shape.approx_distance(as_vector<n>(a)) - shape.approx_distance(as_vector<n>(b))) /
                 (2 * eps);
          len += g[i] * g[i];
        }
        len = std::sqrt(len);
        if (!(len > 0) || !std::isfinite(d)) continue;
        Vec<n> foot;
        for (int i = 0; i < n; ++i) {
          const double x = v[i] - g[i] / len * (d + (d > 0 ? 1 : -1) * 1e-9 * frame.sigma);
          foot[i] = std::clamp(x, box[i].lo, box[i].hi);
        }
        points.push_back(foot);
      }
    } else {
      for (int corner = 0; corner < (1 << n); ++corner) {
        Vec<n> v;
        for (int i = 0; i < n; ++i) v[i] = (corner >> i & 1) ? box[i].hi : box[i].lo;
        points.push_back(v);
      }
      points.push_back(frame.centre_point(p));
      for (int j = 0; j < 8; ++j) {
        Vec<n> v;
        for (int i = 0; i < n; ++i)
          v[i] = std::uniform_real_distribution<double>(box[i].lo, box[i].hi)(rng);
        points.push_back(v);
      }
    }
    for (const Vec<n>& v : points) {
      if (wrong(v)) {
        fail();
        return;
      }
    }
    if (boundary && boundary->refutes(as_vector<n>(frame.centre_point(p)), t,
                                      0.5 * frame.sigma * (1 - 1e-12))) {
      r.violation(cell_text<n>(p, frame.centre_point(p), t) + ": the boundary crosses the cell");
    }
  });
  return r;
}

/// Issue 18, item 10: how many cells of the frame (no ring) have a centre whose exact signed
/// distance is exactly a multiple of `unit` (0 included) — for dyadic scenes, a count that shows
/// the boundaries really lie on the grid (through centres, on faces, on quantisation thresholds).
template <int n>
std::size_t count_on_grid(const Frame<n>& frame, const oracle::Oracle& exact, double unit) {
  std::size_t count = 0;
  for_each_cell<n>(frame, 0, [&](const Index<n>& p) {
    const oracle::Bracket d = exact.exact_distance(as_vector<n>(frame.centre_point(p)));
    if (d.lo != d.hi) return;
    const double steps = std::fabs(d.lo) / unit;
    count += steps == std::floor(steps) ? 1 : 0;
  });
  return count;
}

/// seed Alg 8: B = 1 iff h̃(ċ).hi ≤ 0. Against an exact shape: B = 1 ⇒ d(ċ) ≤ 0, and, for a shape
/// without tolerances (`zero_too`), B = 0 ⇒ d(ċ) > −1e-9 (B = 0 deep inside would mean a badly
/// loose interval; with tolerances B = 0 only says some member may have the centre outside).
template <int n>
CheckReport check_bir_exact(const Frame<n>& frame,
                            const std::function<std::int32_t(const Index<n>&)>& value,
                            const oracle::Oracle& exact, int ring = 1, bool zero_too = true) {
  CheckReport r;
  for_each_cell<n>(frame, ring, [&](const Index<n>& p) {
    const std::int32_t b = value(p);
    ++r.checked;
    const Vec<n> c = frame.centre_point(p);
    const oracle::Bracket d = exact.exact_distance(as_vector<n>(c));
    if (b == 1 ? d.lo > 0 : zero_too && d.hi < -1e-9)
      r.violation(cell_text<n>(p, c, b) + ": wrong side");
  });
  return r;
}

}  // namespace cedar::test
