// docs/mesh_import.md "Scan conversion" (see scan_convert.hpp).
//
// Values. For a cell with box B (the centre's enclosure; the closed cell box for a TIR) the value
// is decided by V(B) = min(cap, min over the triangles t with gap²(B, box t) ≤ reach² of
// max(ℓ_t(B), √gap²(B, box t))), where ℓ_t is point_triangle_lower_bound and gap² the certified
// box gap (both rounded outward): a minimum of certified lower bounds of d(B, t), so a certified
// lower bound of d(B, S) when it is below cap. Every term is computed the same way here and in the
// hierarchical path, and a minimum does not depend on the order of its terms: both paths give the
// same V, so the same values. The triangles farther than reach are left out by both (a term of
// theirs is ≥ reach ≥ cap); here each triangle visits only the cells of its box grown by reach
// and one cell, and of those, per row, the run that a plain-double test puts within reach plus a
// margin of the triangle's prism (its plane slab and the three half-spaces beyond its edges):
// the margin is many orders above the rounding of that test, so a cell left out is certainly
// farther than reach and its term could not lower V below cap.
//
// Signs. The winding number of a centre q is the sum of the signs of the crossings of the
// perturbed +x ray from q (winding_number.hpp). Per chunk and row of centres, every crossing that
// lies ahead of the chunk's first centre and not ahead of the next chunk's first centre is found
// (the triangles whose boxes meet that slab of the row), and placed among the row's centres by
// exact orient3 tests (a bisection: "ahead" holds for a prefix of the centres). A column of chunks
// is computed from its +x end down, carrying per row the winding number at the first centre of the
// chunk just done: w(q_k) = carried + the signs of this chunk's crossings ahead of q_k. The same
// exact w as the hierarchical path, which casts a ray per tile row.

#include "mesh_import/scan_convert.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "core/parallel.hpp"
#include "core/quantize.hpp"
#include "core/rasterize.hpp"
#include "mesh_import/point_triangle_distance.hpp"
#include "mesh_import/winding_number.hpp"

