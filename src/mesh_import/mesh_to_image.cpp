// SPEC §4 for triangle meshes (docs/mesh_import.md): mesh → CDR / TIR / BIR with hierarchical
// pruning chunk (64³) → 32³ → 16³ → tile (8³) → 4³ → 2³ → cell. A block keeps the triangles whose
// boxes come within the block's reach R of it (certified, upward rounding); a block with none is
// decided at once — by the sign of one point (an exact winding number) for a closed mesh, by
// distance alone for a thickened one. Cells bound their distance by point–triangle enclosures
// (point_triangle_distance.hpp) and take their signs from exact winding numbers carried along the
// tile's scanlines (winding_number.hpp). Chunks are independent and computed by one task each:
// the result does not depend on the number of threads.

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/mesh_import.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/quantize.hpp"
#include "core/rasterize.hpp"
#include "mesh_import/bvh.hpp"
#include "mesh_import/mesh_to_image.hpp"
#include "mesh_import/point_triangle_distance.hpp"
#include "mesh_import/scan_convert.hpp"
#include "mesh_import/winding_number.hpp"

namespace cedar {
namespace {

using mesh_import::Bvh;
using mesh_import::Triangle;
using G = Grid<3>;
namespace iv = upward::unchecked;

enum class Kind { cdr, tir, bir };

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Params {
  Kind kind = Kind::cdr;
  bool thick = false;
  double thicken = 0.0;
  Quant quant;
  /// A block is decided when every triangle box lies farther than reach from it.
  double reach = 0.0;
  /// Cells of a closed mesh: the distance bound is capped here (it decides nothing beyond).
  double cap = kInf;
};

class MeshRasterizer {
 public:
  MeshRasterizer(const Bvh& bvh, const Frame<3>& frame, const Params& params,
                 const ConvertOptions& options)
      : bvh_(bvh), frame_(frame), p_(params), options_(options) {}

  Grid<3> run(int value_bytes, std::int32_t fill, MeshConvertStats& stats) {
    Grid<3> grid(frame_.size, value_bytes, fill);
    const Index<3> per_axis = grid.chunk_counts();
    std::atomic<std::int64_t> blocks{0}, cells{0}, distances{0}, rays{0}, unproven{0};
    detail::parallel_chunks_in_arena(grid.chunk_count(), options_.exec, [&](std::int64_t k) {
      // Chunks are independent here (a thickened solid's sides come from distances, a closed
      // one's from a ray per scanline): the ones the filter leaves out stay at `fill`, and a
      // window of chunks (cedar make --stream) is the whole image's, byte for byte.
      if (options_.chunk_filter && !options_.chunk_filter(k)) return;
      Chunk ch(grid, detail::unlinear<3>(k, per_axis), fill);
      run_chunk(ch);
      grid.set_chunk(ch.c, std::move(ch.builder));
      blocks += ch.count.blocks;
      cells += ch.count.cells;
      distances += ch.count.distances;
      rays += ch.count.rays;
      unproven += ch.count.unproven;
    });
    stats.block_tests += blocks;
    stats.cell_evaluations += cells;
    stats.distance_evaluations += distances;
    stats.rays += rays;
    stats.unproven_cells += unproven;
    return grid;
  }

 private:
  static constexpr int kSide = G::kChunkSide;
  static constexpr int kTile = G::kTileSide;
  static constexpr int kTileCells = G::kTileCells;

  struct Counters {
    std::int64_t blocks = 0, cells = 0, distances = 0, rays = 0, unproven = 0;
  };

  struct Chunk {
    Chunk(const Grid<3>& g, const Index<3>& c_, std::int32_t fill)
        : grid(g), c(c_), builder(g.chunk_builder(fill)) {}
    const Grid<3>& grid;
    Index<3> c;
    typename G::ChunkBuilder builder;
    Index<3> base{}, extent{};
    // Per axis, chunk-relative: the box of cells lo ≤ p < hi is [low[lo], high[hi]]; point[k] is
    // a double inside the enclosure of centre k (its lower end).
    std::array<std::array<double, kSide + 1>, 3> low{}, high{}, point{};
    std::array<std::vector<std::uint32_t>, 7> lists;  // candidates per level (64³ … cell)
    std::vector<std::uint32_t> rays;
    std::vector<double> gaps;
    Counters count;
    // The tile being filled.
    std::array<std::int32_t, kTileCells> values{};
    std::array<std::uint8_t, kTileCells> need_sign{}, in_grid{};
  };

  // ---- upward-rounding kernels (not inlined: no arithmetic crosses a mode switch) ------------

