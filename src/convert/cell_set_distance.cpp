// SPEC §6.1: the cell-set distance kernel (see cell_set_distance.hpp for the method), and the
// coarsening conversion of SPEC §6.2 / §6.3 built on it.

#include "cell_set_distance.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <mutex>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "cedar/detail/format.hpp"
#include "cedar/detail/interval_upward.hpp"
#include "cedar/error.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/quantize.hpp"

namespace cedar::detail {
namespace {

std::int64_t power(std::int64_t base, int exponent) noexcept {
  std::int64_t r = 1;
  for (int i = 0; i < exponent; ++i) r *= base;
  return r;
}

/// ⌈√s⌉ for s ≥ 0 (exact, integer).
std::int64_t ceil_sqrt(std::int64_t s) noexcept {
  auto r = static_cast<std::int64_t>(std::sqrt(static_cast<double>(s)));
  while (r > 0 && (r - 1) * (r - 1) >= s) --r;
  while (r * r < s) ++r;
  return r;
}

struct ClipBounds {
  double half_sigma_lo;  // RD(σ/2)
  double squared_up;     // RU(RU(Dmax / RD(σ/2))²)
};

// Inside RoundingScope(upward); not inlined so no arithmetic crosses the mode switch.
[[gnu::noinline]] ClipBounds clip_bounds(double sigma, double dmax) noexcept {
  sigma = upward::fence(sigma);
  dmax = upward::fence(dmax);
  // The fence keeps the compiler from rewriting dmax / −(−σ·½) as −(dmax / (−σ·½)), which
  // would round the quotient the wrong way.
  const double half = upward::fence(upward::mul_down(sigma, 0.5));
  const double ratio = dmax / half;
  const double squared = ratio * ratio;
  return {upward::fence(half), upward::fence(squared)};
}

}  // namespace

// ---- construction: validation and the fine image's class flags ---------------------------------

template <int n>
CellSetDistance<n>::CellSetDistance(const ImageBase<n>& fine, ValueClass cls, int k, double dmax)
    : fine_(fine), cls_(cls), k_(k), dmax_(dmax) {
  if (k < 1) {
    throw Error("cell-set distance: the coarsening factor k must be >= 1, got " +
                std::to_string(k));
  }
  if (!std::isfinite(dmax) || !(dmax > 0.0)) {
    throw Error("cell-set distance: the clip distance must be finite and > 0, got " +
                format_number(dmax));
  }
  if (fine.grid.size() != fine.frame.size)
    throw Error("cell-set distance: the fine image's grid does not match its frame");
  for (int i = 0; i < n; ++i) coarse_size_[i] = (fine.frame.size[i] + k - 1) / k;

  ClipBounds b;
  {
    const RoundingScope scope(RoundingScope::Mode::upward);
    b = clip_bounds(fine.frame.sigma, dmax);
  }
  half_sigma_lo_ = b.half_sigma_lo;
  // A = the smallest apron with (2A + 1)² ≥ S_clip.
  const double apron_limit = static_cast<double>(2 * kMaxApron + 1);
  if (!(b.half_sigma_lo > 0.0) || !(b.squared_up <= apron_limit * apron_limit)) {
    throw Error("cell-set distance: the clip distance " + format_number(dmax) + " is more than " +
                std::to_string(kMaxApron) + " fine cells of size " +
                format_number(fine.frame.sigma) + " (the limit of the band computation)");
  }
  clip_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(b.squared_up)));
  apron_ = ceil_sqrt(clip_) / 2;

  // The largest block side (coarse cells per axis) whose dense block fits.
  block_ = 0;
  for (const int side : {8, 4, 2, 1}) {
    const std::int64_t length = static_cast<std::int64_t>(side) * k + 2 * apron_;
    std::int64_t cells = 1;
    bool fits = true;
    for (int i = 0; i < n && fits; ++i) {
      fits = length <= kMaxBlockCells / cells;
      cells *= length;
    }
    if (fits) {
      block_ = side;
      break;
    }
  }
  if (block_ == 0) {
    throw Error("cell-set distance: one coarse cell with its apron spans " +
                std::to_string(static_cast<std::int64_t>(k) + 2 * apron_) +
                " fine cells per axis (k = " + std::to_string(k) + ", apron " +
                std::to_string(apron_) + " cells for the clip distance " + format_number(dmax) +
                "), more than the " + std::to_string(kMaxBlockCells) +
                " cells a block may hold in dimension " + std::to_string(n));
  }

  surround_flag_ = flag_of(fine.surround);
  const Grid<n>& grid = fine.grid;
  fine_chunks_ = grid.chunk_counts();
  const std::int64_t chunks = grid.chunk_count();
  chunk_flags_.assign(static_cast<std::size_t>(chunks), 0);
  tables_.resize(static_cast<std::size_t>(chunks));
  const Index<n> size = grid.size();
  constexpr std::uint8_t both = kInClass | kOutOfClass;
  constexpr int row_bytes = kTileCells / 8;
  tbb::parallel_for(
      tbb::blocked_range<std::int64_t>(0, chunks, 1),
      [&](const tbb::blocked_range<std::int64_t>& r) {
        std::vector<std::int32_t> values(static_cast<std::size_t>(kTileCells));
        for (std::int64_t idx = r.begin(); idx < r.end(); ++idx) {
          const Index<n> c = unlinear<n>(idx, fine_chunks_);
          bool edge = false;
          for (int i = 0; i < n; ++i) edge = edge || (c[i] + 1) * Grid<n>::kChunkSide > size[i];
          std::int32_t v;
          if (grid.chunk_uniform(c, v) && (!edge || flag_of(v) == surround_flag_)) {
            chunk_flags_[static_cast<std::size_t>(idx)] = flag_of(v);
            continue;
          }
          auto table = std::make_unique<ChunkTable>();
          std::uint8_t all = 0;
          for (int t = 0; t < kTileCells; ++t) {
            Index<n> ft;
            bool beyond = false, partial = false;
            for (int i = 0; i < n; ++i) {
              ft[i] = c[i] * Grid<n>::kChunkTiles + ((t >> (3 * i)) & 7);
              beyond = beyond || ft[i] * kTileSide >= size[i];
              partial = partial || (ft[i] + 1) * kTileSide > size[i];
            }
            std::uint8_t f;
            table->slot[static_cast<std::size_t>(t)] = -1;
            bool cells = false;
            if (beyond) {
              f = surround_flag_;
            } else if (grid.tile_uniform(ft)) {
              const std::int32_t u = grid.tile_value(ft);
              f = flag_of(u);
              // A tile reaching beyond the grid mixes in the surround's class.
              if (partial && f != surround_flag_) {
                std::fill(values.begin(), values.end(), u);
                cells = true;
              }
            } else {
              grid.read_tile(ft, values);
              cells = true;
            }
            if (cells) {
              f = 0;
              std::array<std::uint8_t, static_cast<std::size_t>(row_bytes)> bits{};
              for (int cell = 0; cell < kTileCells; ++cell) {
                bool inside = true;
                for (int i = 0; i < n && partial; ++i)
                  inside = inside && ft[i] * kTileSide + ((cell >> (3 * i)) & 7) < size[i];
                const std::uint8_t g =
                    inside ? flag_of(values[static_cast<std::size_t>(cell)]) : surround_flag_;
                f |= g;
                if (g == kInClass) bits[static_cast<std::size_t>(cell >> 3)] |= 1u << (cell & 7);
              }
              if (f == both) {
                table->slot[static_cast<std::size_t>(t)] =
                    static_cast<std::int32_t>(table->bits.size() / row_bytes);
                table->bits.insert(table->bits.end(), bits.begin(), bits.end());
              }
            }
            table->flags[static_cast<std::size_t>(t)] = f;
            all |= f;
          }
          chunk_flags_[static_cast<std::size_t>(idx)] = all;
          if (all == both) {
            table->bits.shrink_to_fit();
            tables_[static_cast<std::size_t>(idx)] = std::move(table);
          }
        }
      });
}