namespace cedar::mesh_import {
namespace {

using G = Grid<3>;
using Kind = ScanSetup::Kind;
constexpr int kSide = G::kChunkSide;
constexpr int kTile = G::kTileSide;
constexpr int kTileCells = G::kTileCells;
constexpr int kTilesPerSide = kSide / kTile;
constexpr int kTiles = kTilesPerSide * kTilesPerSide * kTilesPerSide;
constexpr int kRows = kSide * kSide;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A crossing of row `row` (chunk-relative y + kSide·z) ahead of the chunk's centres 0 … l − 1 and
// not ahead of the others.
struct Event {
  std::int32_t row, l, sign;
};

// The half-spaces g·p − c ≤ r that bound the points within r of a triangle: its plane slab (both
// sides) and, beyond each edge, the plane through the edge perpendicular to the triangle. Plain
// doubles: used only to enumerate cells, with a margin (see the file comment).
struct Prism {
  bool valid = false;
  std::array<std::array<double, 3>, 5> g{};
  std::array<double, 5> c{};
  std::array<double, 5> inverse{};  // 1 / g[k][0] (when |g[k][0]| ≥ 10⁻⁹)
};

// `slack`: the largest error allowed in a half-space's value at points within `span` of the
// triangle. The directions are computed from differences of coordinates, each off by at most
// ~1e-16·C (C the largest coordinate); a direction from vectors of length L is then off by about
// 1e-16·C/L, and a value at distance span by that times span. A triangle for which a generous
// multiple of this exceeds the slack (a sliver, or a tiny triangle far from the origin) gets no
// prism: every cell of its grown box is evaluated.
Prism prism_of(const Triangle& t, double span, double slack) {
  Prism p;
  if (t.collinear || !t.nondegenerate) return p;
  double big = 0.0;
  for (const Vec<3>& v : t.v)
    for (int i = 0; i < 3; ++i) big = std::max(big, std::abs(v[i]));
  const double error = 1e-13 * big * span;  // ≥ 1000 × the estimate above, per unit of 1/L
  const auto sub = [](const Vec<3>& a, const Vec<3>& b) {
    return std::array<double, 3>{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  };
  const auto cross = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return std::array<double, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                                 a[0] * b[1] - a[1] * b[0]};
  };
  const auto dot = [](const std::array<double, 3>& a, const auto& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  const auto unit = [&](std::array<double, 3>& a) {
    const double l = std::sqrt(dot(a, a));
    if (!(l > 0.0) || !std::isfinite(l)) return false;
    for (double& x : a) x /= l;
    return true;
  };
  const std::array<double, 3> e0 = sub(t.v[1], t.v[0]), e1 = sub(t.v[2], t.v[0]);
  std::array<double, 3> n = cross(e0, e1);
  const double l0 = std::sqrt(dot(e0, e0)), l1 = std::sqrt(dot(e1, e1));
  const double ln = std::sqrt(dot(n, n));
  if (!(ln > 0.0) || error * (l0 + l1) > slack * ln) return p;
  if (!unit(n)) return p;
  p.g[0] = n;
  p.c[0] = dot(n, t.v[0]);
  p.g[1] = {-n[0], -n[1], -n[2]};
  p.c[1] = -p.c[0];
  for (int k = 0; k < 3; ++k) {
    const Vec<3>& u = t.v[static_cast<std::size_t>(k)];
    const Vec<3>& w = t.v[static_cast<std::size_t>((k + 1) % 3)];
    const Vec<3>& o = t.v[static_cast<std::size_t>((k + 2) % 3)];
    const std::array<double, 3> e = sub(w, u);
    const double le = std::sqrt(dot(e, e));
    if (!(le > 0.0) || error > slack * le) return p;
    std::array<double, 3> m = cross(e, n);
    if (!unit(m)) return p;
    if (dot(m, sub(o, u)) > 0.0) m = {-m[0], -m[1], -m[2]};
    p.g[static_cast<std::size_t>(k + 2)] = m;
    p.c[static_cast<std::size_t>(k + 2)] = dot(m, u);
  }
  for (std::size_t k = 0; k < 5; ++k)
    if (std::abs(p.g[k][0]) >= 1e-9) p.inverse[k] = 1.0 / p.g[k][0];
  p.valid = true;
  return p;
}

// The x interval [xl, xh] of the row (·, y, z) inside the prism grown by r, within [x0, x1];
// false when empty.
bool prism_run(const Prism& p, double y, double z, double r, double x0, double x1, double& xl,
               double& xh) {
  xl = x0;
  xh = x1;
  for (std::size_t k = 0; k < 5; ++k) {
    const double a = p.g[k][0];
    const double b = p.g[k][1] * y + p.g[k][2] * z - p.c[k];
    if (std::abs(a) < 1e-9) {
      if (b + std::min(a * x0, a * x1) > r) return false;
      continue;
    }
    const double bound = (r - b) * p.inverse[k];
    if (a > 0.0)
      xh = std::min(xh, bound);
    else
      xl = std::max(xl, bound);
  }
  return xl <= xh;
}

class Scanner {
 public:
  Scanner(const Mesh<3>& mesh, const Frame<3>& frame, const ScanSetup& setup,
          const ConvertOptions& options)
      : mesh_(mesh), frame_(frame), s_(setup), options_(options) {
    // Enumeration margins (see the file comment): a quarter cell plus far more than the
    // rounding of prism_run; a TIR's boxes are whole cells (half diagonal √3/2 σ), and a cell
    // more leaves room for the looser enclosures of wide boxes.
    double scale = s_.reach;
    for (int i = 0; i < 3; ++i)
      scale = std::max({scale, std::abs(frame_.origin[i]),
                        std::abs(frame_.origin[i] + frame_.sigma * double(frame_.size[i]))});
    margin_ = 0.015625 * frame_.sigma + 1e-9 * scale;
    inverse_sigma_ = 1.0 / frame_.sigma;
    run_reach_ = s_.reach + margin_ + (s_.kind == Kind::tir ? 2.0 * frame_.sigma : 0.0);
    box_reach_ = run_reach_ + frame_.sigma;
    chunk_span_ = 2.0 * (kSide + 2) * frame_.sigma + 4.0 * box_reach_;
    bin_reach_ = box_reach_ + 2.0 * frame_.sigma;
  }

  Grid<3> run(int value_bytes, std::int32_t fill, MeshConvertStats& stats) {
    Grid<3> grid(frame_.size, value_bytes, fill);
    const Index<3> per = grid.chunk_counts();
    bin_columns(per);
    std::atomic<std::int64_t> blocks{0}, cells{0}, distances{0}, rays{0}, unproven{0};
    tbb::enumerable_thread_specific<std::unique_ptr<Column>> states;
    detail::parallel_chunks_in_arena(per[1] * per[2], options_.exec, [&](std::int64_t k) {
      // Each thread keeps its column state (a few MB at most) from column to column.
      std::unique_ptr<Column>& mine = states.local();
      if (!mine) mine = std::make_unique<Column>(grid, fill);
      Column& col = *mine;
      col.carried.assign(kRows, 0);
      col.count = Counters{};
      const std::int64_t cy = k % per[1], cz = k / per[1];
      column_triangles(col, k, per[0]);
      for (std::int64_t cx = per[0]; cx-- > 0;) {
        col.c = Index<3>{cx, cy, cz};
        col.last = cx == per[0] - 1;
        const std::int64_t linear = cx + per[0] * (cy + per[1] * cz);
        const bool wanted = !options_.chunk_filter || options_.chunk_filter(linear);
        chunk(grid, col, wanted);
      }
      blocks += col.count.blocks;
      cells += col.count.cells;
      distances += col.count.distances;
      rays += col.count.rays;
      unproven += col.count.unproven;
    });
    stats.block_tests += blocks;
    stats.cell_evaluations += cells;
    stats.distance_evaluations += distances;
    stats.rays += rays;
    stats.unproven_cells += unproven;
    return grid;
  }