  [[gnu::noinline]] void setup_edges(Chunk& ch) const {
    const RoundingScope scope(RoundingScope::Mode::upward);
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k <= ch.extent[i]; ++k) {
        const std::int64_t q = ch.base[i] + k;
        const auto [lo, hi] = p_.kind == Kind::tir ? detail::CellBoxes<3>{}.edges(frame_, i, q)
                                                   : detail::CentreBoxes<3>{}.edges(frame_, i, q);
        ch.low[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = lo;
        ch.high[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = hi;
        ch.point[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] =
            upward::affine(frame_.origin[i], frame_.sigma, static_cast<double>(q) + 0.5).lo;
      }
    }
  }

  static void box_of(const Chunk& ch, const Index<3>& lo, const Index<3>& hi, Vec<3>& blo,
                     Vec<3>& bhi) noexcept {
    for (int i = 0; i < 3; ++i) {
      blo[i] = ch.low[static_cast<std::size_t>(i)][static_cast<std::size_t>(lo[i])];
      bhi[i] = ch.high[static_cast<std::size_t>(i)][static_cast<std::size_t>(hi[i])];
    }
  }

  // The triangles of `parent` (all triangles for the chunk: a BVH query) within reach of the box.
  [[gnu::noinline]] void filter(const Vec<3>& lo, const Vec<3>& hi,
                                const std::vector<std::uint32_t>* parent,
                                std::vector<std::uint32_t>& out) const {
    const RoundingScope scope(RoundingScope::Mode::upward);
    filter_upward(lo, hi, parent, out);
  }
  // filter's work. PRECONDITION: inside RoundingScope(upward).
  void filter_upward(const Vec<3>& lo, const Vec<3>& hi, const std::vector<std::uint32_t>* parent,
                     std::vector<std::uint32_t>& out) const {
    out.clear();
    const double reach2 = upward::mul_up(p_.reach, p_.reach);
    const auto near = [&](const Vec<3>& tlo, const Vec<3>& thi) {
      return mesh_import::box_gap_squared(lo, hi, tlo, thi) <= reach2;
    };
    const auto& tris = bvh_.triangles();
    if (parent == nullptr) {
      bvh_.visit(near, [&](std::uint32_t k) {
        if (near(tris[k].lo, tris[k].hi)) out.push_back(k);
      });
    } else {
      for (const std::uint32_t k : *parent)
        if (near(tris[k].lo, tris[k].hi)) out.push_back(k);
    }
  }

  // Thickened solids: whether the whole box lies deeper than the interior claim (d(x, S) ≤ T −
  // claim for every x): an upper bound of d at one point of it, plus the distance to its corners.
  [[gnu::noinline]] bool deep_inside(const Vec<3>& lo, const Vec<3>& hi, const Vec<3>& at,
                                     const std::vector<std::uint32_t>& cand,
                                     Counters& count) const {
    const RoundingScope scope(RoundingScope::Mode::upward);
    return deep_inside_upward(lo, hi, at, cand, count);
  }
  // PRECONDITION: inside RoundingScope(upward).
  bool deep_inside_upward(const Vec<3>& lo, const Vec<3>& hi, const Vec<3>& at,
                          const std::vector<std::uint32_t>& cand, Counters& count) const {
    // The interior claim: CDR −m needs depth ≥ rad(m); TIR −1 and BIR 1 need d < T (d ≤ T).
    const double claim = p_.kind == Kind::cdr ? p_.quant.rad(p_.quant.m).hi : 0.0;
    const double limit = -(upward::opaque(claim) - p_.thicken);  // ≤ T − claim
    if (!(limit > 0.0)) return false;
    double r2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double e = upward::fmax2(at[i] - lo[i], hi[i] - at[i]);
      r2 += e * e;
    }
    const double r = upward::sqrt_up(r2);
    IBox<3> q;
    for (int i = 0; i < 3; ++i) q[i] = Interval::raw(at[i], at[i]);
    double ub = kInf;
    for (const std::uint32_t k : cand) {
      const Triangle& t = bvh_.triangles()[k];
      if (ub < kInf && mesh_import::box_gap_squared(at, at, t.lo, t.hi) >= upward::mul_up(ub, ub))
        continue;
      ++count.distances;
      ub = upward::fmin2(ub, mesh_import::point_triangle_distance(q, t).hi);
    }
    return ub + r < limit;
  }

