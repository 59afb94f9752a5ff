// SPEC §6.6, seed §5.2: TIR → BIR by dilation. Repeat until no 0 remains: P± = the 0-cells
// face-adjacent to a ±1 cell (cells outside the domain have the surround value and count);
// cells in P⁺∖P⁻ become +1, in P⁻∖P⁺ become −1, in P⁺∩P⁻ a seeded pseudo-random choice; then
// −1 → 1 (interior) and +1 → 0. An image of only zeros takes the surround's class.
//
// The tie choice is a hash of the cell's linear index and the seed (not a shared random stream),
// and every round reads only the state of the round before, so the result is the same for any
// thread count and any order of work.
//
// Cost follows the band of zeros: only tiles holding zeros are kept (dense, one byte a cell), and
// a round visits only the tiles in which a cell changed in the round before, and their face
// neighbours — a tile is visited while the front passes it, not once per round.

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cedar/convert.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/quantize.hpp"
#include "core/window.hpp"

namespace cedar {
namespace {

/// splitmix64's finaliser: a bijective 64-bit mix.
constexpr std::uint64_t mix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15u;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9u;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBu;
  return x ^ (x >> 31);
}

template <int n>
class Dilation {
 public:
  using G = Grid<n>;
  static constexpr int kCells = G::kTileCells;
  static constexpr std::int8_t kPadding = 2;    // a tile's cells beyond the grid
  static constexpr std::int32_t kFixed = -1;    // a neighbour tile without zeros (±1 only)
  static constexpr std::int32_t kOutside = -2;  // a neighbour tile beyond the domain

  Dilation(const Tir<n>& tir, std::uint64_t seed, const ConvertOptions& options)
      : tir_(tir),
        options_(options),
        seed_key_(mix64(seed)),
        surround_(static_cast<std::int8_t>(tir.surround < 0   ? -1
                                           : tir.surround > 0 ? 1
                                                              : 0)),
        tiles_(tir.grid.tile_counts()),
        chunks_(tir.grid.chunk_counts()) {
    std::int64_t s = 1;
    for (int i = 0; i < n; ++i) {
      stride_[i] = s;
      s *= tir.frame.size[i];
    }
  }

  Grid<n> run() {
    collect();
    dilate();
    return output();
  }

 private:
  // ---- the working set: the tiles that hold zeros --------------------------------------------

  struct ChunkZeros {
    std::vector<int> tiles;          // tile indices inside the chunk
    std::vector<std::int8_t> cells;  // kCells per tile
  };