  /// Bytes held besides the grid while run() works on one thread: the column lists and the
  /// largest column's triangles, enclosures and chunk lists (each thread holds one column).
  std::size_t transient_bytes(const Index<3>& per) {
    bin_columns(per);
    std::size_t largest = 0;
    for (std::size_t c = 0; c + 1 < column_start_.size(); ++c)
      largest = std::max<std::size_t>(largest, column_start_[c + 1] - column_start_[c]);
    const std::size_t enclosures =
        s_.kind == Kind::tir ? largest : 0;  // a closed CDR's few are not counted
    return column_start_.capacity() * sizeof(std::uint64_t) +
           column_list_.capacity() * sizeof(std::uint32_t) +
           largest * (sizeof(Triangle) + 2 * sizeof(std::uint32_t)) +
           enclosures * sizeof(Enclosure);
  }

 private:
  struct Counters {
    std::int64_t blocks = 0, cells = 0, distances = 0, rays = 0, unproven = 0;
  };

  // One column task's state (reused from chunk to chunk).
  struct Column {
    Column(const Grid<3>& g, std::int32_t fill_) : grid(g), fill(fill_) {
      carried.assign(kRows, 0);
      row_entry.assign(kRows, -1);
      tile_slot.fill(-1);
    }
    const Grid<3>& grid;
    std::int32_t fill;
    // The column's triangles (mesh order; made by make_triangle) and the kernel enclosures of
    // those that need them; per chunk of the column (CSR by cx), the local indices of those
    // whose box grown by bin_reach_ meets the chunk's x extent.
    std::vector<Triangle> tris;
    std::vector<Enclosure> enclosures;
    std::vector<std::uint32_t> chunk_start, chunk_list, next;
    Index<3> c{}, base{}, extent{};
    bool last = false;
    // Per axis, chunk-relative, as in mesh_to_image.cpp: the box of cells lo ≤ p < hi is
    // [low[lo], high[hi]]; point[k] a double inside the enclosure of centre k (point[0][extent]:
    // the next chunk's first centre).
    std::array<std::array<double, kSide + 1>, 3> low{}, high{}, point{};
    std::vector<std::uint32_t> near, crossing;
    std::vector<Event> events;
    // Winding numbers: at the first centre of the chunk last done, per row; the rows with
    // crossings in this chunk get kSide numbers in `winding` (row_entry: their offset / kSide).
    std::vector<std::int32_t> carried, row_entry, winding;
    std::vector<std::int32_t> rows_used;
    // Distance bounds: the tiles touched, kTileCells doubles each.
    std::array<std::int32_t, kTiles> tile_slot{};
    std::vector<std::int32_t> tiles_used;
    std::vector<double> bound;
    std::array<std::int32_t, kTileCells> values{};
    std::array<std::uint8_t, kTileCells> in_grid{};
    Counters count;
  };

  // The chunks [c0, c1] along axis i that the interval [lo, hi] grown by bin_reach_ meets, or
  // more: bin_reach_ exceeds by 2σ all a query of a chunk looks beyond its cells (the reach and
  // its margins; for the crossings, the half cell up to the next chunk's first centre), far more
  // than the rounding of these quotients (below 10⁻¹⁵ of the coordinates; margin_ holds 10⁻⁹ of
  // them). Round to nearest.
  void chunk_range(int i, double lo, double hi, std::int64_t chunks, int& c0, int& c1) const {
    const double width = double(kSide) * frame_.sigma;
    const double last = double(chunks - 1);
    c0 = static_cast<int>(
        std::floor(std::clamp((lo - bin_reach_ - frame_.origin[i]) / width, 0.0, last)));
    c1 = static_cast<int>(
        std::floor(std::clamp((hi + bin_reach_ - frame_.origin[i]) / width, 0.0, last)));
  }

  static void box_of(const Mesh<3>& mesh, const std::array<std::uint32_t, 3>& s, Vec<3>& lo,
                     Vec<3>& hi) {
    lo = hi = mesh.vertices[s[0]];
    for (std::size_t j = 1; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(lo[i], mesh.vertices[s[j]][i]);
        hi[i] = std::max(hi[i], mesh.vertices[s[j]][i]);
      }
  }

