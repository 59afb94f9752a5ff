// Issue 14, SPEC §3.2: the reverse side of a mesh's certificate, ε′ — every point of ∂A within ε′
// of the mesh M, for every shape A the CDR is correct for. Proof: docs/mesh_bound.md "The reverse
// side ε′".
//
// The argument: M closed (every directed edge matched by its reverse), so its winding number w is
// an integer, constant on each component of ℝ³ ∖ M. Two points c, c′ with w(c) ≠ w(c′) are joined
// by a segment that meets M (else w would be constant along it), and the closed ball
// B(x, max(‖x − c‖, ‖x − c′‖)), convex, holds that segment: d(x, M) ≤ max(‖x − c‖, ‖x − c′‖) for
// every point x. ∂A lies in the uncertain region (no certified ball), which lies in the union of
// the domain's cell boxes not covered by a single ball (the surround cells' boxes are covered by
// their own balls, checked below). Over a box B, max(‖p − c‖, ‖p − c′‖) is convex in p, so its
// maximum over B is at a corner, at most far(B, c) ∨ far(B, c′) with far(B, c) the distance from c
// to B's farthest corner. So ε′ = max over the uncovered boxes (subdivided, covered pieces
// dropped) of the best such pair of nearby centres (box_bound).
//
// The centres c are the rounded cell centres (doubles), their winding numbers computed exactly
// (mesh_import's exact crossing predicates along +x rows, round-to-nearest); distances are rounded
// up inside one RoundingScope(upward); box enclosures are outward. No step depends on how the mesh
// was made (plain or adaptive), only on it being closed. (A centre on M gets 0 from the ray count;
// that is still sound: the segment from it meets M at the centre itself.)

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "cedar/detail/frame_upward.hpp"
#include "cedar/detail/interval_upward.hpp"
#include "cedar/mesh_bound.hpp"
#include "cedar/mesh_import.hpp"
#include "core/parallel.hpp"
#include "mesh_import/bvh.hpp"
#include "mesh_import/winding_number.hpp"