template <int n>
CellSetDistance<n>::~CellSetDistance() = default;

// ---- classification of coarse chunks and tiles -------------------------------------------------

template <int n>
const std::uint8_t* CellSetDistance<n>::fine_tile(const Index<n>& ft,
                                                  std::uint8_t& flags) const noexcept {
  Index<n> c;
  int local = 0;
  for (int i = n - 1; i >= 0; --i) {
    if (ft[i] < 0 || ft[i] >= fine_chunks_[i] * Grid<n>::kChunkTiles) {
      flags = surround_flag_;
      return nullptr;
    }
    c[i] = ft[i] / Grid<n>::kChunkTiles;
    local = local * 8 + static_cast<int>(ft[i] % Grid<n>::kChunkTiles);
  }
  const auto idx = static_cast<std::size_t>(linear<n>(c, fine_chunks_));
  const ChunkTable* table = tables_[idx].get();
  if (!table) {
    flags = chunk_flags_[idx];
    return nullptr;
  }
  flags = table->flags[static_cast<std::size_t>(local)];
  const std::int32_t slot = table->slot[static_cast<std::size_t>(local)];
  return slot < 0 ? nullptr
                  : table->bits.data() + static_cast<std::size_t>(slot) * (kTileCells / 8);
}

// OR of the flags of the fine tiles lo ≤ ft < hi, chunk by chunk (a chunk without a tile table
// answers for all its tiles at once).
template <int n>
std::uint8_t CellSetDistance<n>::fine_tiles_flags(const Index<n>& lo_in,
                                                  const Index<n>& hi_in) const noexcept {
  constexpr std::uint8_t both = kInClass | kOutOfClass;
  std::uint8_t f = 0;
  Index<n> lo = lo_in, hi = hi_in, clo, chi;
  for (int i = 0; i < n; ++i) {
    const std::int64_t end = fine_chunks_[i] * Grid<n>::kChunkTiles;
    if (lo[i] < 0 || hi[i] > end) f |= surround_flag_;
    lo[i] = std::max<std::int64_t>(lo[i], 0);
    hi[i] = std::min<std::int64_t>(hi[i], end);
    if (lo[i] >= hi[i]) return f;
    clo[i] = lo[i] / Grid<n>::kChunkTiles;
    chi[i] = (hi[i] - 1) / Grid<n>::kChunkTiles + 1;
  }
  for_each_index<n>(clo, chi, [&](const Index<n>& c) {
    const auto idx = static_cast<std::size_t>(linear<n>(c, fine_chunks_));
    const ChunkTable* table = tables_[idx].get();
    if (!table) {
      f |= chunk_flags_[idx];
      return f != both;
    }
    Index<n> tlo, thi;
    for (int i = 0; i < n; ++i) {
      const std::int64_t base = c[i] * Grid<n>::kChunkTiles;
      tlo[i] = std::max<std::int64_t>(lo[i], base) - base;
      thi[i] = std::min<std::int64_t>(hi[i], base + Grid<n>::kChunkTiles) - base;
    }
    for_each_index<n>(tlo, thi, [&](const Index<n>& t) {
      int local = 0;
      for (int i = n - 1; i >= 0; --i) local = local * 8 + static_cast<int>(t[i]);
      f |= table->flags[static_cast<std::size_t>(local)];
      return f != both;
    });
    return f != both;
  });
  return f;
}