  // One cell: its final value, or (need = true) the magnitude to be signed by its winding number.
  // PRECONDITION: inside RoundingScope(upward).
  std::int32_t cell(const Vec<3>& lo, const Vec<3>& hi, const std::vector<std::uint32_t>& cand,
                    bool& need, std::vector<double>& gaps, Counters& count) const {
    ++count.cells;
    need = false;
    if (p_.kind == Kind::bir && !p_.thick) return need = true, 1;
    IBox<3> box;
    for (int i = 0; i < 3; ++i) box[i] = Interval::raw(lo[i], hi[i]);
    const auto& tris = bvh_.triangles();
    // The triangle whose box is nearest goes first, so that the bound it gives lets the others
    // be skipped by their boxes (a triangle whose box is at least `best` away cannot lower it).
    gaps.resize(cand.size());
    std::size_t first = 0;
    double nearest = kInf;
    for (std::size_t j = 0; j < cand.size(); ++j) {
      const Triangle& t = tris[cand[j]];
      const double g = mesh_import::box_gap_squared(lo, hi, t.lo, t.hi);
      gaps[j] = g;
      if (g < nearest) nearest = g, first = j;
    }
    const auto order = [&](std::size_t j) { return j == 0 ? first : j == first ? 0 : j; };
    if (!p_.thick) {
      double best = p_.cap;  // triangles not in cand lie farther than reach ≥ cap
      for (std::size_t j = 0; j < cand.size(); ++j) {
        if (!(best > 0.0)) break;
        const std::size_t i = order(j);
        if (best < kInf && gaps[i] >= upward::mul_up(best, best)) continue;
        ++count.distances;
        // A CDR's bound of a triangle with planes is the plain one (point_triangle_distance.hpp),
        // the others' the interval kernel's. The box gap bounds the distance too: the larger is
        // the cell's term, the same in scan_convert.cpp (so that both paths take the same
        // minimum).
        const Triangle& t = tris[cand[i]];
        double lb = p_.kind == Kind::cdr && t.planes
                        ? mesh_import::plain_lower_bound(lo, hi, t, best)
                        : mesh_import::point_triangle_lower_bound(box, t, bvh_.enclosure(t), best);
        if (lb < best && gaps[i] > 0.0) lb = upward::fmax2(lb, upward::sqrt_down(gaps[i]));
        best = upward::fmin2(best, lb);
      }
      if (!(best > 0.0)) return ++count.unproven, 0;
      need = true;
      return p_.kind == Kind::cdr ? detail::magnitude(best, p_.quant.gamma, p_.quant.m) : 1;
    }
    // Thickened: a triangle whose box is at least ub away can lower neither bound.
    double lb = p_.reach, ub = kInf;
    for (std::size_t j = 0; j < cand.size(); ++j) {
      const std::size_t i = order(j);
      const Triangle& t = tris[cand[i]];
      if (ub < kInf && gaps[i] >= upward::mul_up(ub, ub)) continue;
      ++count.distances;
      const Interval d = mesh_import::point_triangle_distance(box, t);
      lb = upward::fmin2(lb, d.lo);
      ub = upward::fmin2(ub, d.hi);
    }
    const double T = p_.thicken;
    switch (p_.kind) {
      case Kind::cdr: {
        const std::int32_t m = p_.quant.m;
        const double gamma = p_.quant.gamma;
        if (lb > T) return detail::magnitude_down(-(upward::opaque(T) - lb), gamma, m);
        if (ub < T) return -detail::magnitude_down(-(upward::opaque(ub) - T), gamma, m);
        return ++count.unproven, 0;
      }
      case Kind::tir:
        if (lb > T) return 1;
        if (ub < T) return -1;
        return ++count.unproven, 0;
      case Kind::bir:
        return ub <= T ? 1 : 0;
    }
    return 0;
  }

  // ---- the hierarchy (round to nearest; the kernels above switch rounding themselves) --------

  // The value of a far block (no triangle within reach) whose sign is `inside`.
  std::int32_t far_value(bool inside) const noexcept {
    switch (p_.kind) {
      case Kind::cdr:
        return inside ? -p_.quant.m : p_.quant.m;
      case Kind::tir:
        return inside ? -1 : 1;
      case Kind::bir:
        return inside ? 1 : 0;
    }
    return 0;
  }
  std::int32_t deep_value() const noexcept { return far_value(true); }
  std::int32_t signed_value(std::int32_t magnitude, bool inside) const noexcept {
    if (p_.kind == Kind::bir) return inside ? 1 : 0;
    return inside ? -magnitude : magnitude;
  }

  Vec<3> point_of(const Chunk& ch, const Index<3>& q) const noexcept {
    return Vec<3>{ch.point[0][static_cast<std::size_t>(q[0])],
                  ch.point[1][static_cast<std::size_t>(q[1])],
                  ch.point[2][static_cast<std::size_t>(q[2])]};
  }