namespace cedar {

namespace {

using V3 = Vec<3>;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Subdivision depth of an uncovered cell box (up to 8^k pieces): covered pieces are dropped.
constexpr int kDepth = 2;
/// Balls looked at to cover the pieces of a cell: those of the cells within this many cells.
constexpr int kCoverReach = 2;
/// The centres' search grows 1, 2, … up to this many cells around a cell before giving up.
constexpr int kMaxCentreReach = 4;

/// Cells ordered by (z, y, x): the rows along x are contiguous.
bool row_less(const Index<3>& a, const Index<3>& b) {
  for (int i = 2; i >= 0; --i)
    if (a[i] != b[i]) return a[i] < b[i];
  return false;
}

/// Classified centres, sorted by row_less.
struct Centres {
  std::vector<Index<3>> cell;
  std::vector<V3> point;
  std::vector<std::int32_t> winding;
  // The rows (runs of equal (y, z)) and the triangles binned to each (classify).
  std::int64_t jlo = 0, klo = 0, nj = 0, nk = 0;
  std::vector<std::int32_t> table;  // (k − klo)·nj + (j − jlo) → row, or −1
  std::vector<std::uint32_t> bin_start, bins;
  /// The triangles binned to the row of cell q (empty when q's row holds no centre).
  std::span<const std::uint32_t> row_triangles(const Index<3>& q) const {
    if (q[1] < jlo || q[1] >= jlo + nj || q[2] < klo || q[2] >= klo + nk) return {};
    const std::int32_t r = table[static_cast<std::size_t>((q[2] - klo) * nj + (q[1] - jlo))];
    if (r < 0) return {};
    const auto rs = static_cast<std::size_t>(r);
    return std::span<const std::uint32_t>(bins.data() + bin_start[rs],
                                          bin_start[rs + 1] - bin_start[rs]);
  }
  /// Index of cell q, or −1.
  std::int64_t find(const Index<3>& q) const {
    const auto it = std::lower_bound(cell.begin(), cell.end(), q, row_less);
    if (it == cell.end() || !(*it == q)) return -1;
    return it - cell.begin();
  }
};

/// The exact winding numbers of M at the rounded centres of `cells` (sorted, unique), by rows
/// along +x: the triangles a row can cross are binned by the rows their yz-boxes meet (with a row
/// to spare: crossing_sign rejects by the exact box anyway), then mesh_import's exact perturbed
/// crossing predicates decide each crossing and which centres it lies ahead of.
Centres classify(const Cdr<3>& cdr, const Mesh<3>& mesh, std::vector<Index<3>> cells,
                 const Exec& exec) {
  Centres out;
  out.cell = std::move(cells);
  const std::size_t count = out.cell.size();
  out.point.resize(count);
  out.winding.assign(count, 0);
  if (count == 0) return out;
  const Frame<3>& f = cdr.frame;
  // The rounded centres (the same doubles for the winding numbers and the distances alike).
  for (std::size_t k = 0; k < count; ++k) out.point[k] = f.centre_point(out.cell[k]);
  // Rows: runs of equal (y, z).
  std::vector<std::size_t> row_start;
  for (std::size_t k = 0; k < count; ++k) {
    if (k == 0 || out.cell[k][1] != out.cell[k - 1][1] || out.cell[k][2] != out.cell[k - 1][2])
      row_start.push_back(k);
  }
  row_start.push_back(count);
  const std::size_t rows = row_start.size() - 1;
  // A dense table of the rows' (j, k) over their bounding rectangle.
  std::int64_t jlo = out.cell[0][1], jhi = jlo, klo = out.cell[0][2], khi = klo;  // NOLINT
  for (std::size_t r = 0; r < rows; ++r) {
    const Index<3>& q = out.cell[row_start[r]];
    jlo = std::min(jlo, q[1]);
    jhi = std::max(jhi, q[1]);
    klo = std::min(klo, q[2]);
    khi = std::max(khi, q[2]);
  }
  const std::int64_t nj = jhi - jlo + 1, nk = khi - klo + 1;
  out.jlo = jlo;
  out.klo = klo;
  out.nj = nj;
  out.nk = nk;
  std::vector<std::int32_t>& table = out.table;
  table.assign(static_cast<std::size_t>(nj * nk), -1);
  for (std::size_t r = 0; r < rows; ++r) {
    const Index<3>& q = out.cell[row_start[r]];
    table[static_cast<std::size_t>((q[2] - klo) * nj + (q[1] - jlo))] =
        static_cast<std::int32_t>(r);
  }
  // Bin the triangles (two passes: count, fill), in triangle order.
  const auto span_of = [&](double lo, double hi, int axis, std::int64_t base, std::int64_t n,
                           std::int64_t& a, std::int64_t& b) {
    const double x = std::floor((lo - f.origin[axis]) / f.sigma - 0.5) - 1.0;
    const double y = std::ceil((hi - f.origin[axis]) / f.sigma - 0.5) + 1.0;
    const double first = std::max(x, static_cast<double>(base));
    const double last = std::min(y, static_cast<double>(base + n - 1));
    if (!(first <= last)) return false;
    a = static_cast<std::int64_t>(first);
    b = static_cast<std::int64_t>(last);
    return true;
  };
  std::vector<std::uint32_t>& bin_start = out.bin_start;
  std::vector<std::uint32_t>& bins = out.bins;
  bin_start.assign(rows + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint32_t> fill;
    if (pass == 1) {
      for (std::size_t r = 0; r < rows; ++r) bin_start[r + 1] += bin_start[r];
      bins.resize(bin_start[rows]);
      fill.assign(bin_start.begin(), bin_start.end() - 1);
    }
    for (std::size_t t = 0; t < mesh.simplices.size(); ++t) {
      const auto& s = mesh.simplices[t];
      double lo[3], hi[3];
      for (int i = 0; i < 3; ++i) lo[i] = hi[i] = mesh.vertices[s[0]][i];
      for (int v = 1; v < 3; ++v)
        for (int i = 0; i < 3; ++i) {
          lo[i] = std::min(lo[i], mesh.vertices[s[static_cast<std::size_t>(v)]][i]);
          hi[i] = std::max(hi[i], mesh.vertices[s[static_cast<std::size_t>(v)]][i]);
        }
      std::int64_t j0, j1, k0, k1;
      if (!span_of(lo[1], hi[1], 1, jlo, nj, j0, j1) || !span_of(lo[2], hi[2], 2, klo, nk, k0, k1))
        continue;
      for (std::int64_t k = k0; k <= k1; ++k)
        for (std::int64_t j = j0; j <= j1; ++j) {
          const std::int32_t r = table[static_cast<std::size_t>((k - klo) * nj + (j - jlo))];
          if (r < 0) continue;
          if (pass == 0) {
            ++bin_start[static_cast<std::size_t>(r) + 1];
          } else {
            bins[fill[static_cast<std::size_t>(r)]++] = static_cast<std::uint32_t>(t);
          }
        }
    }
  }
  Exec quiet = exec;
  quiet.progress = nullptr;
  detail::parallel_chunks_in_arena(static_cast<std::int64_t>(rows), quiet, [&](std::int64_t rr) {
    const auto r = static_cast<std::size_t>(rr);
    const std::size_t first = row_start[r], last = row_start[r + 1], n = last - first;
    const double y = out.point[first][1], z = out.point[first][2];
    std::vector<std::int32_t> diff(n + 1, 0);
    mesh_import::Triangle tri;
    for (std::uint32_t b = bin_start[r]; b < bin_start[r + 1]; ++b) {
      const auto& s = mesh.simplices[bins[b]];
      for (std::size_t v = 0; v < 3; ++v) tri.v[v] = mesh.vertices[s[v]];
      tri.lo = tri.hi = tri.v[0];
      for (int v = 1; v < 3; ++v)
        for (int i = 0; i < 3; ++i) {
          tri.lo[i] = std::min(tri.lo[i], tri.v[static_cast<std::size_t>(v)][i]);
          tri.hi[i] = std::max(tri.hi[i], tri.v[static_cast<std::size_t>(v)][i]);
        }
      const int o = mesh_import::crossing_sign(tri, y, z);
      if (o == 0) continue;
      // crossing_ahead is true for a prefix of the row's points (ordered along +x).
      std::size_t lo = 0, hi = n;
      while (lo < hi) {
        const std::size_t mid = (lo + hi) / 2;
        if (mesh_import::crossing_ahead(tri, o, out.point[first + mid])) {
          lo = mid + 1;
        } else {
          hi = mid;
        }
      }
      diff[lo] += o;
    }
    std::int32_t w = 0;
    for (std::size_t k = n; k-- > 0;) {
      w += diff[k + 1];
      out.winding[first + k] = w;
    }
  });
  return out;
}

/// Upper bound of the distance from point p to the farthest point of box [lo, hi] (upward scope).
CEDAR_KERNEL double far_up(const double (&lo)[3], const double (&hi)[3], const V3& p) noexcept {
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    const double d = std::max(p[i] - lo[i], hi[i] - p[i]);
    s += d * d;
  }
  return upward::sqrt_up(s);
}

/// Its square, rounded up (no square root: compare squares, take the root of the winner).
CEDAR_KERNEL double far2_up(const double (&lo)[3], const double (&hi)[3], const V3& p) noexcept {
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    const double d = std::max(p[i] - lo[i], hi[i] - p[i]);
    s += d * d;
  }
  return s;
}