  // Every triangle into the columns of chunks its grown box meets in y and z (two passes: count,
  // then fill; mesh order within a column). Replaces the BVH's queries: a chunk's candidates are
  // its column's triangles whose grown box meets it in x, a superset of what its queries keep,
  // and the queries' exact tests then keep the same triangles.
  void bin_columns(const Index<3>& per) {
    const std::size_t columns = static_cast<std::size_t>(per[1] * per[2]);
    column_start_.assign(columns + 1, 0);
    const auto each = [&](auto&& add) {
      for (std::size_t k = 0; k < mesh_.simplices.size(); ++k) {
        Vec<3> lo, hi;
        box_of(mesh_, mesh_.simplices[k], lo, hi);
        int y0, y1, z0, z1;
        chunk_range(1, lo[1], hi[1], per[1], y0, y1);
        chunk_range(2, lo[2], hi[2], per[2], z0, z1);
        for (int z = z0; z <= z1; ++z)
          for (int y = y0; y <= y1; ++y)
            add(static_cast<std::size_t>(y + per[1] * z), static_cast<std::uint32_t>(k));
      }
    };
    each([&](std::size_t c, std::uint32_t) { ++column_start_[c + 1]; });
    for (std::size_t c = 0; c < columns; ++c) column_start_[c + 1] += column_start_[c];
    column_list_.assign(column_start_[columns], 0);
    std::vector<std::uint64_t> next(column_start_.begin(), column_start_.end() - 1);
    each([&](std::size_t c, std::uint32_t k) { column_list_[next[c]++] = k; });
  }

  // The column's triangles, and its chunks' lists (see Column).
  [[gnu::noinline]] void column_triangles(Column& col, std::int64_t column,
                                          std::int64_t chunks) const {
    col.tris.clear();
    col.enclosures.clear();
    const auto c = static_cast<std::size_t>(column);
    for (std::uint64_t j = column_start_[c]; j < column_start_[c + 1]; ++j) {
      Enclosure e;
      Triangle& t = col.tris.emplace_back(make_triangle(mesh_, column_list_[j], e));
      if (s_.kind == Kind::tir || (s_.kind == Kind::cdr && !t.planes)) {
        t.enclosure = static_cast<std::uint32_t>(col.enclosures.size());
        col.enclosures.push_back(e);
      }
    }
    col.chunk_start.assign(static_cast<std::size_t>(chunks) + 1, 0);
    const auto each = [&](auto&& add) {
      for (std::size_t k = 0; k < col.tris.size(); ++k) {
        int x0, x1;
        chunk_range(0, col.tris[k].lo[0], col.tris[k].hi[0], chunks, x0, x1);
        for (int x = x0; x <= x1; ++x)
          add(static_cast<std::size_t>(x), static_cast<std::uint32_t>(k));
      }
    };
    each([&](std::size_t x, std::uint32_t) { ++col.chunk_start[x + 1]; });
    for (std::size_t x = 0; x < static_cast<std::size_t>(chunks); ++x)
      col.chunk_start[x + 1] += col.chunk_start[x];
    col.chunk_list.assign(col.chunk_start.back(), 0);
    col.next.assign(col.chunk_start.begin(), col.chunk_start.end() - 1);
    each([&](std::size_t x, std::uint32_t k) { col.chunk_list[col.next[x]++] = k; });
  }

  // The candidates of the chunk col.c (local indices, increasing).
  static std::span<const std::uint32_t> chunk_candidates(const Column& col) {
    const auto x = static_cast<std::size_t>(col.c[0]);
    return std::span<const std::uint32_t>(col.chunk_list.data() + col.chunk_start[x],
                                          col.chunk_start[x + 1] - col.chunk_start[x]);
  }

  [[gnu::noinline]] void setup_edges(Column& col) const {
    const RoundingScope scope(RoundingScope::Mode::upward);
    for (int i = 0; i < 3; ++i) {
      const auto a = static_cast<std::size_t>(i);
      col.base[i] = col.c[i] * kSide;
      col.extent[i] = std::min<std::int64_t>(kSide, frame_.size[i] - col.base[i]);
      for (int k = 0; k <= col.extent[i]; ++k) {
        const std::int64_t q = col.base[i] + k;
        const auto [lo, hi] = s_.kind == Kind::tir ? detail::CellBoxes<3>{}.edges(frame_, i, q)
                                                   : detail::CentreBoxes<3>{}.edges(frame_, i, q);
        col.low[a][static_cast<std::size_t>(k)] = lo;
        col.high[a][static_cast<std::size_t>(k)] = hi;
        col.point[a][static_cast<std::size_t>(k)] =
            upward::affine(frame_.origin[i], frame_.sigma, static_cast<double>(q) + 0.5).lo;
      }
    }
  }

  // The triangles whose boxes come within reach of the chunk's box (certified, upward rounding).
  [[gnu::noinline]] void near_triangles(Column& col) const {
    const RoundingScope scope(RoundingScope::Mode::upward);
    Vec<3> lo, hi;
    for (std::size_t i = 0; i < 3; ++i) {
      lo[static_cast<int>(i)] = col.low[i][0];
      hi[static_cast<int>(i)] = col.high[i][static_cast<std::size_t>(col.extent[int(i)])];
    }
    const double reach2 = upward::mul_up(s_.reach, s_.reach);
    const auto near = [&](const Vec<3>& tlo, const Vec<3>& thi) {
      return box_gap_squared(lo, hi, tlo, thi) <= reach2;
    };
    col.near.clear();
    for (const std::uint32_t k : chunk_candidates(col))
      if (near(col.tris[k].lo, col.tris[k].hi)) col.near.push_back(k);
  }