// The same for the fine cells lo ≤ p < hi (the tiles' bits where a tile is mixed).
template <int n>
std::uint8_t CellSetDistance<n>::fine_cells_flags(const Index<n>& lo,
                                                  const Index<n>& hi) const noexcept {
  constexpr std::uint8_t both = kInClass | kOutOfClass;
  Index<n> tlo, thi;
  for (int i = 0; i < n; ++i) {
    tlo[i] = floor_div(lo[i], kTileSide);
    thi[i] = floor_div(hi[i] - 1, kTileSide) + 1;
  }
  std::uint8_t f = 0;
  for_each_index<n>(tlo, thi, [&](const Index<n>& ft) {
    std::uint8_t g;
    const std::uint8_t* bits = fine_tile(ft, g);
    if (!bits) {
      f |= g;
      return f != both;
    }
    // The part of the tile inside the box, in tile coordinates; rows along axis 0.
    Index<n> a, b;
    for (int i = 0; i < n; ++i) {
      a[i] = std::max<std::int64_t>(lo[i] - ft[i] * kTileSide, 0);
      b[i] = std::min<std::int64_t>(hi[i] - ft[i] * kTileSide, kTileSide);
    }
    const auto mask = static_cast<std::uint8_t>(((1u << b[0]) - 1) & ~((1u << a[0]) - 1));
    Index<n> rb = b;
    rb[0] = a[0] + 1;
    for_each_index<n>(a, rb, [&](const Index<n>& p) {
      int row = 0;
      for (int i = n - 1; i >= 1; --i) row = row * 8 + static_cast<int>(p[i]);
      const std::uint8_t byte = bits[row];
      if (byte & mask) f |= kInClass;
      if (~byte & mask) f |= kOutOfClass;
      return f != both;
    });
    return f != both;
  });
  return f;
}

template <int n>
typename CellSetDistance<n>::Kind CellSetDistance<n>::chunk_kind(const Index<n>& c) const noexcept {
  constexpr std::uint8_t both = kInClass | kOutOfClass;
  constexpr std::int64_t side = Grid<n>::kChunkSide;
  std::uint8_t f = 0;
  Index<n> lo, hi;
  for (int i = 0; i < n; ++i) {
    // The fine cells the chunk's blocks read, [64k·c − A, 64k·(c + 1) + A), in fine chunks.
    lo[i] = floor_div(side * k_ * c[i] - apron_, side);
    hi[i] = floor_div(side * k_ * (c[i] + 1) + apron_ - 1, side) + 1;
    if (lo[i] < 0 || hi[i] > fine_chunks_[i]) f |= surround_flag_;
    lo[i] = std::max<std::int64_t>(lo[i], 0);
    hi[i] = std::min<std::int64_t>(hi[i], fine_chunks_[i]);
  }
  for_each_index<n>(lo, hi, [&](const Index<n>& fc) {
    f |= chunk_flags_[static_cast<std::size_t>(linear<n>(fc, fine_chunks_))];
    return f != both;
  });
  return kind_of(f);
}

template <int n>
typename CellSetDistance<n>::Kind CellSetDistance<n>::tile_kind(const Index<n>& t) const noexcept {
  Index<n> lo, hi;
  for (int i = 0; i < n; ++i) {
    lo[i] = floor_div(kTileSide * k_ * t[i] - apron_, kTileSide);
    hi[i] = floor_div(kTileSide * k_ * (t[i] + 1) + apron_ - 1, kTileSide) + 1;
  }
  const Kind coarse = kind_of(fine_tiles_flags(lo, hi));
  if (coarse != Kind::mixed) return coarse;
  // The tiles do not decide: look at the very cells the tile's blocks read.
  for (int i = 0; i < n; ++i) {
    lo[i] = kTileSide * k_ * t[i] - apron_;
    hi[i] = kTileSide * k_ * (t[i] + 1) + apron_;
  }
  return kind_of(fine_cells_flags(lo, hi));
}

// ---- one dense block -----------------------------------------------------------------------