/// The square of the same from a centre known only by its enclosure c, rounded up.
CEDAR_KERNEL double far2_up(const double (&lo)[3], const double (&hi)[3],
                            const IBox<3>& c) noexcept {
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    const double d = std::max(c[i].hi - lo[i], hi[i] - c[i].lo);
    s += d * d;
  }
  return s;
}

/// Upper bound of d(p, T) for the closed triangle T = abc (upward scope): the distance to a
/// point q = a + s(b − a) + t(c − a) of T, s, t ≥ 0 and s + t ≤ 1 exactly, enclosed in intervals.
/// s, t approximate the closest point (plain arithmetic: steering only; any valid s, t is sound).
CEDAR_KERNEL double triangle_distance_up(const V3& p, const V3& a, const V3& b,
                                         const V3& c) noexcept {
  double e0[3], e1[3], ap[3];
  for (int i = 0; i < 3; ++i) {
    e0[i] = b[i] - a[i];
    e1[i] = c[i] - a[i];
    ap[i] = p[i] - a[i];
  }
  const auto dot = [](const double* x, const double* y) {
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
  };
  const double d00 = dot(e0, e0), d01 = dot(e0, e1), d11 = dot(e1, e1);
  const double d20 = dot(ap, e0), d21 = dot(ap, e1);
  const double den = d00 * d11 - d01 * d01;
  double s = -1, t = -1;
  if (den > 0) {
    s = (d11 * d20 - d01 * d21) / den;
    t = (d00 * d21 - d01 * d20) / den;
  }
  if (!(s >= 0 && t >= 0 && s + t <= 1)) {
    // The nearest of the three edges' clamped projections (approximately).
    const auto clamp01 = [](double x) { return std::isfinite(x) ? std::clamp(x, 0.0, 1.0) : 0.0; };
    const double cand[3][2] = {{clamp01(d20 / d00), 0.0}, {0.0, clamp01(d21 / d11)}, {0.0, 0.0}};
    double e2[3], bp[3];
    for (int i = 0; i < 3; ++i) {
      e2[i] = c[i] - b[i];
      bp[i] = p[i] - b[i];
    }
    const double l = clamp01(dot(bp, e2) / dot(e2, e2));
    double best = kInf;
    const double options[4][2] = {
        {cand[0][0], cand[0][1]}, {cand[1][0], cand[1][1]}, {1.0 - l, l}, {0.0, 0.0}};
    for (const auto& o : options) {
      double d2 = 0;
      for (int i = 0; i < 3; ++i) {
        const double x = a[i] + o[0] * e0[i] + o[1] * e1[i] - p[i];
        d2 += x * x;
      }
      if (d2 < best) best = d2, s = o[0], t = o[1];
    }
  }
  // Make (s, t) valid exactly: s, t ∈ [0, 1], s + t ≤ 1 (in the upward scope −(s − 1) ≤ 1 − s).
  s = std::clamp(s, 0.0, 1.0);
  t = std::clamp(t, 0.0, 1.0);
  if (s + t > 1.0) t = std::max(0.0, -(s - 1.0));
  Interval q[3], pi[3];
  const Interval S = Interval::raw(s, s), T = Interval::raw(t, t);
  for (int i = 0; i < 3; ++i) {
    const Interval A = Interval::raw(a[i], a[i]);
    const Interval E0 = upward::sub(Interval::raw(b[i], b[i]), A);
    const Interval E1 = upward::sub(Interval::raw(c[i], c[i]), A);
    q[i] = upward::add(A, upward::add(upward::mul(S, E0), upward::mul(T, E1)));
    pi[i] = Interval::raw(p[i], p[i]);
  }
  return upward::distance(pi, q, 3).hi;
}