  void run_chunk(Chunk& ch) const {
    for (int i = 0; i < 3; ++i) {
      ch.base[i] = ch.c[i] * kSide;
      ch.extent[i] = std::min<std::int64_t>(kSide, frame_.size[i] - ch.base[i]);
    }
    setup_edges(ch);
    block(ch, Index<3>{}, kSide, 0, nullptr);
  }

  static int tile_entry(const Index<3>& lo) noexcept {
    return static_cast<int>((lo[0] / kTile) | ((lo[1] / kTile) << 3) | ((lo[2] / kTile) << 6));
  }

  // A block of side ≥ 8 (chunk-relative lo).
  void block(Chunk& ch, const Index<3>& lo, int side, int level,
             const std::vector<std::uint32_t>* parent) const {
    Index<3> hi;
    for (int i = 0; i < 3; ++i) {
      if (lo[i] >= ch.extent[i]) return;
      hi[i] = std::min<std::int64_t>(lo[i] + side, ch.extent[i]);
    }
    Vec<3> blo, bhi;
    box_of(ch, lo, hi, blo, bhi);
    auto& cand = ch.lists[static_cast<std::size_t>(level)];
    filter(blo, bhi, parent, cand);
    ++ch.count.blocks;
    std::optional<std::int32_t> uniform;
    if (cand.empty()) {
      if (p_.thick) {
        uniform = far_value(false);
      } else {
        ++ch.count.rays;
        uniform = far_value(mesh_import::winding_number(bvh_, point_of(ch, lo)) != 0);
      }
    } else if (p_.thick && deep_inside(blo, bhi, point_of(ch, lo), cand, ch.count)) {
      uniform = deep_value();
    }
    if (uniform) {
      for (std::int64_t z = lo[2]; z < hi[2]; z += kTile)
        for (std::int64_t y = lo[1]; y < hi[1]; y += kTile)
          for (std::int64_t x = lo[0]; x < hi[0]; x += kTile)
            ch.builder.set_uniform(tile_entry(Index<3>{x, y, z}), *uniform);
      return;
    }
    if (side == kTile) return tile(ch, lo, cand);
    const int half = side / 2;
    for (int j = 0; j < 8; ++j) {
      const Index<3> child{lo[0] + (j & 1) * half, lo[1] + ((j >> 1) & 1) * half,
                           lo[2] + ((j >> 2) & 1) * half};
      block(ch, child, half, level + 1, &cand);
    }
  }

  static int cell_entry(const Index<3>& tlo, const Index<3>& q) noexcept {
    return static_cast<int>((q[0] - tlo[0]) | ((q[1] - tlo[1]) << 3) | ((q[2] - tlo[2]) << 6));
  }

  // A block of side < 8 inside the tile whose first cell is tlo. PRECONDITION: inside
  // RoundingScope(upward) (fill_tile); not inlined so that no arithmetic crosses the switch.
  [[gnu::noinline]] void sub_block(Chunk& ch, const Index<3>& tlo, const Index<3>& lo, int side,
                                   int level, const std::vector<std::uint32_t>& parent) const {
    Index<3> hi;
    for (int i = 0; i < 3; ++i) {
      if (lo[i] >= ch.extent[i]) return;
      hi[i] = std::min<std::int64_t>(lo[i] + side, ch.extent[i]);
    }
    Vec<3> blo, bhi;
    box_of(ch, lo, hi, blo, bhi);
    if (side == 1) {
      bool need = false;
      const int e = cell_entry(tlo, lo);
      ch.values[static_cast<std::size_t>(e)] = cell(blo, bhi, parent, need, ch.gaps, ch.count);
      ch.need_sign[static_cast<std::size_t>(e)] = need ? 1 : 0;
      return;
    }
    auto& cand = ch.lists[static_cast<std::size_t>(level)];
    filter_upward(blo, bhi, &parent, cand);
    ++ch.count.blocks;
    bool decided = false, need = false;
    std::int32_t v = 0;
    if (cand.empty()) {
      decided = true;
      if (p_.thick) {
        v = far_value(false);
      } else {
        need = true;  // signed by the tile's scanlines
        v = p_.kind == Kind::cdr ? p_.quant.m : 1;
      }
    } else if (p_.thick && deep_inside_upward(blo, bhi, point_of(ch, lo), cand, ch.count)) {
      decided = true;
      v = deep_value();
    }
    if (decided) {
      for (std::int64_t z = lo[2]; z < hi[2]; ++z)
        for (std::int64_t y = lo[1]; y < hi[1]; ++y)
          for (std::int64_t x = lo[0]; x < hi[0]; ++x) {
            const int e = cell_entry(tlo, Index<3>{x, y, z});
            ch.values[static_cast<std::size_t>(e)] = v;
            ch.need_sign[static_cast<std::size_t>(e)] = need ? 1 : 0;
          }
      return;
    }
    const int half = side / 2;
    for (int j = 0; j < 8; ++j) {
      const Index<3> child{lo[0] + (j & 1) * half, lo[1] + ((j >> 1) & 1) * half,
                           lo[2] + ((j >> 2) & 1) * half};
      sub_block(ch, tlo, child, half, level + 1, cand);
    }
  }