// The block's fine cells origin ≤ p < origin + L as bits: line j (the cells with coordinates
// p₁..pₙ₋₁ along axes 1..n−1, j = Σ pᵢ·L^(i−1)) holds words() 64-bit words, bit x of the line set
// when cell x of it belongs to C. Built row by row from the fine tiles' bits.
template <int n>
void CellSetDistance<n>::fill_block(const Index<n>& origin, std::int64_t side,
                                    Workspace& ws) const {
  const std::int64_t words = (side + 63) / 64;
  ws.bits.assign(static_cast<std::size_t>(power(side, n - 1) * words), 0);
  Index<n> tlo, thi;
  for (int i = 0; i < n; ++i) {
    tlo[i] = floor_div(origin[i], kTileSide);
    thi[i] = floor_div(origin[i] + side - 1, kTileSide) + 1;
  }
  for_each_index<n>(tlo, thi, [&](const Index<n>& ft) {
    std::uint8_t f;
    const std::uint8_t* bits = fine_tile(ft, f);
    if (!bits && f != kInClass) return true;  // no cell of C: the bits stay 0
    // The part of the tile inside the block, in block coordinates; rows along axis 0.
    Index<n> lo, hi;
    for (int i = 0; i < n; ++i) {
      lo[i] = std::max<std::int64_t>(ft[i] * kTileSide, origin[i]) - origin[i];
      hi[i] = std::min<std::int64_t>((ft[i] + 1) * kTileSide, origin[i] + side) - origin[i];
    }
    const std::int64_t run = hi[0] - lo[0];
    const std::int64_t x0 = origin[0] + lo[0] - ft[0] * kTileSide;  // first cell in the tile row
    const std::uint64_t run_mask = (std::uint64_t{1} << run) - 1;   // run ≤ 8
    const std::int64_t word = lo[0] >> 6, shift = lo[0] & 63;
    Index<n> row_hi = hi;
    row_hi[0] = lo[0] + 1;
    for_each_index<n>(lo, row_hi, [&](const Index<n>& p) {
      std::uint64_t v = run_mask;
      if (bits) {
        int row = 0;
        for (int i = n - 1; i >= 1; --i)
          row = row * 8 + static_cast<int>(origin[i] + p[i] - ft[i] * kTileSide);
        v &= static_cast<std::uint64_t>(bits[row]) >> x0;
      }
      std::int64_t line = 0;
      for (int i = n - 1; i >= 1; --i) line = line * side + p[i];
      std::uint64_t* w = ws.bits.data() + line * words + word;
      w[0] |= v << shift;
      if (shift + run > 64) w[1] |= v >> (64 - shift);
      return true;
    });
    return true;
  });
}

