// SPEC §6.5, seed Alg 15: CDR → TIR with refinement factor k ≥ 1. The fine cells have side σ/k
// and the CDR's origin (N_f = k·N). A fine cell is −1 when its closed box lies inside a single
// interior ball β(q) = B°(ċ(q), rad(K[q])) of the CDR (SPEC §3.2), +1 likewise for an exterior
// ball, else 0; the surround is the sign of the CDR's. "Inside" is certified: the farthest corner
// of the box from ċ(q), squared and rounded up, must be below rad(K[q])² rounded down (undecided
// counts as "not inside").
//
// Cost follows the band. A ball can hold a fine box only if its centre lies within rad(m) < δ of
// the coarse cell containing the box, so only the coarse cells of a ball-shaped neighbourhood of
// radius ⌈δ/σ⌉ (surround cells included) are candidates, nearest first, with the own coarse cell
// first. When the own ball holds the union of the k^n fine boxes of its coarse cell (always so for
// a saturated cell when rad(m) > σ√n/2), those fine cells take its sign at once; a tile or a chunk
// whose coarse cells all do so with one sign is stored uniform without visiting its cells. Every
// such shortcut gives the same value as the cell-by-cell search (the own ball is tried first, and
// the certified test is monotone in the box), so ConvertOptions::prune = false changes only the
// time taken. For a consistent CDR no fine cell fits balls of both signs; for an inconsistent one
// the first ball found decides.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/detail/frame_upward.hpp"
#include "cedar/error.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/quantize.hpp"
#include "core/window.hpp"

namespace cedar {
namespace {

using upward::add_up;
using upward::mul_down;

/// RU(x²) for x ≥ 0 (inside RoundingScope(upward)).
CEDAR_KERNEL double square_up(double x) noexcept {
  return x * x;
}
template <int n>
class Refiner {
 public:
  using G = Grid<n>;

  Refiner(const Cdr<n>& cdr, const Frame<n>& fine, int k, const ConvertOptions& options)
      : cdr_(cdr), fine_(fine), k_(k), options_(options) {
    const RoundingScope scope(RoundingScope::Mode::nearest);
    make_offsets();
  }

  Grid<n> run(std::int32_t fill) {
    Grid<n> grid(fine_.size, 1, fill);
    const Index<n> per_axis = grid.chunk_counts();
    detail::in_arena(options_.exec, [&] {
      detail::parallel_chunks(grid.chunk_count(), options_.exec, [&](std::int64_t j) {
        const Index<n> c = detail::unlinear<n>(j, per_axis);
        typename G::ChunkBuilder builder = grid.chunk_builder(fill);
        {
          const RoundingScope scope(RoundingScope::Mode::upward);
          chunk(grid, c, builder);
        }
        grid.set_chunk(c, std::move(builder));
      });
    });
    return grid;
  }

 private:
  // A candidate ball's offset d from the coarse cell of the fine cell, with the largest |u| that
  // certainly cannot reach that far (a ball of radius γ(|u| − ½) ≤ D(d), D(d) the distance from
  // the coarse cell to ċ(p + d), holds no point of the cell).
  struct Offset {
    Index<n> d;
    std::int32_t too_small;
    double distance;
  };

  // Inside RoundingScope(nearest). The margins (η = 10⁻⁶ of a cell for fine boxes that stick out
  // of their coarse cell by rounding when k is not a power of two, 10⁻⁹ relative) make the
  // neighbourhood a superset of the cells that can decide, and `too_small` a safe rejection.
  [[gnu::noinline]] void make_offsets() {
    const double sigma = cdr_.frame.sigma;
    const double gamma = cdr_.quant.gamma;
    const double reach = cdr_.quant.rad(cdr_.quant.m).hi;  // no ball is larger
    const auto r_max = static_cast<std::int64_t>(std::floor(reach / sigma + 1.5));
    radius_ = 0;
    Index<n> lo, hi;
    for (int i = 0; i < n; ++i) {
      lo[i] = -r_max;
      hi[i] = r_max + 1;
    }
    detail::for_each_index<n>(lo, hi, [&](const Index<n>& d) {
      double s = 0.0;
      for (int i = 0; i < n; ++i) {
        const double g = std::max(std::fabs(static_cast<double>(d[i])) - 0.5 - 1e-6, 0.0);
        s += g * g;
      }
      const double distance = sigma * std::sqrt(s);
      if (!(distance < reach * (1.0 + 1e-9))) return;
      const double a = std::floor(distance * (1.0 - 1e-9) / gamma + 0.5) - 1.0;
      const auto too_small =
          static_cast<std::int32_t>(std::clamp(a, 0.0, static_cast<double>(cdr_.quant.m)));
      offsets_.push_back(Offset{d, too_small, distance});
      for (int i = 0; i < n; ++i) radius_ = std::max<std::int64_t>(radius_, std::abs(d[i]));
    });
    std::sort(offsets_.begin(), offsets_.end(), [](const Offset& a, const Offset& b) {
      if (a.distance != b.distance) return a.distance < b.distance;
      for (int i = n - 1; i >= 0; --i) {
        if (a.d[i] != b.d[i]) return a.d[i] < b.d[i];
      }
      return false;
    });
  }