struct CoverBall {
  IBox<3> centre;
  double r2_lo;  // rad(u)² rounded down
};

/// A classified centre near a cell: its rounded point and M's winding number there.
struct Near {
  V3 point;
  std::int32_t winding;
};

/// What the bound of one cell reads: its box (outward enclosure), the balls that may cover parts
/// of it, the classified centres and the triangles near it.
struct Gathered {
  double lo[3], hi[3];
  std::vector<CoverBall> balls;
  std::vector<Near> near;
  std::vector<std::array<V3, 3>> triangles;  // in increasing order of `key`
  std::vector<double> key;                   // ≈ d(centre, T's box) ≤ d(centre, T) (steering)
  V3 centre;                                 // the box's middle
};

/// The bound of one leaf box B (upward scope), the smaller of two:
/// * pairs: with f(c) = far(B, c), min over pairs of different winding numbers of
///   max(f(c), f(c′)) is min{f(c) : w(c) ≠ w(c₁)} for c₁ a minimiser of f (one of any such pair
///   differs from w(c₁), and its f is at least that minimum);
/// * direct: d(x, M) ≤ d(m, T) + ‖x − m‖ for B's middle m and any triangle T of M.
/// +∞ when neither applies.
double leaf_bound(const double (&lo)[3], const double (&hi)[3], const Gathered& g) {
  double first = kInf;  // squares, rounded up: the root of the winner is taken at the end
  std::int32_t w1 = 0;
  for (const Near& c : g.near) {
    const double f = far2_up(lo, hi, c.point);
    if (f < first) first = f, w1 = c.winding;
  }
  double second = kInf;
  for (const Near& c : g.near)
    if (c.winding != w1) second = std::min(second, far2_up(lo, hi, c.point));
  second = upward::sqrt_up(second);
  V3 m;
  for (int i = 0; i < 3; ++i) m[i] = 0.5 * (lo[i] + hi[i]);
  // Triangles in increasing distance from the centre to their boxes: once that minus
  // ‖m − centre‖ (≈ a lower bound of d(m, T)) passes the best so far, the rest cannot do better
  // (approximately; leaving a triangle out only loosens the bound).
  double offset = 0;
  for (int i = 0; i < 3; ++i) offset += (m[i] - g.centre[i]) * (m[i] - g.centre[i]);
  offset = std::sqrt(offset) * (1 + 1e-9) + 1e-12;
  double direct = kInf;
  for (std::size_t k = 0; k < g.triangles.size() && g.key[k] - offset <= direct; ++k) {
    const auto& t = g.triangles[k];
    direct = std::min(direct, triangle_distance_up(m, t[0], t[1], t[2]));
  }
  direct = direct + far_up(lo, hi, m);  // rounded up
  return std::min(second, direct);
}