  void collect() {
    const std::int64_t chunk_count = tir_.grid.chunk_count();
    std::vector<ChunkZeros> found(static_cast<std::size_t>(chunk_count));
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, chunk_count, 1),
                      [&](const tbb::blocked_range<std::int64_t>& r) {
                        for (std::int64_t j = r.begin(); j < r.end(); ++j)
                          collect_chunk(detail::unlinear<n>(j, chunks_),
                                        found[static_cast<std::size_t>(j)]);
                      });
    chunk_table_.assign(static_cast<std::size_t>(chunk_count), -1);
    for (std::int64_t j = 0; j < chunk_count; ++j) {
      ChunkZeros& z = found[static_cast<std::size_t>(j)];
      if (z.tiles.empty()) continue;
      const auto table = static_cast<std::int32_t>(tile_slots_.size() / G::kTilesPerChunk);
      chunk_table_[static_cast<std::size_t>(j)] = table;
      tile_slots_.resize(tile_slots_.size() + G::kTilesPerChunk, -1);
      const Index<n> c = detail::unlinear<n>(j, chunks_);
      for (std::size_t k = 0; k < z.tiles.size(); ++k) {
        const int t = z.tiles[k];
        const auto slot = static_cast<std::int32_t>(slot_tile_.size());
        tile_slots_[static_cast<std::size_t>(table) * G::kTilesPerChunk +
                    static_cast<std::size_t>(t)] = slot;
        Index<n> tile;
        for (int i = 0; i < n; ++i) tile[i] = c[i] * G::kChunkTiles + ((t >> (3 * i)) & 7);
        slot_tile_.push_back(tile);
        std::int32_t zeros = 0;
        for (int q = 0; q < kCells; ++q)
          zeros += z.cells[k * kCells + static_cast<std::size_t>(q)] == 0;
        zeros_.push_back(zeros);
      }
      cells_.insert(cells_.end(), z.cells.begin(), z.cells.end());
      z = ChunkZeros{};
    }
    const auto slots = slot_tile_.size();
    neighbours_.resize(slots);
    for (std::size_t s = 0; s < slots; ++s) {
      for (int i = 0; i < n; ++i) {
        for (int side = 0; side < 2; ++side) {
          Index<n> t = slot_tile_[s];
          t[i] += side ? 1 : -1;
          neighbours_[s][static_cast<std::size_t>(2 * i + side)] =
              t[i] < 0 || t[i] >= tiles_[i] ? kOutside : slot_of(t);
        }
      }
    }
  }

  void collect_chunk(const Index<n>& c, ChunkZeros& z) const {
    std::int32_t v;
    if (tir_.grid.chunk_uniform(c, v) && v != 0) return;
    std::array<std::int32_t, kCells> values;
    std::array<std::uint8_t, kCells> mask;
    detail::for_each_tile_of_chunk<n>(tir_.grid, c, [&](int t, const Index<n>& tile) {
      if (tir_.grid.tile_uniform(tile) && tir_.grid.tile_value(tile) != 0) return;
      tir_.grid.read_tile(tile, values);
      tir_.grid.in_grid_mask(c, t, mask);
      bool zero = false;
      for (int q = 0; q < kCells; ++q)
        zero =
            zero || (mask[static_cast<std::size_t>(q)] && values[static_cast<std::size_t>(q)] == 0);
      if (!zero) return;
      z.tiles.push_back(t);
      for (int q = 0; q < kCells; ++q) {
        z.cells.push_back(mask[static_cast<std::size_t>(q)]
                              ? static_cast<std::int8_t>(values[static_cast<std::size_t>(q)])
                              : kPadding);
      }
    });
  }

  /// The working slot of an in-grid tile, or kFixed.
  std::int32_t slot_of(const Index<n>& t) const noexcept {
    std::int64_t chunk = 0;
    int local = 0;
    for (int i = n - 1; i >= 0; --i) {
      chunk = chunk * chunks_[i] + t[i] / G::kChunkTiles;
      local = local * G::kChunkTiles + static_cast<int>(t[i] % G::kChunkTiles);
    }
    const std::int32_t table = chunk_table_[static_cast<std::size_t>(chunk)];
    if (table < 0) return kFixed;
    const std::int32_t slot = tile_slots_[static_cast<std::size_t>(table) * G::kTilesPerChunk +
                                          static_cast<std::size_t>(local)];
    return slot < 0 ? kFixed : slot;
  }

  const std::int8_t* cells_of(std::int32_t slot) const noexcept {
    return cells_.data() + static_cast<std::size_t>(slot) * kCells;
  }

  // ---- the rounds --------------------------------------------------------------------------

  /// The value, in the current state, of the face neighbour (axis i, side) of cell q of a slot.
  std::int8_t neighbour(std::int32_t slot, int q, int i, int side) const noexcept {
    const int step = 1 << (3 * i);
    const int l = (q >> (3 * i)) & 7;
    std::int8_t v;
    if (side ? l < 7 : l > 0) {
      v = cells_of(slot)[side ? q + step : q - step];
    } else {
      const std::int32_t nb = neighbours_[static_cast<std::size_t>(slot)][2 * i + side];
      if (nb == kOutside) return surround_;
      const int across = side ? q - 7 * step : q + 7 * step;
      if (nb >= 0) {
        v = cells_of(nb)[across];
      } else {
        Index<n> p;
        Index<n> t = slot_tile_[static_cast<std::size_t>(slot)];
        t[i] += side ? 1 : -1;
        for (int a = 0; a < n; ++a) p[a] = t[a] * G::kTileSide + ((across >> (3 * a)) & 7);
        v = static_cast<std::int8_t>(tir_.grid.get(p));
      }
    }
    return v == kPadding ? surround_ : v;  // a padding cell lies outside the domain
  }

  std::int8_t tie(std::int32_t slot, int q) const noexcept {
    const Index<n>& t = slot_tile_[static_cast<std::size_t>(slot)];
    std::uint64_t linear = 0;
    for (int i = 0; i < n; ++i) {
      const std::int64_t p = t[i] * G::kTileSide + ((q >> (3 * i)) & 7);
      linear += static_cast<std::uint64_t>(p * stride_[i]);
    }
    return (mix64(seed_key_ ^ linear) & 1u) ? 1 : -1;
  }

  /// One round for one slot: writes its next state to `next`; returns the cells decided.
  int step(std::int32_t slot, std::int8_t* next) const noexcept {
    const std::int8_t* now = cells_of(slot);
    std::copy(now, now + kCells, next);
    int decided = 0;
    for (int q = 0; q < kCells; ++q) {
      if (now[q] != 0) continue;
      bool plus = false, minus = false;
      for (int i = 0; i < n; ++i) {
        for (int side = 0; side < 2; ++side) {
          const std::int8_t v = neighbour(slot, q, i, side);
          plus = plus || v == 1;
          minus = minus || v == -1;
        }
      }
      if (!plus && !minus) continue;
      next[q] = plus && minus ? tie(slot, q) : plus ? 1 : -1;
      ++decided;
    }
    return decided;
  }

  void dilate() {
    const auto slots = static_cast<std::int32_t>(slot_tile_.size());
    std::int64_t remaining = 0;
    for (const std::int32_t z : zeros_) remaining += z;
    const std::int64_t initial = remaining;
    std::vector<std::int32_t> active(static_cast<std::size_t>(slots));
    for (std::int32_t s = 0; s < slots; ++s) active[static_cast<std::size_t>(s)] = s;
    std::vector<std::uint32_t> stamp(static_cast<std::size_t>(slots), 0);
    std::vector<std::int8_t> next;
    std::vector<int> decided;
    std::uint32_t round = 0;
    while (!active.empty()) {
      ++round;
      const std::size_t count = active.size();
      next.resize(count * kCells);
      decided.assign(count, 0);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 8),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t j = r.begin(); j < r.end(); ++j)
                            decided[j] = step(active[j], next.data() + j * kCells);
                        });
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t j = r.begin(); j < r.end(); ++j) {
                            if (decided[j] == 0) continue;
                            const auto s = static_cast<std::size_t>(active[j]);
                            std::copy(next.data() + j * kCells, next.data() + (j + 1) * kCells,
                                      cells_.data() + s * kCells);
                            zeros_[s] -= decided[j];
                          }
                        });
      std::vector<std::int32_t> following;
      const auto visit = [&](std::int32_t s) {
        if (s < 0 || stamp[static_cast<std::size_t>(s)] == round ||
            zeros_[static_cast<std::size_t>(s)] == 0)
          return;
        stamp[static_cast<std::size_t>(s)] = round;
        following.push_back(s);
      };
      for (std::size_t j = 0; j < count; ++j) {
        if (decided[j] == 0) continue;
        remaining -= decided[j];
        visit(active[j]);
        for (const std::int32_t nb : neighbours_[static_cast<std::size_t>(active[j])]) visit(nb);
      }
      std::sort(following.begin(), following.end());
      active = std::move(following);
      if (options_.exec.progress && initial > 0)
        options_.exec.progress(1.0 - static_cast<double>(remaining) / static_cast<double>(initial));
    }
    // Zeros no ±1 cell reaches (only when the surround is 0 and every cell is 0): the surround's
    // class, exterior when it has none.
    if (remaining > 0) {
      const std::int8_t v = surround_ < 0 ? -1 : 1;
      for (std::int8_t& c : cells_) c = c == 0 ? v : c;
    }
  }

  // ---- the BIR -----------------------------------------------------------------------------

  Grid<n> output() const {
    const std::int32_t fill = tir_.surround < 0 ? 1 : 0;
    Grid<n> grid(tir_.frame.size, 1, fill);
    Exec quiet;  // progress was reported by the rounds
    quiet.cancel = options_.exec.cancel;
    detail::parallel_chunks(grid.chunk_count(), quiet, [&](std::int64_t j) {
      const Index<n> c = detail::unlinear<n>(j, chunks_);
      typename G::ChunkBuilder builder = grid.chunk_builder(fill);
      std::int32_t v;
      const bool working = chunk_table_[static_cast<std::size_t>(j)] >= 0;
      if (!working && tir_.grid.chunk_uniform(c, v)) {
        builder = grid.chunk_builder(v < 0 ? 1 : 0);
      } else {
        std::array<std::int32_t, kCells> values;
        std::array<std::uint8_t, kCells> mask;
        detail::for_each_tile_of_chunk<n>(tir_.grid, c, [&](int t, const Index<n>& tile) {
          const std::int32_t slot = working ? slot_of(tile) : kFixed;
          if (slot < 0 && tir_.grid.tile_uniform(tile)) {
            builder.set_uniform(t, tir_.grid.tile_value(tile) < 0 ? 1 : 0);
            return;
          }
          if (slot >= 0) {
            const std::int8_t* cells = cells_of(slot);
            for (int q = 0; q < kCells; ++q) values[static_cast<std::size_t>(q)] = cells[q] < 0;
          } else {
            tir_.grid.read_tile(tile, values);
            for (std::int32_t& x : values) x = x < 0 ? 1 : 0;
          }
          tir_.grid.in_grid_mask(c, t, mask);
          builder.set_values(t, values, mask);
        });
      }
      grid.set_chunk(c, std::move(builder));
    });
    return grid;
  }

  const Tir<n>& tir_;
  const ConvertOptions& options_;
  const std::uint64_t seed_key_;
  const std::int8_t surround_;
  const Index<n> tiles_;
  const Index<n> chunks_;
  Index<n> stride_{};
  std::vector<std::int32_t> chunk_table_;  // per chunk: its table in tile_slots_, or −1
  std::vector<std::int32_t> tile_slots_;   // kTilesPerChunk per table: slot, or −1
  std::vector<Index<n>> slot_tile_;        // per slot: the tile
  std::vector<std::int8_t> cells_;         // per slot: kCells values (−1, 0, +1, kPadding)
  std::vector<std::int32_t> zeros_;        // per slot: zeros left
  std::vector<std::array<std::int32_t, 2 * n>> neighbours_;  // per slot and face
};

}  // namespace

template <int n>
Bir<n> to_bir(const Tir<n>& tir, const ConvertOptions& options) {
  Bir<n> out;
  out.frame = tir.frame;
  out.surround = tir.surround == -1 ? 1 : 0;
  detail::in_arena(options.exec, [&] { out.grid = Dilation<n>(tir, options.seed, options).run(); });
  return out;
}

template Bir<1> to_bir<1>(const Tir<1>&, const ConvertOptions&);
template Bir<2> to_bir<2>(const Tir<2>&, const ConvertOptions&);
template Bir<3> to_bir<3>(const Tir<3>&, const ConvertOptions&);
template Bir<4> to_bir<4>(const Tir<4>&, const ConvertOptions&);

}  // namespace cedar