  // ---- certified pieces (inside RoundingScope(upward)) -------------------------------------

  /// RD(rad(u)²) for u ≠ 0.
  double radius_squared_down(std::int32_t u) const noexcept {
    const double a = std::fabs(static_cast<double>(u)) - 0.5;  // exact
    const double r = mul_down(cdr_.quant.gamma, a);
    return mul_down(r, r);
  }
  Interval fine_edge(int i, std::int64_t t) const noexcept {
    return upward::affine(fine_.origin[i], fine_.sigma, static_cast<double>(t));
  }
  Interval coarse_centre(int i, std::int64_t q) const noexcept {
    return upward::affine(cdr_.frame.origin[i], cdr_.frame.sigma, static_cast<double>(q) + 0.5);
  }
  /// RU of the squared farthest distance, along axis i, from the centre c to the box
  /// [lo.lo, hi.hi]: max(c.hi − lo, hi − c.lo) ≥ 0 (their sum is the box's width).
  static double farthest_squared(const Interval& c, const Interval& lo,
                                 const Interval& hi) noexcept {
    return square_up(upward::fmax2(c.hi - lo.lo, hi.hi - c.lo));
  }
  /// RU(farthest² along axis i) from ċ(p) to the union of the k fine boxes of coarse index p.
  double hull_squared(int i, std::int64_t p) const noexcept {
    return farthest_squared(coarse_centre(i, p), fine_edge(i, k_ * p), fine_edge(i, k_ * p + k_));
  }

  [[gnu::noinline]] void chunk(const Grid<n>& grid, const Index<n>& c,
                               typename G::ChunkBuilder& builder) const {
    Index<n> base, extent, p_lo, p_hi;
    for (int i = 0; i < n; ++i) {
      base[i] = c[i] * G::kChunkSide;
      extent[i] = std::min<std::int64_t>(G::kChunkSide, fine_.size[i] - base[i]);
      p_lo[i] = base[i] / k_;
      p_hi[i] = (base[i] + extent[i] - 1) / k_ + 1;
    }
    if (options_.prune) {
      std::int32_t sign;
      if (uniform_fit(p_lo, p_hi, sign)) {
        for (int t = 0; t < G::kTilesPerChunk; ++t) builder.set_uniform(t, sign);
        return;
      }
    }
    Scratch s;
    for (int t = 0; t < G::kTilesPerChunk; ++t) {
      Index<n> lo, hi;
      bool inside = true;
      bool whole = true;
      for (int i = 0; i < n; ++i) {
        lo[i] = base[i] + ((t >> (3 * i)) & 7) * G::kTileSide;
        hi[i] = std::min<std::int64_t>(lo[i] + G::kTileSide, fine_.size[i]);
        inside = inside && lo[i] < fine_.size[i];
        whole = whole && lo[i] + G::kTileSide <= fine_.size[i];
      }
      if (!inside) continue;  // beyond the grid: keeps the fill value
      if (whole) {
        s.mask.fill(1);
      } else {
        grid.in_grid_mask(c, t, s.mask);
      }
      std::int32_t sign;
      if (tile(lo, hi, s, sign)) {
        builder.set_uniform(t, sign);
      } else {
        builder.set_values(t, s.values, s.mask);
      }
    }
  }

