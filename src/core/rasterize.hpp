#pragma once
// src/core, SPEC §4 "Hierarchical pruning", shared by to_bir, to_tir and to_cdr: evaluate the
// interval shape on a block of cells; when the result decides the whole block, fill it; else prune
// the tape to the block, split it and recurse — chunk (64ⁿ) → tile (8ⁿ) → 4ⁿ → 2ⁿ → cell. Work is
// then proportional to the cells near the boundary, not to the volume.
//
// A Rule says how a block is evaluated and decided:
//   std::pair<double, double> edges(const Frame<n>&, int axis, std::int64_t k) const
//       the ends of the boxes along an axis (CentreBoxes or CellBoxes below);
//   bool uniform(const Interval& x, std::int32_t& value) const
//       whether x, evaluated on the block's box, decides every cell of the block;
//   bool may_decide(const Interval& x) const
//       false when no box inside one on which the shape evaluates to x can be decided;
//   std::int32_t cell(const Interval& x) const
//       the value of one cell from x evaluated on its own box.
// Contract: uniform(x_block, v) implies cell(x) == v for every x ⊆ x_block, and may_decide(x)
// false implies uniform(y) false for every y ⊆ x (the rules decide by one monotone formula), so
// pruned and unpruned runs agree bit for bit.
// Chunks are independent: each is computed by one task and installed with Grid::set_chunk, so
// the result does not depend on the number of threads.

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "cedar/convert.hpp"
#include "cedar/detail/frame_upward.hpp"
#include "cedar/detail/tape_interpreter.hpp"
#include "cedar/grid.hpp"
#include "index.hpp"
#include "parallel.hpp"

namespace cedar::detail {

/// Tapes shorter than this, or without minima/maxima, are not worth pruning.
inline constexpr std::size_t kPruneMinTape = 4;

template <int n>
bool worth_pruning(const Tape<n>& tape) noexcept {
  if (tape.size() < kPruneMinTape) return false;
  for (const Instruction& ins : tape.instructions()) {
    if (ins.op == Op::minimum || ins.op == Op::maximum) return true;
  }
  return false;
}

template <int n, class Rule>
class Rasterizer {
 public:
  using G = Grid<n>;

  Rasterizer(const Tape<n>& tape, const Frame<n>& frame, const Rule& rule,
             const ConvertOptions& options)
      : tape_(tape), frame_(frame), rule_(rule), options_(options) {}

  Grid<n> run(int value_bytes, std::int32_t fill, ConvertStats& stats) {
    Grid<n> grid(frame_.size, value_bytes, fill);
    const Index<n> per_axis = grid.chunk_counts();
    std::atomic<std::int64_t> blocks{0}, cells{0}, prunings{0};
    parallel_chunks_in_arena(grid.chunk_count(), options_.exec, [&](std::int64_t k) {
      if (options_.chunk_filter && !options_.chunk_filter(k)) return;  // left at the fill
      const Index<n> c = unlinear<n>(k, per_axis);
      Counters local;
      typename G::ChunkBuilder builder = grid.chunk_builder(fill);
      {
        const RoundingScope scope(RoundingScope::Mode::upward);
        chunk(grid, c, builder, local);
      }
      grid.set_chunk(c, std::move(builder));
      blocks += local.blocks;
      cells += local.cells;
      prunings += local.prunings;
    });
    stats.block_evaluations += blocks;
    stats.cell_evaluations += cells;
    stats.tape_prunings += prunings;
    return grid;
  }

 private:
  struct Counters {
    std::int64_t blocks = 0, cells = 0, prunings = 0;
  };
  static constexpr int kTileCells = G::kTileCells;
  using TileValues = std::array<std::int32_t, static_cast<std::size_t>(kTileCells)>;