// The exact clipped S of the block^n coarse cells first ≤ q < first + block, into ws.out
// (axis 0 fastest).
template <int n>
void CellSetDistance<n>::block(const Index<n>& first, Workspace& ws) const {
  const std::int64_t b = block_, k = k_, a = apron_, clip = clip_;
  const std::int64_t side = b * k + 2 * a;  // L
  const std::int64_t words = (side + 63) / 64;
  Index<n> origin;
  for (int i = 0; i < n; ++i) origin[i] = k * first[i] - a;
  fill_block(origin, side, ws);

  // Query q of the block sits at the doubled position X_q = k(2q + 1) + 2A from the block's
  // origin; its nearest cells on the left are p ≤ k·q + A + ⌊(k − 1)/2⌋, on the right
  // p ≥ k·q + A + ⌊k/2⌋ (X odd: the cell containing it; X even: the two cells sharing it).
  std::array<std::int64_t, 8> x{}, left_end{}, right_end{};
  for (std::int64_t q = 0; q < b; ++q) {
    x[static_cast<std::size_t>(q)] = k * (2 * q + 1) + 2 * a;
    left_end[static_cast<std::size_t>(q)] = k * q + a + (k - 1) / 2;
    right_end[static_cast<std::size_t>(q)] = k * q + a + k / 2;
  }
  // The bits of a full line (all L cells in C).
  const std::uint64_t last_word =
      side % 64 == 0 ? ~std::uint64_t{0} : (std::uint64_t{1} << (side % 64)) - 1;

  // Pass 0 (axis 0): the nearest C cell on each side of each query, from the line's bits.
  const std::int64_t lines0 = power(side, n - 1);
  ws.a.resize(static_cast<std::size_t>(b * lines0));
  for (std::int64_t line = 0; line < lines0; ++line) {
    const std::uint64_t* w = ws.bits.data() + line * words;
    std::int64_t* out = ws.a.data() + line * b;
    bool none = true, full = true;
    for (std::int64_t j = 0; j < words; ++j) {
      none = none && w[j] == 0;
      full = full && w[j] == (j + 1 < words ? ~std::uint64_t{0} : last_word);
    }
    if (none || full) {
      std::fill(out, out + b, none ? clip : std::int64_t{0});
      continue;
    }
    for (std::int64_t q = 0; q < b; ++q) {
      const std::int64_t xq = x[static_cast<std::size_t>(q)];
      std::int64_t best = clip;
      // The last set bit at or before left_end: the nearest C cell p ≤ left_end, gap X − 2p − 2.
      const std::int64_t le = left_end[static_cast<std::size_t>(q)];
      std::int64_t j = le >> 6;
      std::uint64_t m = w[j] & (~std::uint64_t{0} >> (63 - (le & 63)));
      while (m == 0 && j > 0) m = w[--j];
      if (m != 0) {
        const std::int64_t p = 64 * j + 63 - std::countl_zero(m);
        const std::int64_t gap = std::max<std::int64_t>(0, xq - 2 * p - 2);
        best = std::min(best, gap * gap);
      }
      // The first set bit at or after right_end: the nearest C cell p ≥ right_end, gap 2p − X.
      const std::int64_t re = right_end[static_cast<std::size_t>(q)];
      j = re >> 6;
      m = w[j] & (~std::uint64_t{0} << (re & 63));
      while (m == 0 && j + 1 < words) m = w[++j];
      if (m != 0) {
        const std::int64_t p = 64 * j + std::countr_zero(m);
        const std::int64_t gap = std::max<std::int64_t>(0, 2 * p - xq);
        best = std::min(best, gap * gap);
      }
      out[q] = best;
    }
  }

  // Passes 1..n−1: min over p of F(p) + min over Y ∈ {2p, 2p+1, 2p+2} of (X − Y)², as the lower
  // envelope of the parabolas (X − Y)² + G(Y) over the doubled positions Y = 0..2L, with
  // G(2j + 1) = F(j) and G(2j) = min(F(j − 1), F(j)); values ≥ S_clip are absent.
  std::vector<std::int64_t>* in = &ws.a;
  std::vector<std::int64_t>* out = &ws.b;
  const std::int64_t positions = 2 * side + 1;
  ws.line.resize(static_cast<std::size_t>(side));
  ws.envelope.resize(static_cast<std::size_t>(positions));
  ws.sites.resize(static_cast<std::size_t>(positions));
  ws.starts.resize(static_cast<std::size_t>(positions));
  std::int64_t* g = ws.envelope.data();
  std::int64_t* sites = ws.sites.data();
  std::int64_t* starts = ws.starts.data();
  for (int axis = 1; axis < n; ++axis) {
    const std::int64_t inner = power(b, axis);             // processed axes before this one
    const std::int64_t outer = power(side, n - 1 - axis);  // unprocessed axes after it
    out->resize(static_cast<std::size_t>(inner * b * outer));
    for (std::int64_t o = 0; o < outer; ++o) {
      for (std::int64_t w = 0; w < inner; ++w) {
        const std::int64_t* src = in->data() + w + inner * side * o;
        std::int64_t* dst = out->data() + w + inner * b * o;
        bool any = false, all_zero = true;
        for (std::int64_t p = 0; p < side; ++p) {
          const std::int64_t v = src[inner * p];
          ws.line[static_cast<std::size_t>(p)] = v;
          any = any || v < clip;
          all_zero = all_zero && v == 0;
        }
        if (!any || all_zero) {
          for (std::int64_t q = 0; q < b; ++q) dst[inner * q] = all_zero ? 0 : clip;
          continue;
        }
        const std::int64_t* f = ws.line.data();
        g[0] = f[0];
        for (std::int64_t j = 0; j < side; ++j) {
          g[2 * j + 1] = f[j];
          g[2 * j + 2] = j + 1 < side ? std::min(f[j], f[j + 1]) : f[j];
        }
        // Meijster's lower envelope: parabola sites[t] is the lowest on [starts[t], starts[t+1]).
        std::int64_t top = -1;
        for (std::int64_t u = 0; u < positions; ++u) {
          const std::int64_t gu = g[u];
          if (gu >= clip) continue;
          while (top >= 0) {
            const std::int64_t v = sites[top], s = starts[top];
            if ((s - v) * (s - v) + g[v] > (s - u) * (s - u) + gu) {
              --top;
            } else {
              break;
            }
          }
          if (top < 0) {
            top = 0;
            sites[0] = u;
            starts[0] = 0;
            continue;
          }
          const std::int64_t v = sites[top];
          // The last X at which parabola v is still at most parabola u: ⌊num / den⌋. By a double
          // division (faster than an integer one) truncated, then corrected: |num| < 2⁵³, so a
          // quotient that is not an integer lies at least 1/den from the next integer, far more
          // than its rounding error in any rounding mode, and truncation lands on ⌊ ⌋ or ⌊ ⌋ + 1.
          const std::int64_t num = u * u - v * v + gu - g[v], den = 2 * (u - v);
          std::int64_t last =
              static_cast<std::int64_t>(static_cast<double>(num) / static_cast<double>(den));
          if (last * den > num) --last;
          if (last + 1 < positions) {
            ++top;
            sites[top] = u;
            starts[top] = last + 1;
          }
        }
        std::int64_t t = 0;
        for (std::int64_t q = 0; q < b; ++q) {
          const std::int64_t xq = x[static_cast<std::size_t>(q)];
          while (t < top && starts[t + 1] <= xq) ++t;
          const std::int64_t d = xq - sites[t];
          dst[inner * q] = std::min(d * d + g[sites[t]], clip);
        }
      }
    }
    std::swap(in, out);
  }
  ws.out.assign(in->begin(), in->begin() + power(b, n));
}

template <int n>
void CellSetDistance<n>::tile(const Index<n>& t, std::span<std::int32_t> squared,
                              Workspace& ws) const {
  if (block_ == kTileSide) {  // one block: its results are already in the tile's order
    Index<n> first;
    for (int i = 0; i < n; ++i) first[i] = kTileSide * t[i];
    block(first, ws);
    for (int j = 0; j < kTileCells; ++j)
      squared[static_cast<std::size_t>(j)] =
          static_cast<std::int32_t>(ws.out[static_cast<std::size_t>(j)]);
    return;
  }
  const int per = kTileSide / block_;
  Index<n> lo{}, hi;
  for (int i = 0; i < n; ++i) hi[i] = per;
  Index<n> bl{}, bh;
  for (int i = 0; i < n; ++i) bh[i] = block_;
  for_each_index<n>(lo, hi, [&](const Index<n>& s) {
    Index<n> first;
    for (int i = 0; i < n; ++i) first[i] = kTileSide * t[i] + block_ * s[i];
    block(first, ws);
    std::size_t j = 0;
    for_each_index<n>(bl, bh, [&](const Index<n>& q) {
      int at = 0;
      for (int i = n - 1; i >= 0; --i) at = at * 8 + static_cast<int>(block_ * s[i] + q[i]);
      squared[static_cast<std::size_t>(at)] = static_cast<std::int32_t>(ws.out[j++]);
      return true;
    });
    return true;
  });
}