/// The bound over the part of box [lo, hi] covered by no single ball of g (upward scope): 0 when
/// one ball covers it all; else its leaf bound, and where that is above `enough` and depth
/// remains, the smaller of it and the largest of its eight halves' bounds (the halves cover the
/// box whatever the split point).
double box_bound(const double (&lo)[3], const double (&hi)[3], int depth, double enough,
                 const Gathered& g) {
  for (const CoverBall& b : g.balls)
    if (far2_up(lo, hi, b.centre) < b.r2_lo) return 0.0;  // inside one open ball: no ∂A there
  const double leaf = leaf_bound(lo, hi, g);
  if (depth == 0 || leaf <= enough) return leaf;
  double mid[3];
  for (int i = 0; i < 3; ++i) mid[i] = 0.5 * (lo[i] + hi[i]);
  double worst = 0;
  for (int child = 0; child < 8 && worst < leaf; ++child) {
    double clo[3], chi[3];
    for (int i = 0; i < 3; ++i) {
      const bool upper = (child >> i) & 1;
      clo[i] = upper ? mid[i] : lo[i];
      chi[i] = upper ? hi[i] : mid[i];
    }
    worst = std::max(worst, box_bound(clo, chi, depth - 1, enough, g));
  }
  return std::min(leaf, worst);
}

}  // namespace