  // The boxes of blocks inside one chunk come from per-axis tables: the box of cells lo ≤ p < hi
  // is ∏ [low[i][lo_i], high[i][hi_i]] (chunk-relative indices), computed once per chunk.
  // Inside tiles, the blocks of side 2^level are aligned, so the box of the block whose first cell
  // is c (chunk-relative) is ∏ block[level][i][c_i], the same two ends as box(c, min(c + 2^level,
  // extent)), looked up instead of recomputed for each of the millions of blocks and cells.
  struct Edges {
    std::array<std::array<double, G::kChunkSide + 1>, n> low, high;
    std::array<std::array<std::array<Interval, G::kChunkSide>, n>, 4> block;
    IBox<n> box(const Index<n>& lo, const Index<n>& hi) const noexcept {
      IBox<n> b;
      for (int i = 0; i < n; ++i) {
        b[i] = Interval::raw(low[static_cast<std::size_t>(i)][static_cast<std::size_t>(lo[i])],
                             high[static_cast<std::size_t>(i)][static_cast<std::size_t>(hi[i])]);
      }
      return b;
    }
    void fill_blocks(const Index<n>& extent) noexcept {
      for (std::size_t level = 0; level < block.size(); ++level) {
        for (int i = 0; i < n; ++i) {
          const auto e = static_cast<std::size_t>(extent[i]);
          auto& row = block[level][static_cast<std::size_t>(i)];
          for (std::size_t c = 0; c < row.size(); ++c) {  // beyond the extent: never used
            row[c] = c < e ? Interval::raw(low[static_cast<std::size_t>(i)][c],
                                           high[static_cast<std::size_t>(i)]
                                               [std::min(c + (std::size_t{1} << level), e)])
                           : Interval::raw(0.0, 0.0);
          }
        }
      }
    }
  };