template <int n>
double CellSetDistance<n>::lower_bound(std::int64_t squared) const noexcept {
  if (squared >= clip_) return dmax_;
  if (squared <= 0) return 0.0;
  // S < 2³¹ converts exactly; RD(√S) then RD(h·√S) with h ≥ RD(σ/2).
  const double root = upward::sqrt_down(static_cast<double>(squared));
  return upward::fmin2(upward::mul_down(half_sigma_lo_, root), dmax_);
}

template class CellSetDistance<1>;
template class CellSetDistance<2>;
template class CellSetDistance<3>;
template class CellSetDistance<4>;

// ---- the whole grid, and the conversion -------------------------------------------------------

namespace {

/// Runs body(c, fill) → builder for every chunk of `grid` in parallel (inside the caller's
/// arena), installing each builder; reports progress and stops on cancellation (exec).
template <int n, class Body>
void for_each_chunk(Grid<n>& grid, std::int32_t fill, const Exec& exec, Body&& body) {
  const Index<n> per_axis = grid.chunk_counts();
  parallel_chunks(grid.chunk_count(), exec, [&](std::int64_t k) {
    const Index<n> c = unlinear<n>(k, per_axis);
    grid.set_chunk(c, body(c, fill));
  });
}

/// The coarse tiles of chunk c that hold grid cells, with their in-grid masks.
template <int n, class F>
void for_each_tile(const Grid<n>& grid, const Index<n>& c, F&& f) {
  constexpr int cells = Grid<n>::kTileCells;
  std::array<std::uint8_t, static_cast<std::size_t>(cells)> mask, all;
  all.fill(1);
  const Index<n> size = grid.size();
  for (int t = 0; t < Grid<n>::kTilesPerChunk; ++t) {
    Index<n> tile;
    bool beyond = false, partial = false;
    for (int i = 0; i < n; ++i) {
      tile[i] = c[i] * Grid<n>::kChunkTiles + ((t >> (3 * i)) & 7);
      beyond = beyond || tile[i] * Grid<n>::kTileSide >= size[i];
      partial = partial || (tile[i] + 1) * Grid<n>::kTileSide > size[i];
    }
    if (beyond) continue;  // keeps the fill value
    if (partial) grid.in_grid_mask(c, t, mask);
    f(t, tile,
      std::span<const std::uint8_t>(partial ? mask.data() : all.data(),
                                    static_cast<std::size_t>(cells)));
  }
}

}  // namespace

template <int n>
Grid<n> cell_set_distance(const CellSetDistance<n>& kernel, const Exec& exec) {
  using Kind = typename CellSetDistance<n>::Kind;
  const auto clip = static_cast<std::int32_t>(kernel.clip());
  Grid<n> grid(kernel.coarse_size(), Grid<n>::width_for(clip), clip);
  in_arena(exec, [&] {
    for_each_chunk<n>(grid, clip, exec, [&](const Index<n>& c, std::int32_t fill) {
      const Kind chunk = kernel.chunk_kind(c);
      typename Grid<n>::ChunkBuilder builder = grid.chunk_builder(chunk == Kind::zero ? 0 : fill);
      if (chunk != Kind::mixed) return builder;
      typename CellSetDistance<n>::Workspace ws;
      std::vector<std::int32_t> values(static_cast<std::size_t>(Grid<n>::kTileCells));
      for_each_tile<n>(grid, c,
                       [&](int t, const Index<n>& tile, std::span<const std::uint8_t> mask) {
                         switch (kernel.tile_kind(tile)) {
                           case Kind::zero:
                             builder.set_uniform(t, 0);
                             break;
                           case Kind::clipped:
                             break;  // the fill
                           case Kind::mixed:
                             kernel.tile(tile, values, ws);
                             builder.set_values(t, values, mask);
                             break;
                         }
                       });
      return builder;
    });
  });
  return grid;
}

template Grid<1> cell_set_distance<1>(const CellSetDistance<1>&, const Exec&);
template Grid<2> cell_set_distance<2>(const CellSetDistance<2>&, const Exec&);
template Grid<3> cell_set_distance<3>(const CellSetDistance<3>&, const Exec&);
template Grid<4> cell_set_distance<4>(const CellSetDistance<4>&, const Exec&);