  // The distances of a tile's cells, in one rounding scope (the signs come after, in round to
  // nearest, for the exact predicates).
  [[gnu::noinline]] void fill_tile(Chunk& ch, const Index<3>& tlo,
                                   const std::vector<std::uint32_t>& cand) const {
    const RoundingScope scope(RoundingScope::Mode::upward);
    for (int j = 0; j < 8; ++j) {
      const Index<3> child{tlo[0] + (j & 1) * 4, tlo[1] + ((j >> 1) & 1) * 4,
                           tlo[2] + ((j >> 2) & 1) * 4};
      sub_block(ch, tlo, child, 4, 4, cand);
    }
  }

  void tile(Chunk& ch, const Index<3>& tlo, const std::vector<std::uint32_t>& cand) const {
    const int t = tile_entry(tlo);
    ch.values.fill(0);
    ch.need_sign.fill(0);
    Index<3> len;
    bool whole = true;
    for (int i = 0; i < 3; ++i) {
      len[i] = std::min<std::int64_t>(kTile, ch.extent[i] - tlo[i]);
      whole = whole && len[i] == kTile;
    }
    if (whole) {
      ch.in_grid.fill(1);
    } else {
      ch.grid.in_grid_mask(ch.c, t, ch.in_grid);
    }
    fill_tile(ch, tlo, cand);
    // Signs along the tile's scanlines (axis 0), for the lines that need any.
    bool any = false;
    for (const std::uint8_t b : ch.need_sign) any = any || b;
    if (any) {
      std::array<double, kTile> xs;
      std::array<std::int32_t, kTile> w;
      for (int k = 0; k < len[0]; ++k)
        xs[static_cast<std::size_t>(k)] = ch.point[0][static_cast<std::size_t>(tlo[0] + k)];
      for (std::int64_t z = 0; z < len[2]; ++z) {
        for (std::int64_t y = 0; y < len[1]; ++y) {
          const int row = static_cast<int>((y << 3) | (z << 6));
          bool line = false;
          for (int x = 0; x < len[0]; ++x)
            line = line || ch.need_sign[static_cast<std::size_t>(row + x)];
          if (!line) continue;
          ++ch.count.rays;
          const auto n0 = static_cast<std::size_t>(len[0]);
          const double ly = ch.point[1][static_cast<std::size_t>(tlo[1] + y)];
          const double lz = ch.point[2][static_cast<std::size_t>(tlo[2] + z)];
          // The triangles this line may cross ahead of the tile's first centre (a BVH query per
          // line: its cost follows the crossings, not the tube of the tile).
          mesh_import::ray_candidates(bvh_, xs[0], ly, ly, lz, lz, ch.rays);
          mesh_import::winding_numbers(bvh_, ch.rays, ly, lz,
                                       std::span<const double>(xs.data(), n0),
                                       std::span<std::int32_t>(w.data(), n0));
          for (int x = 0; x < len[0]; ++x) {
            const auto e = static_cast<std::size_t>(row + x);
            if (ch.need_sign[e])
              ch.values[e] = signed_value(ch.values[e], w[static_cast<std::size_t>(x)] != 0);
          }
        }
      }
    }
    ch.builder.set_values(t, ch.values,
                          std::span<const std::uint8_t>(ch.in_grid.data(), ch.in_grid.size()));
  }