  // Runs inside RoundingScope(upward); not inlined so no arithmetic crosses the mode switch.
  [[gnu::noinline]] void chunk(const Grid<n>& grid, const Index<n>& c,
                               typename G::ChunkBuilder& builder, Counters& count) const {
    IntervalKernel<n> kernel(tape_.size());
    Index<n> base, extent;
    for (int i = 0; i < n; ++i) {
      base[i] = c[i] * G::kChunkSide;
      extent[i] = std::min<std::int64_t>(G::kChunkSide, frame_.size[i] - base[i]);
    }
    Edges edges;
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k <= extent[i]; ++k) {
        const auto [lo, hi] = rule_.edges(frame_, i, base[i] + k);
        edges.low[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = lo;
        edges.high[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = hi;
      }
    }
    // Tapes are copied only when pruned (a copy allocates).
    Tape<n> chunk_pruned;
    const Tape<n>* chunk_tape = &tape_;
    Interval chunk_x = Interval::whole();
    if (options_.prune) {
      const IBox<n> box = edges.box(Index<n>{}, extent);
      std::int32_t v;
      ++count.blocks;
      chunk_x = kernel(tape_, box);
      if (rule_.uniform(chunk_x, v)) {
        for (int t = 0; t < G::kTilesPerChunk; ++t) builder.set_uniform(t, v);
        return;
      }
      if (worth_pruning(tape_)) {
        chunk_pruned = tape_.prune(box);
        chunk_tape = &chunk_pruned;
        ++count.prunings;
      }
    }
    edges.fill_blocks(extent);
    TileValues values;
    const auto scratch = std::make_unique<Scratch>();
    std::array<std::uint8_t, static_cast<std::size_t>(kTileCells)> mask;
    std::array<std::uint8_t, static_cast<std::size_t>(kTileCells)> all_inside;
    all_inside.fill(1);
    // The tiles inside the grid, evaluated as one batch.
    int tiles = 0;
    for (int t = 0; t < G::kTilesPerChunk; ++t) {
      Index<n> tlo, thi;
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        tlo[i] = ((t >> (3 * i)) & 7) * G::kTileSide;
        thi[i] = std::min<std::int64_t>(tlo[i] + G::kTileSide, extent[i]);
        inside = inside && tlo[i] < extent[i];
      }
      if (!inside) continue;  // the tile lies beyond the grid: it keeps the fill value
      scratch->tile_index[static_cast<std::size_t>(tiles)] = t;
      scratch->boxes[static_cast<std::size_t>(tiles++)] = edges.box(tlo, thi);
    }
    if (options_.prune) {
      count.blocks += tiles;
      kernel(*chunk_tape,
             std::span<const IBox<n>>(scratch->boxes.data(), static_cast<std::size_t>(tiles)),
             std::span<Interval>(scratch->tile_x.data(), static_cast<std::size_t>(tiles)));
    }
    for (int j = 0; j < tiles; ++j) {
      const int t = scratch->tile_index[static_cast<std::size_t>(j)];
      Index<n> tlo;
      bool whole = true;
      for (int i = 0; i < n; ++i) {
        tlo[i] = ((t >> (3 * i)) & 7) * G::kTileSide;
        whole = whole && tlo[i] + G::kTileSide <= extent[i];
      }
      Tape<n> tile_pruned;
      const Tape<n>* tile_tape = chunk_tape;
      Interval tile_x = chunk_x;
      if (options_.prune) {
        std::int32_t v;
        tile_x = scratch->tile_x[static_cast<std::size_t>(j)];
        if (rule_.uniform(tile_x, v)) {
          builder.set_uniform(t, v);
          continue;
        }
        if (worth_pruning(*chunk_tape)) {
          Index<n> thi;
          for (int i = 0; i < n; ++i)
            thi[i] = std::min<std::int64_t>(tlo[i] + G::kTileSide, extent[i]);
          tile_pruned = chunk_tape->prune(edges.box(tlo, thi));
          tile_tape = &tile_pruned;
          ++count.prunings;
        }
      }
      values.fill(0);
      const std::uint8_t* in_grid = all_inside.data();
      if (!whole) {
        grid.in_grid_mask(c, t, mask);
        in_grid = mask.data();
      }
      tile(kernel, *tile_tape, edges, tlo, extent, whole, tile_x, values, in_grid, *scratch, count);
      builder.set_values(
          t, values, std::span<const std::uint8_t>(in_grid, static_cast<std::size_t>(kTileCells)));
    }
  }

  // Per tile scratch: the blocks of one level waiting to be refined, and a batch of boxes.
  struct Pending {
    std::array<int, static_cast<std::size_t>(kTileCells)>
        corner;  // offset of the block's first cell
    std::array<Interval, static_cast<std::size_t>(kTileCells)> x;  // enclosure on the block
    int size = 0;
  };
  struct Scratch {
    Pending a, b;
    std::array<IBox<n>, static_cast<std::size_t>(kTileCells)> boxes;
    std::array<Interval, static_cast<std::size_t>(kTileCells)> results;
    std::array<int, static_cast<std::size_t>(kTileCells)> where;
    std::array<int, static_cast<std::size_t>(kTileCells)>
        tile_index;  // the chunk's tiles in the grid
    std::array<Interval, static_cast<std::size_t>(kTileCells)> tile_x;  // and their enclosures
  };

  // The aligned blocks of side 2^child inside one of side 2^parent: their first cells' offsets
  // in the tile's 8ⁿ values, relative to the parent's first cell (also the cells of a block:
  // child 0). Offset k of a tile has local coordinates (k >> 3i) & 7.
  static const std::vector<int>& sub_blocks(int parent, int child) {
    static const auto table = [] {
      std::array<std::array<std::vector<int>, 4>, 4> t;
      for (int p = 0; p < 4; ++p) {
        for (int c = 0; c <= p; ++c) {
          const int per_axis = 1 << (p - c);
          for (int j = 0; j < (1 << ((p - c) * n)); ++j) {
            int k = 0;
            for (int i = n - 1; i >= 0; --i)
              k = k * 8 + ((j >> ((p - c) * i)) & (per_axis - 1)) * (1 << c);
            t[static_cast<std::size_t>(p)][static_cast<std::size_t>(c)].push_back(k);
          }
        }
      }
      return t;
    }();
    return table[static_cast<std::size_t>(parent)][static_cast<std::size_t>(child)];
  }