namespace {

struct CoarseBounds {
  double epsilon;  // RU bound of ‖actual coarse centre − o − kσ_f(q + ½)‖ over the grid and ring
  double dmax;  // RU(rad(m).hi + ε)
};

// Inside RoundingScope(upward); not inlined so no arithmetic crosses the mode switch.
[[gnu::noinline]] CoarseBounds coarse_bounds(double fine_sigma, double coarse_sigma, double k,
                                             double extent, double dim, double rad_m) noexcept {
  fine_sigma = upward::fence(fine_sigma);
  coarse_sigma = upward::fence(coarse_sigma);
  k = upward::fence(k);
  // σ = RN(k·σ_f) may differ from k·σ_f; the centres o + σ(q + ½) then move by at most
  // |σ − kσ_f|·(N + 1) per axis for −1 ≤ q ≤ N.
  const double hi = upward::mul_up(k, fine_sigma), lo = upward::mul_down(k, fine_sigma);
  const double e = upward::fmax2(hi - coarse_sigma, coarse_sigma - lo);
  double epsilon = 0.0;
  if (e > 0.0) epsilon = e * upward::fence(extent) * upward::sqrt_up(upward::fence(dim));
  const double dmax = upward::fence(rad_m) + epsilon;
  return {upward::fence(epsilon), upward::fence(dmax)};
}

// The CDR value of a centre from its S to the not-interior class (a) and to the not-exterior
// class (b). Inside RoundingScope(upward).
template <int n>
struct CoarseQuantizer {
  const CellSetDistance<n>& a;
  const CellSetDistance<n>& b;
  double epsilon, gamma;
  std::int32_t m;
  std::int32_t magnitude_of(const CellSetDistance<n>& kernel, std::int64_t s) const noexcept {
    double l = kernel.lower_bound(s);
    if (epsilon > 0.0) l = -(upward::opaque(-l) + epsilon);  // RD(l − ε)
    return l > 0.0 ? magnitude(l, gamma, m) : 0;
  }
  std::int32_t interior(std::int64_t s) const noexcept { return -magnitude_of(a, s); }
  std::int32_t exterior(std::int64_t s) const noexcept { return magnitude_of(b, s); }
};

template <int n>
std::string cell_name(const Index<n>& q) {
  std::string s = "(";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + std::to_string(q[i]);
  return s + ")";
}

// Every coarse cell just outside the domain (some axis at −1 or N, the others in −1..N) must get
// the surround value from its own distance; returns "" or a description of the first that does
// not. Inside RoundingScope(upward).
template <int n>
[[gnu::noinline]] std::string check_ring(const CellSetDistance<n>& kernel,
                                         const CoarseQuantizer<n>& quantize, bool interior,
                                         std::int32_t expected) {
  using Kind = typename CellSetDistance<n>::Kind;
  constexpr int side = Grid<n>::kTileSide;
  const Index<n> size = kernel.coarse_size();
  Index<n> lo, hi;
  for (int i = 0; i < n; ++i) {
    lo[i] = -1;
    hi[i] = floor_div(size[i], side) + 1;
  }
  const auto value = [&](std::int64_t s) {
    return interior ? quantize.interior(s) : quantize.exterior(s);
  };
  typename CellSetDistance<n>::Workspace ws;
  std::vector<std::int32_t> squared(static_cast<std::size_t>(Grid<n>::kTileCells));
  std::string failure;
  for_each_index<n>(lo, hi, [&](const Index<n>& t) {
    bool ring = false;
    for (int i = 0; i < n; ++i) ring = ring || t[i] == lo[i] || t[i] == hi[i] - 1;
    if (!ring) return true;
    const Kind kind = kernel.tile_kind(t);
    if (kind == Kind::clipped && value(kernel.clip()) == expected) return true;
    if (kind == Kind::mixed) kernel.tile(t, squared, ws);
    for (int cell = 0; cell < Grid<n>::kTileCells; ++cell) {
      Index<n> q;
      bool inside = true, on_ring = false;
      for (int i = 0; i < n; ++i) {
        q[i] = t[i] * side + ((cell >> (3 * i)) & 7);
        inside = inside && q[i] >= -1 && q[i] <= size[i];
        on_ring = on_ring || q[i] == -1 || q[i] == size[i];
      }
      if (!inside || !on_ring) continue;
      const std::int64_t s = kind == Kind::zero      ? 0
                             : kind == Kind::clipped ? kernel.clip()
                                                     : squared[static_cast<std::size_t>(cell)];
      const std::int32_t u = value(s);
      if (u != expected) {
        failure = "the coarse cell " + cell_name<n>(q) + " just outside the domain would get " +
                  std::to_string(u) + " from the fine cells near it";
        return false;
      }
    }
    return true;
  });
  return failure;
}

// One coarse chunk of the CDR. Inside RoundingScope(upward).
template <int n>
[[gnu::noinline]] void cdr_chunk(const Grid<n>& grid, const Index<n>& c,
                                 const CoarseQuantizer<n>& quantize,
                                 typename Grid<n>::ChunkBuilder& builder) {
  using Kind = typename CellSetDistance<n>::Kind;
  const CellSetDistance<n>& a = quantize.a;
  const CellSetDistance<n>& b = quantize.b;
  // The value of a block whose kinds decide it, or false.
  const auto decide = [&](Kind ka, Kind kb, std::int32_t& v) {
    if (ka == Kind::clipped) return v = quantize.interior(a.clip()), true;
    if (ka == Kind::zero && kb == Kind::zero) return v = 0, true;
    if (ka == Kind::zero && kb == Kind::clipped) return v = quantize.exterior(b.clip()), true;
    return false;
  };
  std::int32_t v;
  if (decide(a.chunk_kind(c), b.chunk_kind(c), v)) {
    for (int t = 0; t < Grid<n>::kTilesPerChunk; ++t) builder.set_uniform(t, v);
    return;
  }
  typename CellSetDistance<n>::Workspace ws;
  constexpr auto cells = static_cast<std::size_t>(Grid<n>::kTileCells);
  std::vector<std::int32_t> sa(cells), sb(cells), values(cells);
  for_each_tile<n>(grid, c, [&](int t, const Index<n>& tile, std::span<const std::uint8_t> mask) {
    const Kind ka = a.tile_kind(tile), kb = b.tile_kind(tile);
    std::int32_t u;
    if (decide(ka, kb, u)) {
      builder.set_uniform(t, u);
      return;
    }
    if (ka == Kind::mixed) {
      a.tile(tile, sa, ws);
    } else {
      std::fill(sa.begin(), sa.end(), 0);  // ka == zero
    }
    bool need_b = false;
    for (std::size_t j = 0; j < cells; ++j) need_b = need_b || (mask[j] && sa[j] == 0);
    if (need_b && kb == Kind::mixed) {
      b.tile(tile, sb, ws);
    } else {
      std::fill(sb.begin(), sb.end(), kb == Kind::zero ? 0 : static_cast<std::int32_t>(b.clip()));
    }
    for (std::size_t j = 0; j < cells; ++j) {
      values[j] = sa[j] > 0 ? quantize.interior(sa[j]) : sb[j] > 0 ? quantize.exterior(sb[j]) : 0;
    }
    builder.set_values(t, values, mask);
  });
}

}  // namespace