  // The crossings of the chunk's rows (see the file comment), as events; then the winding numbers
  // of the rows that have any. Round to nearest (exact predicates).
  void crossings(Column& col) const {
    const auto& px = col.point[0];
    const auto& py = col.point[1];
    const auto& pz = col.point[2];
    const int e0 = static_cast<int>(col.extent[0]), e1 = static_cast<int>(col.extent[1]),
              e2 = static_cast<int>(col.extent[2]);
    const double xa = px[0], xnext = col.last ? kInf : px[static_cast<std::size_t>(e0)];
    const double ylo = py[0], yhi = py[static_cast<std::size_t>(e1 - 1)];
    const double zlo = pz[0], zhi = pz[static_cast<std::size_t>(e2 - 1)];
    const auto meets = [&](const Vec<3>& lo, const Vec<3>& hi) {
      return hi[0] >= xa && lo[0] <= xnext && lo[1] <= yhi && hi[1] >= ylo && lo[2] <= zhi &&
             hi[2] >= zlo;
    };
    const auto& tris = col.tris;
    col.crossing.clear();
    for (const std::uint32_t k : chunk_candidates(col))
      if (meets(tris[k].lo, tris[k].hi)) col.crossing.push_back(k);
    ++col.count.blocks;
    col.events.clear();
    for (const std::uint32_t k : col.crossing) {
      const Triangle& t = tris[k];
      const auto j0 =
          static_cast<int>(std::lower_bound(py.begin(), py.begin() + e1, t.lo[1]) - py.begin());
      const auto j1 =
          static_cast<int>(std::upper_bound(py.begin(), py.begin() + e1, t.hi[1]) - py.begin());
      const auto k0 =
          static_cast<int>(std::lower_bound(pz.begin(), pz.begin() + e2, t.lo[2]) - pz.begin());
      const auto k1 =
          static_cast<int>(std::upper_bound(pz.begin(), pz.begin() + e2, t.hi[2]) - pz.begin());
      for (int zk = k0; zk < k1; ++zk) {
        const double z = pz[static_cast<std::size_t>(zk)];
        for (int yj = j0; yj < j1; ++yj) {
          const double y = py[static_cast<std::size_t>(yj)];
          const int s = crossing_sign(t, y, z);
          if (s == 0) continue;
          if (!crossing_ahead(t, s, Vec<3>{xa, y, z})) continue;
          if (!col.last && crossing_ahead(t, s, Vec<3>{xnext, y, z})) continue;
          // The first centre the crossing is not ahead of (e0: none of this chunk's).
          int lo = 1, hi = e0;
          while (lo < hi) {
            const int mid = (lo + hi) / 2;
            if (crossing_ahead(t, s, Vec<3>{px[static_cast<std::size_t>(mid)], y, z}))
              lo = mid + 1;
            else
              hi = mid;
          }
          col.events.push_back(Event{yj + kSide * zk, lo, s});
        }
      }
    }
    std::sort(col.events.begin(), col.events.end(), [](const Event& a, const Event& b) {
      return a.row != b.row ? a.row < b.row : a.l < b.l;
    });
    col.winding.clear();
    col.rows_used.clear();
    std::array<std::int32_t, kSide + 1> diff;
    for (std::size_t a = 0; a < col.events.size();) {
      const std::int32_t row = col.events[a].row;
      diff.fill(0);
      for (; a < col.events.size() && col.events[a].row == row; ++a)
        diff[static_cast<std::size_t>(col.events[a].l)] += col.events[a].sign;
      const auto at = static_cast<std::int32_t>(col.winding.size() / kSide);
      col.row_entry[static_cast<std::size_t>(row)] = at;
      col.rows_used.push_back(row);
      col.winding.resize(col.winding.size() + kSide, 0);
      std::int32_t w = col.carried[static_cast<std::size_t>(row)];
      for (int x = kSide; x-- > 0;) {
        w += diff[static_cast<std::size_t>(x + 1)];
        col.winding[static_cast<std::size_t>(at * kSide + x)] = w;
      }
      ++col.count.rays;
    }
  }

  std::int32_t winding_at(const Column& col, int row, int x) const noexcept {
    const std::int32_t e = col.row_entry[static_cast<std::size_t>(row)];
    return e < 0 ? col.carried[static_cast<std::size_t>(row)]
                 : col.winding[static_cast<std::size_t>(e * kSide + x)];
  }

  std::int32_t far_value(bool inside) const noexcept {
    switch (s_.kind) {
      case Kind::cdr:
        return inside ? -s_.quant.m : s_.quant.m;
      case Kind::tir:
        return inside ? -1 : 1;
      case Kind::bir:
        return inside ? 1 : 0;
    }
    return 0;
  }