  /// True (with the sign) when every coarse cell p_lo ≤ p < p_hi holds one value whose ball holds
  /// all the fine boxes of each of those cells. Per axis the largest farthest distance bounds every
  /// cell's, so the sum below bounds each cell's own test.
  bool uniform_fit(const Index<n>& p_lo, const Index<n>& p_hi, std::int32_t& sign) const {
    const std::int32_t v = cdr_.value(p_lo);
    if (v == 0 || !detail::window_uniform<n>(cdr_, p_lo, p_hi, v)) return false;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      double worst = 0.0;
      for (std::int64_t p = p_lo[i]; p < p_hi[i]; ++p)
        worst = upward::fmax2(worst, hull_squared(i, p));
      sum = add_up(sum, worst);
    }
    if (!detail::sabotage_ball_holds(sum, radius_squared_down(v))) return false;
    sign = v > 0 ? 1 : -1;
    return true;
  }

  static constexpr std::size_t kCells = static_cast<std::size_t>(G::kTileCells);
  struct Scratch {
    std::array<std::int32_t, kCells> values;
    std::array<std::uint8_t, kCells> mask;
    detail::Window<n> window;
    std::array<std::vector<double>, n> farthest;  // [fine local × window], per axis
    std::array<std::vector<double>, n> hull;      // [coarse local], per axis
    std::vector<std::int8_t> fits;                // per coarse cell of the tile: sign, or 0
    std::vector<std::int64_t> offset;             // per candidate: its window offset
  };

  /// Fills s.values for the fine cells lo ≤ f < hi; true (with the sign) if they are all one
  /// value by the own-ball shortcut.
  bool tile(const Index<n>& lo, const Index<n>& hi, Scratch& s, std::int32_t& uniform) const {
    Index<n> q_lo, q_hi, w_lo, w_ext, q_ext;
    for (int i = 0; i < n; ++i) {
      q_lo[i] = lo[i] / k_;
      q_hi[i] = (hi[i] - 1) / k_ + 1;
      q_ext[i] = q_hi[i] - q_lo[i];
      w_lo[i] = q_lo[i] - radius_;
      w_ext[i] = q_ext[i] + 2 * radius_;
    }
    detail::fill_window<n>(cdr_, w_lo, w_ext, s.window);
    const detail::Window<n>& w = s.window;

    // The own-ball shortcut, per coarse cell of the tile.
    std::int32_t common = 2;  // the common sign of all coarse cells, 0 if they differ
    if (options_.prune) {
      std::int64_t cells = 1;
      for (int i = 0; i < n; ++i) {
        s.hull[static_cast<std::size_t>(i)].resize(static_cast<std::size_t>(q_ext[i]));
        for (std::int64_t p = 0; p < q_ext[i]; ++p)
          s.hull[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] =
              hull_squared(i, q_lo[i] + p);
        cells *= q_ext[i];
      }
      s.fits.assign(static_cast<std::size_t>(cells), 0);
      std::int64_t j = 0;
      detail::for_each_index<n>(q_lo, q_hi, [&](const Index<n>& p) {
        const std::int32_t u = w.at(p);
        std::int8_t fit = 0;
        if (u != 0) {
          double sum = 0.0;
          for (int i = 0; i < n; ++i)
            sum = add_up(
                sum, s.hull[static_cast<std::size_t>(i)][static_cast<std::size_t>(p[i] - q_lo[i])]);
          if (detail::sabotage_ball_holds(sum, radius_squared_down(u))) fit = u > 0 ? 1 : -1;
        }
        s.fits[static_cast<std::size_t>(j++)] = fit;
        common = common == 2 ? fit : (common == fit ? common : 0);
      });
      if (common != 0) {
        uniform = common;
        return true;
      }
    }

    // Per axis, RU(farthest²) from every window centre to every fine box of the tile.
    for (int i = 0; i < n; ++i) {
      const auto f_ext = static_cast<std::size_t>(hi[i] - lo[i]);
      const auto ext = static_cast<std::size_t>(w_ext[i]);
      std::vector<double>& table = s.farthest[static_cast<std::size_t>(i)];
      table.resize(f_ext * ext);
      for (std::size_t f = 0; f < f_ext; ++f) {
        const auto t = lo[i] + static_cast<std::int64_t>(f);
        const Interval e_lo = fine_edge(i, t), e_hi = fine_edge(i, t + 1);
        for (std::size_t q = 0; q < ext; ++q) {
          table[f * ext + q] = farthest_squared(
              coarse_centre(i, w_lo[i] + static_cast<std::int64_t>(q)), e_lo, e_hi);
        }
      }
    }
    s.offset.resize(offsets_.size());
    for (std::size_t j = 0; j < offsets_.size(); ++j) {
      std::int64_t o = 0;
      for (int i = 0; i < n; ++i) o += offsets_[j].d[i] * w.stride[i];
      s.offset[j] = o;
    }

    s.values.fill(0);
    for (std::size_t cell = 0; cell < kCells; ++cell) {
      if (!s.mask[cell]) continue;
      Index<n> f, fl, p;
      std::int64_t own = 0;  // the own coarse cell's window offset
      std::int64_t own_tile = 0, tile_stride = 1;
      for (int i = 0; i < n; ++i) {
        fl[i] = static_cast<std::int64_t>((cell >> (3 * i)) & 7);
        f[i] = lo[i] + fl[i];
        p[i] = f[i] / k_;
        own += (p[i] - w_lo[i]) * w.stride[i];
        own_tile += (p[i] - q_lo[i]) * tile_stride;
        tile_stride *= q_ext[i];
      }
      if (options_.prune) {
        const std::int8_t fit = s.fits[static_cast<std::size_t>(own_tile)];
        if (fit != 0) {
          s.values[cell] = fit;
          continue;
        }
      }
      s.values[cell] = search(s, w, fl, p, w_lo, w_ext, own);
    }
    return false;
  }