  const Bvh& bvh_;
  const Frame<3>& frame_;
  const Params& p_;
  const ConvertOptions& options_;
};

// The surround is exterior when the mesh's box grown by the surround's claim (and the
// thickening) lies inside the domain (strictly for a TIR, whose outside cells claim their closed
// boxes): every point outside the domain is then exterior (winding number 0, or farther than T)
// and at least `claim` from the boundary.
void check_surround(const Mesh<3>& mesh, const Frame<3>& frame, double claim, bool strict,
                    const char* kind) {
  Vec<3> lo, hi;
  mesh_import::triangle_bounds(mesh, lo, hi);
  bool ok = true;
  for (int i = 0; i < 3; ++i) {
    const Interval a = Interval(lo[i]) - Interval(claim);
    const Interval b = Interval(hi[i]) + Interval(claim);
    const Interval dlo = Interval(frame.origin[i]);
    const Interval dhi = Interval(frame.origin[i]) +
                         Interval(frame.sigma) * Interval(static_cast<double>(frame.size[i]));
    ok = ok && (strict ? a.lo > dlo.hi && b.hi < dhi.lo : a.lo >= dlo.hi && b.hi <= dhi.lo);
  }
  if (ok) return;
  using detail::format_number;
  const auto text = [](const Vec<3>& p) {
    return "(" + format_number(p[0]) + ", " + format_number(p[1]) + ", " + format_number(p[2]) +
           ")";
  };
  const IBox<3> d = frame.domain();
  throw Error(std::string(kind) +
              ": cannot certify the value of the cells outside the domain: the mesh's bounding "
              "box " +
              text(lo) + " .. " + text(hi) + " comes within " + format_number(claim) +
              " of the border of the domain " + text(Vec<3>{d[0].lo, d[1].lo, d[2].lo}) + " .. " +
              text(Vec<3>{d[0].hi, d[1].hi, d[2].hi}) +
              "; enlarge the domain (or give none, so that the mesh's box is padded)");
}

// The BVH of the triangles a window of chunks of a thickened solid can use. Its values come from
// distances alone (no winding numbers): a chunk's candidates are the triangles Δ with
// box_gap²(B_c, Δ) ≤ reach² (filter_upward: the leaf test is by Δ's exact box; the node tests
// only prune), in the order of the BVH's leaves, and its blocks' and cells' lists are filtered
// from those in order. B_c is the chunk's box of cell enclosures (setup_edges and box_of: the
// ends edges(base).first and edges(base + extent).second per axis), so the cells' boxes, and
// with them the whole cell diagonal, are inside it; reach = rad(m) + T (the claim of a saturated
// value, about δ, plus the thickening). The accepted chunks are covered by a few boxes of chunks;
// the world box W of one is, per axis, from the least first end to the greatest second end of its
// chunks' boxes, so B_c ⊆ W for the box W covering chunk c. Per axis gap_axis_squared takes the
// lower bounds −(hi − tlo) and −(thi − lo) in upward rounding, each monotone — non-increasing as
// hi grows or lo falls — and so are the max with 0, the square rounded down and the sum rounded
// down; so box_gap²(W, Δ) ≤ box_gap²(B_c, Δ) ≤ reach² for every candidate Δ of every accepted
// chunk c. The restricted BVH (Bvh(mesh, which, keep)) keeps exactly the Δ with box_gap²(W, Δ) ≤
// reach² for some W, in the whole mesh's leaf order: every accepted chunk's candidate lists hold
// the same triangles in the same order as on the whole mesh's BVH, and its values are the same,
// byte for byte; chunks the filter rejects are never computed.
Bvh window_bvh(const Mesh<3>& mesh, const Frame<3>& frame, const Params& p,
               const std::function<bool(std::int64_t)>& accepted, Bvh::Enclosures which) {
  Index<3> per_axis;  // the grid's chunk counts
  for (int i = 0; i < 3; ++i) per_axis[i] = (frame.size[i] + G::kChunkSide - 1) / G::kChunkSide;
  // The admitted chunks as a few boxes of chunks [lo, hi): runs along x, merged along y (same x
  // range, same layer), then along z (same x and y ranges). A window of --stream (consecutive
  // chunks) is at most 5 boxes; a scattered filter (cedar-mpi's k mod P) is many, and then one
  // box, their hull, stands for them all (kMaxBoxes).
  struct Box {
    Index<3> lo, hi;
  };
  constexpr std::size_t kMaxBoxes = 32;
  std::vector<Box> boxes;
  Box hull{per_axis, Index<3>{}};
  bool any = false;
  for (std::int64_t z = 0; z < per_axis[2]; ++z) {
    const std::size_t layer_first = boxes.size();
    for (std::int64_t y = 0; y < per_axis[1]; ++y) {
      for (std::int64_t x = 0; x < per_axis[0]; ++x) {
        if (!accepted(x + per_axis[0] * (y + per_axis[1] * z))) continue;
        const std::int64_t x0 = x;
        while (x + 1 < per_axis[0] && accepted(x + 1 + per_axis[0] * (y + per_axis[1] * z))) ++x;
        const Index<3> lo{x0, y, z}, hi{x + 1, y + 1, z + 1};
        any = true;
        for (int i = 0; i < 3; ++i) {
          hull.lo[i] = std::min(hull.lo[i], lo[i]);
          hull.hi[i] = std::max(hull.hi[i], hi[i]);
        }
        if (boxes.size() > kMaxBoxes) continue;  // the hull only
        bool merged = false;
        for (std::size_t b = layer_first; b < boxes.size() && !merged; ++b) {
          Box& box = boxes[b];
          if (box.lo[0] == lo[0] && box.hi[0] == hi[0] && box.hi[1] == y)
            box.hi[1] = y + 1, merged = true;
        }
        if (!merged) boxes.push_back(Box{lo, hi});
      }
    }
  }
  if (!any) return Bvh(mesh, which, [](const Vec<3>&, const Vec<3>&) { return false; });
  // Along z: a box continues an earlier one with the same x and y ranges ending at its layer.
  std::vector<Box> merged;
  for (const Box& box : boxes) {
    bool joined = false;
    for (Box& m : merged) {
      if (m.lo[0] == box.lo[0] && m.hi[0] == box.hi[0] && m.lo[1] == box.lo[1] &&
          m.hi[1] == box.hi[1] && m.hi[2] == box.lo[2]) {
        m.hi[2] = box.hi[2];
        joined = true;
        break;
      }
    }
    if (!joined) merged.push_back(box);
  }
  if (boxes.size() > kMaxBoxes || merged.size() > kMaxBoxes) merged.assign(1, hull);
  // Each box's world box: per axis, the least first end and the greatest second end of its
  // chunks' boxes of cell enclosures (setup_edges / box_of: edges(base).first and
  // edges(base + extent).second).
  std::vector<std::pair<Vec<3>, Vec<3>>> world;
  {
    const RoundingScope scope(RoundingScope::Mode::upward);
    for (const Box& box : merged) {
      Vec<3> wlo{kInf, kInf, kInf}, whi{-kInf, -kInf, -kInf};
      for (int i = 0; i < 3; ++i) {
        for (std::int64_t c = box.lo[i]; c < box.hi[i]; ++c) {
          const std::int64_t base = c * G::kChunkSide;
          const std::int64_t end =
              base + std::min<std::int64_t>(G::kChunkSide, frame.size[i] - base);
          const double lo = p.kind == Kind::tir
                                ? detail::CellBoxes<3>{}.edges(frame, i, base).first
                                : detail::CentreBoxes<3>{}.edges(frame, i, base).first;
          const double hi = p.kind == Kind::tir
                                ? detail::CellBoxes<3>{}.edges(frame, i, end).second
                                : detail::CentreBoxes<3>{}.edges(frame, i, end).second;
          wlo[i] = std::min(wlo[i], lo);
          whi[i] = std::max(whi[i], hi);
        }
      }
      world.emplace_back(wlo, whi);
    }
  }
  return Bvh(mesh, which, [&](const Vec<3>& tlo, const Vec<3>& thi) {
    const RoundingScope scope(RoundingScope::Mode::upward);
    const double reach2 = upward::mul_up(p.reach, p.reach);
    for (const auto& [wlo, whi] : world)
      if (mesh_import::box_gap_squared(wlo, whi, tlo, thi) <= reach2) return true;
    return false;
  });
}

template <class Image>
MeshConverted<Image> convert(const Mesh<3>& mesh, const Frame<3>& frame, Params p,
                             const ConvertOptions& options, const MeshSolid& solid, int bytes,
                             const char* kind, Image image, bool hierarchical) {
  if (!(solid.thicken >= 0.0) || !std::isfinite(solid.thicken))
    throw Error(std::string(kind) + ": thicken: must be a finite number >= 0, got " +
                detail::format_number(solid.thicken));
  p.thick = solid.thicken > 0.0;
  p.thicken = solid.thicken;
  check_mesh_input(mesh, "mesh", !p.thick);
  const double claim = p.kind == Kind::cdr ? p.quant.rad(p.quant.m).hi : 0.0;
  const double margin = (Interval(claim) + Interval(p.thicken)).hi;
  check_surround(mesh, frame, margin, p.kind == Kind::tir, kind);
  // The reach: the farthest a triangle can be and still change a value. Closed: the claim of a
  // saturated CDR value (rad(m)), 0 for a TIR or BIR (a block whose closed box misses every
  // triangle box is on one side). Thickened: T beyond that.
  p.reach = margin;
  p.cap = p.kind == Kind::cdr ? claim : kInf;
  MeshConverted<Image> result{std::move(image), {}};
  result.stats.triangles = static_cast<std::int64_t>(mesh.simplices.size());
  result.image.frame = frame;
  result.image.surround = p.kind == Kind::cdr ? p.quant.m : p.kind == Kind::tir ? 1 : 0;
  if (hierarchical || p.thick) {
    // A TIR bounds every cell with the kernel; a closed CDR only the triangles without planes.
    const auto which = p.kind == Kind::tir ? Bvh::Enclosures::all : Bvh::Enclosures::without_planes;
    // A window of chunks (options.chunk_filter: cedar make --stream, cedar-mpi) of a thickened
    // solid needs only the triangles within reach of the window (window_bvh).
    const Bvh bvh = p.thick && options.chunk_filter
                        ? window_bvh(mesh, frame, p, options.chunk_filter, which)
                        : Bvh(mesh, which);
    result.image.grid =
        MeshRasterizer(bvh, frame, p, options).run(bytes, result.image.surround, result.stats);
  } else {
    mesh_import::ScanSetup setup;
    setup.kind = p.kind == Kind::cdr   ? mesh_import::ScanSetup::Kind::cdr
                 : p.kind == Kind::tir ? mesh_import::ScanSetup::Kind::tir
                                       : mesh_import::ScanSetup::Kind::bir;
    setup.quant = p.quant;
    setup.reach = p.reach;
    setup.cap = p.cap;
    result.image.grid = mesh_import::scan_convert(mesh, frame, setup, options, bytes,
                                                  result.image.surround, result.stats);
  }
  return result;
}

MeshConverted<Cdr<3>> cdr_of(const Mesh<3>& mesh, const Frame<3>& frame, const Quant& quant,
                             const ConvertOptions& options, const MeshSolid& solid,
                             bool hierarchical) {
  Params p;
  p.kind = Kind::cdr;
  p.quant = quant;
  Cdr<3> image;
  image.quant = quant;
  return convert(mesh, frame, p, options, solid, Grid<3>::width_for(quant.m), "to_cdr",
                 std::move(image), hierarchical);
}

MeshConverted<Tir<3>> tir_of(const Mesh<3>& mesh, const Frame<3>& frame,
                             const ConvertOptions& options, const MeshSolid& solid,
                             bool hierarchical) {
  Params p;
  p.kind = Kind::tir;
  return convert(mesh, frame, p, options, solid, 1, "to_tir", Tir<3>{}, hierarchical);
}

MeshConverted<Bir<3>> bir_of(const Mesh<3>& mesh, const Frame<3>& frame,
                             const ConvertOptions& options, const MeshSolid& solid,
                             bool hierarchical) {
  Params p;
  p.kind = Kind::bir;
  return convert(mesh, frame, p, options, solid, 1, "to_bir", Bir<3>{}, hierarchical);
}

}  // namespace