  // What a cell keeps of its least term ℓ so far: a limit L ≤ ℓ with the same value, so that a
  // term ≥ L cannot change the value and is skipped. CDR: magnitude(ℓ) = k ≥ 1 is kept by every
  // term ≥ γ(k − ½)(1 + 2⁻⁴⁰) rounded up (its quotient by γ, rounded down, is ≥ k − ½, so its
  // magnitude ≥ k), and the value is ±magnitude(L) = ±k. ℓ ≤ 0 (no sign) and k = 0 keep ℓ.
  // TIR: only the sign of the least term matters; cells start at the least positive double.
  // PRECONDITION: inside RoundingScope(upward).
  double limit_of(double lb) const noexcept {
    if (s_.kind != Kind::cdr || !(lb > 0.0)) return lb;
    const std::int32_t k = detail::magnitude(lb, s_.quant.gamma, s_.quant.m);
    if (k == 0) return lb;
    const double threshold =
        (s_.quant.gamma * (static_cast<double>(k) - 0.5)) * (1.0 + 0x1p-40);  // rounded up
    return upward::fmin2(lb, threshold);
  }

  double* bound_of(Column& col, int tile) const {
    std::int32_t& slot = col.tile_slot[static_cast<std::size_t>(tile)];
    if (slot < 0) {
      slot = static_cast<std::int32_t>(col.tiles_used.size());
      col.tiles_used.push_back(tile);
      col.bound.resize(col.bound.size() + kTileCells,
                       s_.kind == Kind::tir ? std::numeric_limits<double>::min() : s_.cap);
    }
    return col.bound.data() + static_cast<std::size_t>(slot) * kTileCells;
  }

  // The first k in [0, n] with a[k] ≥ v (strict: a[k] > v), for a increasing: what lower_bound
  // (upper_bound) finds, found by stepping from the guess g — exact from any guess, and without a
  // step from a good one (binary searches' branches were a tenth of the scatter's time).
  template <bool strict>
  static int first_beyond(const double* a, int n, double v, int g) noexcept {
    const auto beyond = [&](int k) { return strict ? a[k] > v : a[k] >= v; };
    g = std::clamp(g, 0, n);
    while (g > 0 && beyond(g - 1)) --g;
    while (g < n && !beyond(g)) ++g;
    return g;
  }
  // The chunk-relative index k whose centre origin + σ(base + k + ½) is the first at or beyond
  // v, estimated (first_beyond corrects it).
  int guess(const Column& col, std::size_t axis, double v) const noexcept {
    const auto i = static_cast<int>(axis);
    const double f = (v - frame_.origin[i]) * inverse_sigma_ - 0.5 - double(col.base[i]);
    // floor(f) + 1 (truncation of a positive number: one instruction).
    return static_cast<int>(std::clamp(f, -2.0, double(kSide + 2)) + 3.0) - 2;
  }