std::optional<double> hausdorff_bound_reverse(const Cdr<3>& cdr, const Mesh<3>& mesh,
                                              const Exec& exec) {
  detail::check_mesh_for_bound(mesh);
  // A 2-cycle (every directed edge matched, with multiplicity, vertices by coordinates: the
  // closed check of mesh import): its winding number is an integer constant off M.
  if (mesh.simplices.empty() || unmatched_edges(mesh).count != 0) return std::nullopt;
  const Frame<3>& f = cdr.frame;
  // Rows are found by (coordinate − origin)/σ in plain arithmetic with a row to spare: safe while
  // that quotient is below 2⁴⁰ in magnitude (its error is then below 2⁻¹² of a row). A mesh
  // reaching farther is not bounded (null) rather than risk a missed crossing.
  for (const auto& t : mesh.simplices)
    for (const auto v : t)
      for (int i = 0; i < 3; ++i)
        if (!(std::fabs((mesh.vertices[v][i] - f.origin[i]) / f.sigma) <= 1099511627776.0))
          return std::nullopt;
  const Quant& quant = cdr.quant;
  // k0: the smallest |u| whose ball certainly covers its own cell box, γ(|u| − ½) > (√3/2)σ
  // (exact geometry: the farthest point of a cell box from its centre is a corner).
  std::int32_t k0 = 0;
  {
    RoundingScope scope(RoundingScope::Mode::upward);
    const double half_diag2 = upward::mul_up(upward::mul_up(f.sigma, f.sigma), 0.75);
    for (std::int32_t k = 1; k <= quant.m; ++k) {
      const double r = upward::mul_down(quant.gamma, static_cast<double>(k) - 0.5);
      if (upward::mul_down(r, r) > half_diag2) {
        k0 = k;
        break;
      }
    }
  }
  // The surround's cells (value ±m) must be covered, or the uncertain region is unbounded.
  if (k0 == 0) return std::nullopt;

  // Pass 1: the cells of the domain not covered by one ball of the 3×3×3 cells around them, by
  // tiles (those uniform at a covering value skipped), in tile order.
  const Grid<3>& grid = cdr.grid;
  const Index<3> tiles = grid.tile_counts();
  const std::int64_t tile_count = grid.tile_count();
  std::vector<std::vector<Index<3>>> per_tile(static_cast<std::size_t>(tile_count));
  Exec quiet = exec;
  quiet.progress = nullptr;
  detail::parallel_chunks_in_arena(tile_count, quiet, [&](std::int64_t ti) {
    Index<3> t;
    t[0] = ti % tiles[0];
    t[1] = (ti / tiles[0]) % tiles[1];
    t[2] = ti / (tiles[0] * tiles[1]);
    if (grid.tile_uniform(t) && std::abs(grid.tile_value(t)) >= k0) return;
    std::vector<std::int32_t> values(static_cast<std::size_t>(Grid<3>::kTileCells));
    grid.read_tile(t, values);
    RoundingScope scope(RoundingScope::Mode::upward);
    auto& found = per_tile[static_cast<std::size_t>(ti)];
    for (int c = 0; c < Grid<3>::kTileCells; ++c) {
      Index<3> q;
      q[0] = t[0] * 8 + (c & 7);
      q[1] = t[1] * 8 + ((c >> 3) & 7);
      q[2] = t[2] * 8 + (c >> 6);
      if (!f.contains(q)) continue;
      if (std::abs(values[static_cast<std::size_t>(c)]) >= k0) continue;
      const IBox<3> box = upward::cell_box<3>(f, q);
      const double lo[3] = {box[0].lo, box[1].lo, box[2].lo};
      const double hi[3] = {box[0].hi, box[1].hi, box[2].hi};
      bool covered = false;
      Index<3> r;
      for (r[2] = q[2] - 1; r[2] <= q[2] + 1 && !covered; ++r[2])
        for (r[1] = q[1] - 1; r[1] <= q[1] + 1 && !covered; ++r[1])
          for (r[0] = q[0] - 1; r[0] <= q[0] + 1 && !covered; ++r[0]) {
            const std::int32_t u = cdr.value(r);
            if (u == 0) continue;
            const double r_lo = quant.rad(u).lo;
            if (far2_up(lo, hi, upward::centre<3>(f, r)) < upward::mul_down(r_lo, r_lo))
              covered = true;
          }
      if (!covered) found.push_back(q);
    }
  });
  std::vector<Index<3>> pending;
  for (const auto& v : per_tile) pending.insert(pending.end(), v.begin(), v.end());
  per_tile.clear();
  per_tile.shrink_to_fit();
  // No uncovered cell: both sides cannot be present (the open balls would split ℝ³), so the image
  // is all of one sign and ∂A is empty for every A: nothing to bound (reported as null).
  if (pending.empty()) return std::nullopt;

  // The triangles' boxes in floats (steering only: which triangles a cell looks at), read
  // without touching the vertices.
  std::vector<std::array<float, 6>> boxes(mesh.simplices.size());
  for (std::size_t t = 0; t < mesh.simplices.size(); ++t) {
    const auto& s = mesh.simplices[t];
    for (int i = 0; i < 3; ++i) {
      const double a = mesh.vertices[s[0]][i], b = mesh.vertices[s[1]][i],
                   c = mesh.vertices[s[2]][i];
      boxes[t][static_cast<std::size_t>(i)] = static_cast<float>(std::min({a, b, c}));
      boxes[t][static_cast<std::size_t>(3 + i)] = static_cast<float>(std::max({a, b, c}));
    }
  }

  double result = 0;
  for (int reach = 1; reach <= kMaxCentreReach && !pending.empty(); ++reach) {
    // The centres within `reach` of every pending cell, classified exactly.
    // (Gathered in pieces of 4 096 cells, each sorted and merged in: the neighbourhoods overlap
    // heavily, so the union is a few times the cells, not (2·reach + 1)³ times.)
    std::vector<Index<3>> wanted, piece, merged;
    for (std::size_t first = 0; first < pending.size(); first += 4096) {
      piece.clear();
      const std::size_t last = std::min(pending.size(), first + 4096);
      for (std::size_t k = first; k < last; ++k) {
        const Index<3>& q = pending[k];
        Index<3> r;
        for (r[2] = q[2] - reach; r[2] <= q[2] + reach; ++r[2])
          for (r[1] = q[1] - reach; r[1] <= q[1] + reach; ++r[1])
            for (r[0] = q[0] - reach; r[0] <= q[0] + reach; ++r[0]) piece.push_back(r);
      }
      std::sort(piece.begin(), piece.end(), row_less);
      piece.erase(std::unique(piece.begin(), piece.end()), piece.end());
      merged.clear();
      std::merge(wanted.begin(), wanted.end(), piece.begin(), piece.end(),
                 std::back_inserter(merged), row_less);
      merged.erase(std::unique(merged.begin(), merged.end()), merged.end());
      std::swap(wanted, merged);
    }
    const Centres centres = classify(cdr, mesh, std::move(wanted), exec);

    // Reads what cell q's bound needs (upward scope).
    const auto gather = [&](const Index<3>& q, Gathered& g) {
      g.balls.clear();
      g.near.clear();
      g.triangles.clear();
      g.key.clear();
      Index<3> r;
      for (r[2] = q[2] - reach; r[2] <= q[2] + reach; ++r[2])
        for (r[1] = q[1] - reach; r[1] <= q[1] + reach; ++r[1])
          for (r[0] = q[0] - reach; r[0] <= q[0] + reach; ++r[0]) {
            const std::int64_t c = centres.find(r);
            if (c < 0) continue;  // cannot happen: every one was classified
            const auto cs = static_cast<std::size_t>(c);
            g.near.push_back({centres.point[cs], centres.winding[cs]});
          }
      const IBox<3> box = upward::cell_box<3>(f, q);
      for (int i = 0; i < 3; ++i) {
        g.lo[i] = box[i].lo;
        g.hi[i] = box[i].hi;
      }
      for (r[2] = q[2] - kCoverReach; r[2] <= q[2] + kCoverReach; ++r[2])
        for (r[1] = q[1] - kCoverReach; r[1] <= q[1] + kCoverReach; ++r[1])
          for (r[0] = q[0] - kCoverReach; r[0] <= q[0] + kCoverReach; ++r[0]) {
            const std::int32_t u = cdr.value(r);
            if (u == 0) continue;
            const IBox<3> c = upward::centre<3>(f, r);
            const double r_lo = quant.rad(u).lo;
            // A ball that does not reach the box covers none of it (plain arithmetic with a wide
            // margin: leaving a ball out only loosens the bound).
            double d2 = 0;
            for (int i = 0; i < 3; ++i) {
              const double e = std::max({0.0, g.lo[i] - c[i].hi, c[i].lo - g.hi[i]});
              d2 += e * e;
            }
            if (d2 > r_lo * r_lo * (1 + 1e-6)) continue;
            g.balls.push_back({c, upward::mul_down(r_lo, r_lo)});
          }
      // The triangles binned to q's row whose x-extent comes within a cell of the box (any
      // subset of M gives an upper bound of d(·, M)).
      for (int i = 0; i < 3; ++i) g.centre[i] = 0.5 * (g.lo[i] + g.hi[i]);
      std::vector<std::pair<double, std::uint32_t>> keyed;
      const double near_enough = 0.75 * f.sigma;
      for (const std::uint32_t t : centres.row_triangles(q)) {
        const std::array<float, 6>& tb = boxes[t];
        double box_gap = 0, centre_gap = 0;
        for (int i = 0; i < 3; ++i) {
          const double tlo = tb[static_cast<std::size_t>(i)];
          const double thi = tb[static_cast<std::size_t>(3 + i)];
          const double e = std::max({0.0, tlo - g.hi[i], g.lo[i] - thi});
          box_gap = std::max(box_gap, e);
          const double d = std::max({0.0, tlo - g.centre[i], g.centre[i] - thi});
          centre_gap += d * d;
        }
        if (box_gap > near_enough) continue;  // far from the cell: nearer ones will do
        const auto& s = mesh.simplices[t];
        keyed.push_back({std::sqrt(centre_gap), static_cast<std::uint32_t>(g.triangles.size())});
        g.triangles.push_back({mesh.vertices[s[0]], mesh.vertices[s[1]], mesh.vertices[s[2]]});
      }
      std::sort(keyed.begin(), keyed.end());
      std::vector<std::array<V3, 3>> sorted(keyed.size());
      g.key.resize(keyed.size());
      for (std::size_t k = 0; k < keyed.size(); ++k) {
        sorted[k] = g.triangles[keyed[k].second];
        g.key[k] = keyed[k].first;
      }
      g.triangles = std::move(sorted);
    };
    // One cell's bound, subdivided where it is above `enough` (+∞: no pair and no triangle near
    // some uncovered piece of it at this reach).
    const auto cell_bound = [&](const Index<3>& q, double enough) {
      Gathered g;
      RoundingScope scope(RoundingScope::Mode::upward);
      gather(q, g);
      return box_bound(g.lo, g.hi, kDepth, enough, g);
    };
    // Let R* be the largest fully refined cell bound (enough = 0). First every 16th cell fully
    // refined: their largest S is ≤ R*. Then every cell with enough = max(S, the result so far):
    // a piece at or below that is not split further, so each cell's value is its fully refined
    // one or at most `enough` ≤ R*, and the maximum is exactly R* — one pass, the same for any
    // thread count (each cell's value depends on nothing but `enough`, fixed before the pass).
    const auto count = static_cast<std::int64_t>(pending.size());
    const std::int64_t samples = (count + 15) / 16;
    std::vector<double> values(pending.size());
    detail::parallel_chunks_in_arena(samples, quiet, [&](std::int64_t k) {
      values[static_cast<std::size_t>(16 * k)] =
          cell_bound(pending[static_cast<std::size_t>(16 * k)], 0.0);
    });
    double enough = result;
    for (std::int64_t k = 0; k < samples; ++k) {
      const double v = values[static_cast<std::size_t>(16 * k)];
      if (v != kInf) enough = std::max(enough, v);
    }
    detail::parallel_chunks_in_arena(count, quiet, [&](std::int64_t k) {
      if (k % 16 == 0) return;  // a sample: fully refined already
      values[static_cast<std::size_t>(k)] =
          cell_bound(pending[static_cast<std::size_t>(k)], enough);
    });
    std::vector<Index<3>> next;
    for (std::size_t k = 0; k < pending.size(); ++k) {
      if (values[k] == kInf) {
        next.push_back(pending[k]);  // an uncovered piece with no candidate: look farther
      } else {
        result = std::max(result, values[k]);
      }
    }
    pending = std::move(next);
  }
  if (!pending.empty()) return std::nullopt;  // a cell with no centre of one side near it
  return result;
}

}  // namespace cedar