template <int n>
Cdr<n> coarsen_to_cdr(const ImageBase<n>& fine, ValueClass not_interior, ValueClass not_exterior,
                      int k, const Quant& quant, const ConvertOptions& options, const char* what) {
  const std::string name = what;
  if (k < 1) {
    throw Error(name + ": the coarsening factor k must be >= 1, got " + std::to_string(k));
  }
  if (!std::isfinite(quant.gamma) || !(quant.gamma > 0.0) || quant.m < 1) {
    throw Error(name + ": invalid quantisation (gamma " + format_number(quant.gamma) + ", m " +
                std::to_string(quant.m) + ")");
  }
  const bool surround_inside = !not_interior.contains(fine.surround);
  const bool surround_outside = !not_exterior.contains(fine.surround);
  if (surround_inside == surround_outside) {
    throw Error(name + ": the fine image's surround value " + std::to_string(fine.surround) +
                " is neither certainly inside nor certainly outside");
  }

  Frame<n> frame;
  Index<n> size;
  for (int i = 0; i < n; ++i) size[i] = (fine.frame.size[i] + k - 1) / k;
  const double sigma = fine.frame.sigma * static_cast<double>(k);
  try {
    frame = Frame<n>::make(sigma, fine.frame.origin, size);
  } catch (const Error& e) {
    throw Error(name + ": the coarse frame (k = " + std::to_string(k) + "): " + e.what());
  }
  std::int64_t extent = 0;
  for (int i = 0; i < n; ++i) extent = std::max(extent, size[i] + 1);
  const double rad_m = quant.rad(quant.m).hi;
  CoarseBounds bounds;
  {
    const RoundingScope scope(RoundingScope::Mode::upward);
    bounds = coarse_bounds(fine.frame.sigma, sigma, static_cast<double>(k),
                           static_cast<double>(extent), static_cast<double>(n), rad_m);
  }

  Cdr<n> out;
  out.frame = frame;
  out.quant = quant;
  out.surround = surround_inside ? -quant.m : quant.m;

  const auto work = [&] {
    const CellSetDistance<n> a(fine, not_interior, k, bounds.dmax);
    const CellSetDistance<n> b(fine, not_exterior, k, bounds.dmax);
    const CoarseQuantizer<n> quantize{a, b, bounds.epsilon, quant.gamma, quant.m};
    std::string failure;
    {
      const RoundingScope scope(RoundingScope::Mode::upward);
      failure = check_ring<n>(surround_inside ? a : b, quantize, surround_inside, out.surround);
    }
    if (!failure.empty()) {
      throw Error(name + ": cannot certify the surround value " + std::to_string(out.surround) +
                  ": " + failure +
                  "; keep the fine cells that are not of the surround's class at least delta = " +
                  format_number(quant.delta()) + " from the border of the domain");
    }
    out.grid = Grid<n>(frame.size, Grid<n>::width_for(quant.m), out.surround);
    for_each_chunk<n>(out.grid, out.surround, options.exec,
                      [&](const Index<n>& c, std::int32_t fill) {
                        typename Grid<n>::ChunkBuilder builder = out.grid.chunk_builder(fill);
                        const RoundingScope scope(RoundingScope::Mode::upward);
                        cdr_chunk<n>(out.grid, c, quantize, builder);
                        return builder;
                      });
  };
  in_arena(options.exec, work);
  return out;
}

#define CEDAR_INSTANTIATE(N)                                                          \
  template Cdr<N> coarsen_to_cdr<N>(const ImageBase<N>&, ValueClass, ValueClass, int, \
                                    const Quant&, const ConvertOptions&, const char*);
CEDAR_INSTANTIATE(1)
CEDAR_INSTANTIATE(2)
CEDAR_INSTANTIATE(3)
CEDAR_INSTANTIATE(4)
#undef CEDAR_INSTANTIATE

}  // namespace cedar::detail