  // The distance bounds the chunk's near triangles scatter (see the file comment).
  [[gnu::noinline]] void scatter(Column& col) const {
    const RoundingScope scope(RoundingScope::Mode::upward);
    const double reach2 = upward::mul_up(s_.reach, s_.reach);
    const auto& tris = col.tris;
    for (const std::uint32_t k : col.near) {
      const Triangle& t = tris[k];
      std::array<int, 3> b0{}, b1{};
      bool empty = false;
      for (std::size_t i = 0; i < 3; ++i) {
        const int e = static_cast<int>(col.extent[static_cast<int>(i)]);
        const double lo = t.lo[static_cast<int>(i)] - box_reach_;
        const double hi = t.hi[static_cast<int>(i)] + box_reach_;
        const auto& high = col.high[i];
        const auto& low = col.low[i];
        // (lower_bound over high[1 … e] and upper_bound over low[0 … e − 1], from guesses.)
        b0[i] = first_beyond<false>(high.data() + 1, e, lo, guess(col, i, lo));
        b1[i] = first_beyond<true>(low.data(), e, hi, guess(col, i, hi));
        empty = empty || b0[i] >= b1[i];
      }
      if (empty) continue;
      double diagonal = 0.0;
      for (int i = 0; i < 3; ++i) diagonal += t.hi[i] - t.lo[i];
      const Prism prism = prism_of(t, diagonal + chunk_span_, 0.25 * margin_);
      const auto& px = col.point[0];
      for (int z = b0[2]; z < b1[2]; ++z) {
        // The rows of this z whose y–z gap can be within reach: the z gap alone must be (the
        // rounded-down sum is at least each part), and then the y gap within ry, where
        // ry² ≥ reach²(1 + 2⁻³⁰) − gap_z² and ry ≥ margin_ (> 10⁻¹⁰⁰): a row whose y gap
        // exceeds ry has a computed y–z gap above reach², which the row test below would skip.
        const double zlo = col.low[2][static_cast<std::size_t>(z)];
        const double zhi = col.high[2][static_cast<std::size_t>(z + 1)];
        const double gap_z = gap_axis_squared(zlo, zhi, t.lo[2], t.hi[2]);
        if (gap_z > reach2) continue;
        int y0 = b0[1], y1 = b1[1];
        if (margin_ > 1e-100) {
          const double ry =
              upward::sqrt_up(upward::fmax2(reach2 + reach2 * 0x1p-30 - gap_z, 0.0)) + margin_;
          const double ylo = upward::sub_down(t.lo[1], ry), yhi = t.hi[1] + ry;
          const int e = y1 - y0;
          y0 += first_beyond<false>(col.high[1].data() + 1 + y0, e, ylo, guess(col, 1, ylo) - y0);
          y1 = b0[1] +
               first_beyond<true>(col.low[1].data() + b0[1], e, yhi, guess(col, 1, yhi) - b0[1]);
        }
        for (int y = y0; y < y1; ++y) {
          Vec<3> lo, hi;
          lo[1] = col.low[1][static_cast<std::size_t>(y)];
          hi[1] = col.high[1][static_cast<std::size_t>(y + 1)];
          lo[2] = zlo;
          hi[2] = zhi;
          // The gap's and the plain bound's y and z parts, shared by the row (the same bits as
          // box_gap_squared and plain_lower_bound of each cell's box).
          const double gap_yz = box_gap_squared_yz(lo, hi, t.lo, t.hi);
          if (gap_yz > reach2) continue;  // every cell's gap is at least this
          int x0 = b0[0], x1 = b1[0];
          if (prism.valid) {
            double xl, xh;
            if (!prism_run(prism, col.point[1][static_cast<std::size_t>(y)],
                           col.point[2][static_cast<std::size_t>(z)], run_reach_,
                           px[static_cast<std::size_t>(x0)], px[static_cast<std::size_t>(x1 - 1)],
                           xl, xh))
              continue;
            // The centres k with xl ≤ px[k] ≤ xh (as a binary search would find them).
            const int e = x1 - x0;
            const int k0 = x0 + first_beyond<false>(px.data() + x0, e, xl, guess(col, 0, xl) - x0);
            x1 = x0 + first_beyond<true>(px.data() + x0, e, xh, guess(col, 0, xh) - x0);
            x0 = k0;
          }
          const bool plain = s_.kind == Kind::cdr && t.planes;
          PlainRow row{};
          if (plain) plain_row(lo, hi, t, row);
          const int trow =
              (y / kTile) * kTilesPerSide + (z / kTile) * kTilesPerSide * kTilesPerSide;
          const int crow = (y % kTile) * kTile + (z % kTile) * kTile * kTile;
          for (int x = x0; x < x1;) {
            // One tile's cells of the row.
            const int tile = x / kTile, end = std::min(x1, (tile + 1) * kTile);
            double* bound = nullptr;  // made when a cell first needs it (bound_of)
            for (; x < end; ++x) {
              lo[0] = col.low[0][static_cast<std::size_t>(x)];
              hi[0] = col.high[0][static_cast<std::size_t>(x + 1)];
              ++col.count.cells;
              const double gap = box_gap_squared_x(gap_yz, lo[0], hi[0], t.lo, t.hi);
              if (gap > reach2) continue;
              if (bound == nullptr) bound = bound_of(col, trow + tile);
              double& acc = bound[crow + x % kTile];
              if (!(acc > 0.0)) continue;
              if (acc < kInf && gap >= upward::mul_up(acc, acc)) continue;
              // A CDR's term, for a triangle with planes, is the plain bound instead of the
              // interval kernel's (the same in mesh_to_image.cpp).
              ++col.count.distances;
              double lb;
              if (plain) {
                lb = plain_lower_bound(row, lo[0], hi[0], t, acc);
                if (lb >= acc) continue;
              } else {
                IBox<3> box;
                for (int i = 0; i < 3; ++i) box[i] = Interval::raw(lo[i], hi[i]);
                lb = point_triangle_lower_bound(box, t, col.enclosures[t.enclosure], acc);
              }
              if (lb < acc && gap > 0.0) lb = upward::fmax2(lb, upward::sqrt_down(gap));
              if (lb < acc) acc = limit_of(lb);
            }
          }
        }
      }
    }
  }