  // The levels a tile is refined through after the tile itself (level 3): 4ⁿ blocks, 2ⁿ blocks,
  // cells. Without pruning: cells at once.
  static constexpr std::array<int, 3> kLevels = {2, 1, 0};

  // Fills a tile the tile-level evaluation (x) did not decide. Level by level the blocks still
  // open are collected, evaluated as one batch, and those the rule decides are filled; a block
  // whose parent's enclosure already shows that no part of it can be decided (deep in a CDR's
  // band, say) is not evaluated but refined at once.
  void tile(IntervalKernel<n>& kernel, const Tape<n>& tape, const Edges& edges,
            const Index<n>& origin, const Index<n>& extent, bool whole, Interval x,
            TileValues& values, const std::uint8_t* in_grid, Scratch& s, Counters& count) const {
    Pending* open = &s.a;
    Pending* next = &s.b;
    next->size = 0;
    open->size = 1;
    open->corner[0] = 0;
    open->x[0] = x;
    int parent = 3;
    // Chunk-relative first cell of the tile, and the extent on each axis (the whole tile when it
    // is whole: no block of it lies beyond the grid).
    std::array<int, static_cast<std::size_t>(n)> first, limit;
    for (int i = 0; i < n; ++i) {
      first[static_cast<std::size_t>(i)] = static_cast<int>(origin[i]);
      limit[static_cast<std::size_t>(i)] = whole ? G::kChunkSide : static_cast<int>(extent[i]);
    }
    for (std::size_t step = options_.prune ? 0 : kLevels.size() - 1; step < kLevels.size();
         ++step) {
      const int level = kLevels[step];
      const auto& rows = edges.block[static_cast<std::size_t>(level)];
      const std::vector<int>& children = sub_blocks(parent, level);
      int m = 0;
      for (int j = 0; j < open->size; ++j) {
        const int base = open->corner[static_cast<std::size_t>(j)];
        const Interval px = open->x[static_cast<std::size_t>(j)];
        const bool evaluate = level == 0 || rule_.may_decide(px);
        for (const int d : children) {
          const int k = base + d;
          IBox<n>& box = s.boxes[static_cast<std::size_t>(m)];
          bool beyond = false;
#pragma GCC unroll 4
          for (int i = 0; i < n; ++i) {
            const int lo = first[static_cast<std::size_t>(i)] + ((k >> (3 * i)) & 7);
            beyond |= lo >= limit[static_cast<std::size_t>(i)];
            box[i] = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(lo)];
          }
          if (beyond || (level == 0 && !in_grid[k])) continue;
          if (!evaluate) {  // refine without evaluating
            next->corner[static_cast<std::size_t>(next->size)] = k;
            next->x[static_cast<std::size_t>(next->size++)] = px;
            continue;
          }
          s.where[static_cast<std::size_t>(m++)] = k;
        }
      }
      const auto batch = static_cast<std::size_t>(m);
      kernel(tape, std::span<const IBox<n>>(s.boxes.data(), batch),
             std::span<Interval>(s.results.data(), batch));
      if (level == 0) {
        count.cells += m;
        for (int j = 0; j < m; ++j) {
          values[static_cast<std::size_t>(s.where[static_cast<std::size_t>(j)])] =
              rule_.cell(s.results[static_cast<std::size_t>(j)]);
        }
        return;
      }
      count.blocks += m;
      const std::vector<int>& cells = sub_blocks(level, 0);
      for (int j = 0; j < m; ++j) {
        std::int32_t v;
        const int k = s.where[static_cast<std::size_t>(j)];
        if (rule_.uniform(s.results[static_cast<std::size_t>(j)], v)) {
          for (const int c : cells)
            values[static_cast<std::size_t>(k + c)] = v;  // padding is masked later
        } else {
          next->corner[static_cast<std::size_t>(next->size)] = k;
          next->x[static_cast<std::size_t>(next->size++)] = s.results[static_cast<std::size_t>(j)];
        }
      }
      std::swap(open, next);
      next->size = 0;
      parent = level;
      if (open->size == 0) return;
    }
  }

  static Index<n> plus_one(Index<n> p) noexcept {
    for (int i = 0; i < n; ++i) ++p[i];
    return p;
  }
  // The index of cell p in the 8ⁿ values of the tile whose first cell is `origin`.
  static int offset(const Index<n>& p, const Index<n>& origin) noexcept {
    int k = 0;
    for (int i = n - 1; i >= 0; --i) k = k * 8 + static_cast<int>(p[i] - origin[i]);
    return k;
  }

  const Tape<n>& tape_;
  const Frame<n>& frame_;
  const Rule& rule_;
  const ConvertOptions& options_;
};