MeshConverted<Cdr<3>> to_cdr_with_stats(const Mesh<3>& mesh, const Frame<3>& frame,
                                        const Quant& quant, const ConvertOptions& options,
                                        const MeshSolid& solid) {
  return cdr_of(mesh, frame, quant, options, solid, false);
}

MeshConverted<Tir<3>> to_tir_with_stats(const Mesh<3>& mesh, const Frame<3>& frame,
                                        const ConvertOptions& options, const MeshSolid& solid) {
  return tir_of(mesh, frame, options, solid, false);
}

MeshConverted<Bir<3>> to_bir_with_stats(const Mesh<3>& mesh, const Frame<3>& frame,
                                        const ConvertOptions& options, const MeshSolid& solid) {
  return bir_of(mesh, frame, options, solid, false);
}

namespace mesh_import {

MeshConverted<Cdr<3>> to_cdr_hierarchical(const Mesh<3>& mesh, const Frame<3>& frame,
                                          const Quant& quant, const ConvertOptions& options,
                                          const MeshSolid& solid) {
  return cdr_of(mesh, frame, quant, options, solid, true);
}

MeshConverted<Tir<3>> to_tir_hierarchical(const Mesh<3>& mesh, const Frame<3>& frame,
                                          const ConvertOptions& options, const MeshSolid& solid) {
  return tir_of(mesh, frame, options, solid, true);
}

MeshConverted<Bir<3>> to_bir_hierarchical(const Mesh<3>& mesh, const Frame<3>& frame,
                                          const ConvertOptions& options, const MeshSolid& solid) {
  return bir_of(mesh, frame, options, solid, true);
}

}  // namespace mesh_import

}  // namespace cedar