  // The chunk's tiles from the bounds and winding numbers (upward rounding for the magnitudes).
  [[gnu::noinline]] void fill_tiles(Column& col, G::ChunkBuilder& builder) const {
    const RoundingScope scope(RoundingScope::Mode::upward);
    const std::int32_t m = s_.quant.m;
    const double gamma = s_.quant.gamma;
    for (int tz = 0; tz * kTile < col.extent[2]; ++tz) {
      for (int ty = 0; ty * kTile < col.extent[1]; ++ty) {
        for (int tx = 0; tx * kTile < col.extent[0]; ++tx) {
          const int t = tx | (ty << 3) | (tz << 6);
          const int lx =
              static_cast<int>(std::min<std::int64_t>(kTile, col.extent[0] - tx * kTile));
          const int ly =
              static_cast<int>(std::min<std::int64_t>(kTile, col.extent[1] - ty * kTile));
          const int lz =
              static_cast<int>(std::min<std::int64_t>(kTile, col.extent[2] - tz * kTile));
          const std::int32_t slot = col.tile_slot[static_cast<std::size_t>(t)];
          // A tile no triangle came near, on rows without crossings of one sign: uniform.
          if (slot < 0) {
            int truth = -1;
            bool plain = true;
            for (int z = 0; z < lz && plain; ++z)
              for (int y = 0; y < ly && plain; ++y) {
                const int row = (ty * kTile + y) + kSide * (tz * kTile + z);
                if (col.row_entry[static_cast<std::size_t>(row)] >= 0) {
                  plain = false;
                  break;
                }
                const int inside = col.carried[static_cast<std::size_t>(row)] != 0 ? 1 : 0;
                if (truth < 0) truth = inside;
                plain = truth == inside;
              }
            if (plain) {
              builder.set_uniform(t, far_value(truth == 1));
              continue;
            }
          }
          const double* bound =
              slot < 0 ? nullptr : col.bound.data() + static_cast<std::size_t>(slot) * kTileCells;
          col.values.fill(0);
          if (lx == kTile && ly == kTile && lz == kTile)
            col.in_grid.fill(1);
          else
            col.grid.in_grid_mask(col.c, t, col.in_grid);
          for (int z = 0; z < lz; ++z)
            for (int y = 0; y < ly; ++y) {
              const int row = (ty * kTile + y) + kSide * (tz * kTile + z);
              for (int x = 0; x < lx; ++x) {
                const int e = x | (y << 3) | (z << 6);
                const bool inside = winding_at(col, row, tx * kTile + x) != 0;
                std::int32_t v = 0;
                if (s_.kind == Kind::bir) {
                  v = inside ? 1 : 0;
                } else {
                  const double b = bound ? bound[e] : s_.cap;
                  if (!(b > 0.0)) {
                    ++col.count.unproven;
                  } else {
                    const std::int32_t a =
                        s_.kind == Kind::cdr ? detail::magnitude(b, gamma, m) : 1;
                    v = inside ? -a : a;
                  }
                }
                col.values[static_cast<std::size_t>(e)] = v;
              }
            }
          builder.set_values(t, col.values,
                             std::span<const std::uint8_t>(col.in_grid.data(), col.in_grid.size()));
        }
      }
    }
  }

  void chunk(Grid<3>& grid, Column& col, bool wanted) const {
    setup_edges(col);
    crossings(col);
    if (wanted) {
      G::ChunkBuilder builder = grid.chunk_builder(col.fill);
      near_triangles(col);
      ++col.count.blocks;
      if (col.near.empty()) {
        // No triangle within reach of the chunk's box (connected): one winding number for all.
        const std::int32_t v = far_value(winding_at(col, 0, 0) != 0);
        for (int tz = 0; tz * kTile < col.extent[2]; ++tz)
          for (int ty = 0; ty * kTile < col.extent[1]; ++ty)
            for (int tx = 0; tx * kTile < col.extent[0]; ++tx)
              builder.set_uniform(tx | (ty << 3) | (tz << 6), v);
      } else {
        if (s_.kind != Kind::bir) scatter(col);
        fill_tiles(col, builder);
      }
      grid.set_chunk(col.c, std::move(builder));
    }
    // Carry the winding numbers of the rows with crossings to the next chunk down the column.
    for (const std::int32_t row : col.rows_used) {
      auto& e = col.row_entry[static_cast<std::size_t>(row)];
      col.carried[static_cast<std::size_t>(row)] = col.winding[static_cast<std::size_t>(e * kSide)];
      e = -1;
    }
    for (const std::int32_t t : col.tiles_used) col.tile_slot[static_cast<std::size_t>(t)] = -1;
    col.tiles_used.clear();
    col.bound.clear();
  }

  const Mesh<3>& mesh_;
  const Frame<3>& frame_;
  const ScanSetup& s_;
  const ConvertOptions& options_;
  double margin_ = 0.0, run_reach_ = 0.0, box_reach_ = 0.0, chunk_span_ = 0.0, bin_reach_ = 0.0;
  // The triangles by column of chunks (cy + per[1]·cz), CSR, mesh order (bin_columns).
  std::vector<std::uint64_t> column_start_;
  std::vector<std::uint32_t> column_list_;
  double inverse_sigma_ = 0.0;
};

}  // namespace

Grid<3> scan_convert(const Mesh<3>& mesh, const Frame<3>& frame, const ScanSetup& setup,
                     const ConvertOptions& options, int value_bytes, std::int32_t fill,
                     MeshConvertStats& stats) {
  return Scanner(mesh, frame, setup, options).run(value_bytes, fill, stats);
}

std::size_t scan_transient_bytes(const Mesh<3>& mesh, const Frame<3>& frame,
                                 const ScanSetup& setup) {
  const ConvertOptions options;
  Index<3> per;
  for (int i = 0; i < 3; ++i) per[i] = (frame.size[i] + kSide - 1) / kSide;
  return Scanner(mesh, frame, setup, options).transient_bytes(per);
}

}  // namespace cedar::mesh_import