  /// The sign of the first candidate ball (nearest first) that certainly holds fine cell f, or 0.
  std::int32_t search(const Scratch& s, const detail::Window<n>& w, const Index<n>& fl,
                      const Index<n>& p, const Index<n>& w_lo, const Index<n>& w_ext,
                      std::int64_t own) const {
    std::array<const double*, n> rows;
    for (int i = 0; i < n; ++i) {
      rows[static_cast<std::size_t>(i)] =
          s.farthest[static_cast<std::size_t>(i)].data() +
          static_cast<std::size_t>(fl[i] * w_ext[i] + (p[i] - w_lo[i]));
    }
    for (std::size_t j = 0; j < offsets_.size(); ++j) {
      const Offset& o = offsets_[j];
      const std::int32_t u = w.values[static_cast<std::size_t>(own + s.offset[j])];
      if (std::abs(u) <= o.too_small) continue;  // u = 0 included
      double sum = 0.0;
      for (int i = 0; i < n; ++i) sum = add_up(sum, rows[static_cast<std::size_t>(i)][o.d[i]]);
      if (detail::sabotage_ball_holds(sum, radius_squared_down(u))) return u > 0 ? 1 : -1;
    }
    return 0;
  }

  const Cdr<n>& cdr_;
  const Frame<n>& fine_;
  const std::int64_t k_;
  const ConvertOptions& options_;
  std::vector<Offset> offsets_;
  std::int64_t radius_ = 0;  // the largest |d_i| of the candidates
};

double divide_nearest(double a, int k) {
  const RoundingScope scope(RoundingScope::Mode::nearest);
  return upward::fence(upward::fence(a) / static_cast<double>(k));
}

}  // namespace

template <int n>
Tir<n> to_tir(const Cdr<n>& cdr, int k, const ConvertOptions& options) {
  if (k < 1) throw Error("to_tir: the refinement factor k must be >= 1, got " + std::to_string(k));
  if (cdr.surround == 0) {
    throw Error(
        "to_tir: the CDR's surround value is 0 (it must be -m or +m): no sign for the cells "
        "outside the domain");
  }
  Index<n> size;
  for (int i = 0; i < n; ++i) {
    if (cdr.frame.size[i] > kMaxCellsPerAxis / k) {
      throw Error("to_tir: refining " + std::to_string(cdr.frame.size[i]) + " cells along axis " +
                  std::to_string(i) + " by k = " + std::to_string(k) + " exceeds " +
                  std::to_string(kMaxCellsPerAxis) + " cells");
    }
    size[i] = cdr.frame.size[i] * k;
  }
  Tir<n> out;
  out.frame = Frame<n>::make(divide_nearest(cdr.frame.sigma, k), cdr.frame.origin, size);
  out.surround = cdr.surround > 0 ? 1 : -1;
  out.grid = Refiner<n>(cdr, out.frame, k, options).run(out.surround);
  return out;
}

template Tir<1> to_tir<1>(const Cdr<1>&, int, const ConvertOptions&);
template Tir<2> to_tir<2>(const Cdr<2>&, int, const ConvertOptions&);
template Tir<3> to_tir<3>(const Cdr<3>&, int, const ConvertOptions&);
template Tir<4> to_tir<4>(const Cdr<4>&, int, const ConvertOptions&);

}  // namespace cedar