/// An image of the shape on `frame`: `image` (its kind's fields set, e.g. a CDR's quantisation)
/// with the frame, the surround and the grid rasterised by `rule`, and the statistics.
template <int n, class Rule, class Image>
Converted<Image> rasterize_image(const Shape<n>& shape, const Frame<n>& frame, const Rule& rule,
                                 int value_bytes, std::int32_t surround,
                                 const ConvertOptions& options, Image image) {
  Converted<Image> result{std::move(image), {}};
  result.image.frame = frame;
  result.image.surround = surround;
  result.image.grid = Rasterizer<n, Rule>(shape.tape(), frame, rule, options)
                          .run(value_bytes, surround, result.stats);
  return result;
}

/// The rule boxes, as the two ends of the per-axis ranges. For the block of cells lo ≤ p < hi
/// along axis i the box is [edges(i, lo).first, edges(i, hi).second]:
///   CentreBoxes (BIR, CDR): the hull of the cells' centres, first = centre(k).lo and
///     second = centre(k − 1).hi;
///   CellBoxes (TIR): the cells themselves, first = RD(o + σk), second = RU(o + σk).
/// Inside RoundingScope(upward).
template <int n>
struct CentreBoxes {
  std::pair<double, double> edges(const Frame<n>& f, int i, std::int64_t k) const noexcept {
    const double o = f.origin[i];
    return {upward::affine(o, f.sigma, static_cast<double>(k) + 0.5).lo,
            upward::affine(o, f.sigma, static_cast<double>(k) - 0.5).hi};
  }
};
template <int n>
struct CellBoxes {
  std::pair<double, double> edges(const Frame<n>& f, int i, std::int64_t k) const noexcept {
    const Interval e = upward::affine(f.origin[i], f.sigma, static_cast<double>(k));
    return {e.lo, e.hi};
  }
};

/// Whether the shape's bounding box certifies an exterior (true) or interior (false) surround for
/// `frame` (see certified_surround for margin and strict), or neither.
template <int n>
std::optional<bool> certifiable_surround(const Shape<n>& shape, const Frame<n>& frame,
                                         double margin, bool strict);

/// The surround the shape's bounding box certifies (see convert.hpp), or throws. `margin` is the
/// distance the surround claims from the outside cells' centres (CDR: rad(m)); `strict` asks the
/// box to stay strictly inside the domain (TIR: the outside cells' closed boxes are claimed);
/// outside / inside are the values to return for an exterior / interior surround.
template <int n>
std::int32_t certified_surround(const Shape<n>& shape, const Frame<n>& frame, double margin,
                                bool strict, std::int32_t outside, std::int32_t inside,
                                const char* kind);

}  // namespace cedar::detail
