// Issue 15, SPEC §3.2 (union-of-balls reading) and §6.1 (the cell-set distance kernel): the
// offset of a CDR by R — correct for A ⊕ B_R (R > 0) or A ⊖ B_|R| (R < 0) for every shape A the
// input K is correct for. The proofs are in docs/operations.md "Offset"; in short, at a new centre
// c (all bounds certified, rounded outward):
//
//   grown balls   an interior ball B°(c_q, ρ) ⊆ int A gives B°(c_q, ρ + R) inside the result,
//                 an exterior ball gives B°(c_q, ρ − R) outside it (R > 0; mirrored for R < 0):
//                 ℓ_ball(c) = max_q (ρ_q ± R − ‖c − c_q‖) over the input cells q of one sign
//                 within reach (surround cells included);
//   cell sets     the cells whose closed box lies in their own ball (SPEC §6.5 at k = 1, own
//                 ball only) give sets of closed cells I ⊆ int A and E ⊆ ext A; with D(c, X) the
//                 exact distance to a union of cells (SPEC §6.1): depth_A(c) ≥ D(c, not I), d(c, A)
//                 ≥ D(c, not E), and c is within D(c, I) of A, so (R > 0)
//                   interior claim ℓ = max(D(c, not I) + R, R − D(c, I)),
//                   exterior claim ℓ = D(c, not E) − R,
//                 and mirrored for R < 0: exterior max(D(c, not E) + |R|, |R| − D(c, E)),
//                 interior D(c, not I) − |R|.
//
// The claim is the largest of these, quantised down; a cell with no positive bound is 0. The cell
// sets carry the claims far from the band (where the balls of K no longer reach: offsets of many
// cells); the balls keep the sub-cell precision near it. The frame grows on every side by the
// fewest cells g for which every cell outside it is certified ±m by the cell-set bound alone
// (offset_growth: the bounding box of the cells not of the surround's class in the TIR, and the
// distance the surround's claim needs, γ(m + 1) ± R).
//
// Cost: three kernels over the TIR (narrow-band, SPEC §6.1); per output tile either a uniform
// value (a kernel says the whole tile is beyond its clip distance: saturated) or the kernel tiles,
// and the ball scan only for cells the cell sets do not saturate, nearest balls first with an
// early exit. The scan reaches rad(m) + min(|R|, 4σ): farther balls only add what the cell sets
// already give up to about σ√n/2 (a loss of tightness, never of correctness).

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/detail/interval_upward.hpp"
#include "cedar/error.hpp"
#include "convert/cell_set_distance.hpp"
#include "core/quantize.hpp"
#include "operations/combine.hpp"

namespace cedar {
namespace {

using detail::CellSetDistance;
using detail::ValueClass;
using upward::add_down;
using upward::add_up;
using upward::opaque;
using upward::sub_down;

constexpr ValueClass kInterior{-1, -1}, kNotInterior{0, 1}, kExterior{1, 1}, kNotExterior{-1, 0};

template <int n>
void check_input(const Cdr<n>& cdr, double r, const char* what) {
  if (!std::isfinite(r)) throw Error(std::string(what) + ": the offset must be finite");
  if (cdr.surround == 0) throw Error(std::string(what) + ": the input's surround value is 0");
  const Interval half_diagonal =
      Interval(cdr.frame.sigma) * sqrt(Interval(static_cast<double>(n))) * Interval(0.5);
  if (!(cdr.quant.rad(cdr.quant.m).lo > half_diagonal.hi)) {
    throw Error(std::string(what) + ": delta " + detail::format_number(cdr.quant.delta()) +
                " is too small for cell size " + detail::format_number(cdr.frame.sigma) +
                ": the saturated balls (radius rad(m) = gamma (m - 1/2)) must hold their own "
                "cells, rad(m) > sigma sqrt(n) / 2; remake the image with a larger --delta");
  }
}

/// The cells certainly inside (−1) and outside (+1) by their own balls: a cell is ±1 when its
/// closed box lies in its own ball, rad(|u|) > σ√n/2 (certified) — a TIR of every shape the CDR is
/// correct for (SPEC §6.5 with k = 1, the own ball only: one table lookup per value, so uniform
/// tiles stay uniform). The surround likewise (check_input made sure rad(m) > σ√n/2).
template <int n>
Tir<n> own_ball_tir(const Cdr<n>& cdr, const Exec& exec) {
  const Interval half_diagonal =
      Interval(cdr.frame.sigma) * sqrt(Interval(static_cast<double>(n))) * Interval(0.5);
  std::int32_t least = cdr.quant.m;  // the least magnitude whose ball holds its cell
  while (least > 1 && cdr.quant.rad(least - 1).lo > half_diagonal.hi) --least;
  const auto rule = [least](std::int32_t u) -> std::int32_t {
    return u <= -least ? -1 : u >= least ? 1 : 0;
  };
  Tir<n> tir;
  tir.frame = cdr.frame;
  tir.surround = rule(cdr.surround);
  tir.grid = detail::map_grid<n>(cdr, 1, tir.surround, exec, rule);
  return tir;
}

/// The bounding box [lo, hi) of the TIR cells not of value `s`; false when there is none.
template <int n>
bool box_of_others(const Tir<n>& tir, std::int32_t s, Index<n>& lo, Index<n>& hi) {
  using G = Grid<n>;
  bool any = false;
  std::vector<std::int32_t> values(static_cast<std::size_t>(G::kTileCells));
  std::array<std::uint8_t, static_cast<std::size_t>(G::kTileCells)> mask;
  const auto include = [&](const Index<n>& p) {
    for (int i = 0; i < n; ++i) {
      lo[i] = any ? std::min(lo[i], p[i]) : p[i];
      hi[i] = any ? std::max(hi[i], p[i] + 1) : p[i] + 1;
    }
    any = true;
  };
  detail::for_each_index<n>(Index<n>{}, tir.grid.chunk_counts(), [&](const Index<n>& c) {
    std::int32_t v;
    if (tir.grid.chunk_uniform(c, v) && v == s) return;
    detail::for_each_tile_of_chunk<n>(tir.grid, c, [&](int t, const Index<n>& tile) {
      if (tir.grid.tile_uniform(tile) && tir.grid.tile_value(tile) == s) return;
      bool inside = any;  // a tile inside the box found so far cannot widen it
      for (int i = 0; i < n && inside; ++i)
        inside = tile[i] * G::kTileSide >= lo[i] && (tile[i] + 1) * G::kTileSide <= hi[i];
      if (inside) return;
      tir.grid.read_tile(tile, values);
      detail::tile_mask<n>(tir.grid, c, t, tile, mask);
      for (int j = 0; j < G::kTileCells; ++j) {
        if (mask[static_cast<std::size_t>(j)] && values[static_cast<std::size_t>(j)] != s)
          include(detail::tile_cell<n>(tile, j));
      }
    });
  });
  return any;
}

/// A certified upper bound of ‖(o′ + σ(p + ½)) − (o + σ(p − g + ½))‖ = ‖o′ − o + gσ‖, the same for
/// every p: how far the output's centres sit from the input's lattice (0 for dyadic frames).
template <int n>
double lattice_slack(const Frame<n>& in, const Frame<n>& out, std::int64_t g) {
  Interval sum(0.0);
  for (int i = 0; i < n; ++i) {
    const Interval d = Interval(out.origin[i]) - Interval(in.origin[i]) +
                       Interval(static_cast<double>(g)) * Interval(in.sigma);
    sum = sum + sqr(d);
  }
  return sqrt(sum).hi;
}

/// RU(γ(m + 1) + s·r), the distance from the cells of the other classes at which the cell-set
/// bound certifies the surround's claim ±m (s = the surround's sign), at least 0.
template <int n>
double surround_need(const Cdr<n>& cdr, double r) {
  const double s = cdr.surround > 0 ? 1.0 : -1.0;
  const Interval need =
      Interval(cdr.quant.gamma) * Interval(static_cast<double>(cdr.quant.m) + 1.0) +
      Interval(s * r);
  return std::max(0.0, need.hi);
}

template <int n>
std::int64_t growth(const Cdr<n>& cdr, const Tir<n>& tir, double r) {
  const std::int32_t s = cdr.surround > 0 ? 1 : -1;
  Index<n> lo, hi;
  if (!box_of_others<n>(tir, s, lo, hi)) return 0;
  const double need = surround_need<n>(cdr, r);
  // The least room between the box and the border of the domain, in cells.
  std::int64_t room = std::numeric_limits<std::int64_t>::max();
  for (int i = 0; i < n; ++i) room = std::min({room, lo[i], cdr.frame.size[i] - hi[i]});
  // A centre outside the grown domain lies, along some axis, at least room + g + ½ cells from
  // the box; that distance, less the lattice slack, must reach `need`.
  const auto enough = [&](std::int64_t g) {
    const Frame<n> grown = grown_frame<n>(cdr.frame, g);
    const Interval gap = Interval(cdr.frame.sigma) * Interval(static_cast<double>(room + g) + 0.5);
    return gap.lo - lattice_slack<n>(cdr.frame, grown, g) >= need;
  };
  // In double first: at R = 1e308 the cast was undefined (and the frame cannot grow that far).
  const double cells = std::ceil(need / cdr.frame.sigma - 0.5);
  if (!(cells <= static_cast<double>(kMaxCellsPerAxis))) {
    throw Error("offset: R = " + detail::format_number(r) + " needs the domain to grow by " +
                (std::isfinite(cells) ? detail::format_number(cells) : std::string("over 1e308")) +
                " cells of size " + detail::format_number(cdr.frame.sigma) +
                " on every side, more than " + std::to_string(kMaxCellsPerAxis));
  }
  std::int64_t g = std::max<std::int64_t>(0, static_cast<std::int64_t>(cells) - room - 1);
  while (!enough(g)) ++g;
  return g;
}

template <int n>
class Offsetter {
 public:
  using G = Grid<n>;
  using Kind = typename CellSetDistance<n>::Kind;

  Offsetter(const Cdr<n>& cdr, double r, const OffsetOptions& options)
      : cdr_(cdr), r_(r), options_(options) {}

  Operated<Cdr<n>> run() {
    check_input<n>(cdr_, r_, "offset");
    const Tir<n> tir = own_ball_tir<n>(cdr_, options_.exec);
    g_ = growth<n>(cdr_, tir, r_);
    Operated<Cdr<n>> result;
    Cdr<n>& out = result.image;
    out.frame = grown_frame<n>(cdr_.frame, g_);
    out.quant = cdr_.quant;
    out.surround = cdr_.surround > 0 ? cdr_.quant.m : -cdr_.quant.m;
    slack_ = lattice_slack<n>(cdr_.frame, out.frame, g_);
    prepare();
    Index<n> shift;
    for (int i = 0; i < n; ++i) shift[i] = g_;
    const Tir<n> wide =
        g_ == 0 ? tir : detail::embed_image<Tir<n>>(tir, out.frame, shift, options_.exec);
    detail::in_arena(options_.exec, [&] {
      const double sat =
          (Interval(cdr_.quant.gamma) * Interval(static_cast<double>(cdr_.quant.m) + 1.0)).hi;
      const double grow = r_ > 0 ? r_ : 0.0, shrink = r_ < 0 ? -r_ : 0.0;
      not_interior_ = std::make_unique<CellSetDistance<n>>(wide, kNotInterior, 1,
                                                           (Interval(sat) + Interval(shrink)).hi);
      not_exterior_ = std::make_unique<CellSetDistance<n>>(wide, kNotExterior, 1,
                                                           (Interval(sat) + Interval(grow)).hi);
      if (r_ > 0) near_ = std::make_unique<CellSetDistance<n>>(wide, kInterior, 1, r_);
      if (r_ < 0) near_ = std::make_unique<CellSetDistance<n>>(wide, kExterior, 1, -r_);
      out.grid = Grid<n>(out.frame.size, Grid<n>::width_for(cdr_.quant.m), out.surround);
      grid(out.grid, out.surround);
    });
    result.stats = detail::operation_stats<n>(out, cdr_, g_, false, options_.exec);
    return result;
  }

 private:
  // ---- set-up ------------------------------------------------------------------------------

  void prepare() {
    const Quant& q = cdr_.quant;
    const double sigma = cdr_.frame.sigma;
    const double reach_r = std::min(std::abs(r_), 4.0 * sigma);
    const double reach = (q.rad(q.m) + Interval(reach_r) + Interval(slack_)).hi;
    radius_ = static_cast<std::int64_t>(std::ceil(reach / sigma));
    // Offsets d with σ‖d‖ − slack < reach, nearest first.
    struct Candidate {
      std::int64_t d2;
      Index<n> d;
    };
    std::vector<Candidate> list;
    Index<n> lo, hi;
    for (int i = 0; i < n; ++i) {
      lo[i] = -radius_;
      hi[i] = radius_ + 1;
    }
    detail::for_each_index<n>(lo, hi, [&](const Index<n>& d) {
      std::int64_t d2 = 0;
      for (int i = 0; i < n; ++i) d2 += d[i] * d[i];
      const Interval dist = Interval(sigma) * sqrt(Interval(static_cast<double>(d2)));
      if ((dist - Interval(slack_)).lo < reach) list.push_back({d2, d});
    });
    std::stable_sort(list.begin(), list.end(),
                     [](const Candidate& a, const Candidate& b) { return a.d2 < b.d2; });
    for (const Candidate& c : list) {
      const Interval dist = Interval(sigma) * sqrt(Interval(static_cast<double>(c.d2)));
      offsets_.push_back(c.d);
      dist_hi_.push_back((dist + Interval(slack_)).hi);
      dist_lo_.push_back(std::max(0.0, (dist - Interval(slack_)).lo));
    }
    // The grown / shrunk radii, per magnitude: rad(a) + R for interior balls, rad(a) − R for
    // exterior balls (lower bounds).
    const std::int32_t m = q.m;
    grown_in_.resize(static_cast<std::size_t>(m) + 1);
    grown_out_.resize(static_cast<std::size_t>(m) + 1);
    for (std::int32_t a = 1; a <= m; ++a) {
      grown_in_[static_cast<std::size_t>(a)] = (q.rad(a) + Interval(r_)).lo;
      grown_out_[static_cast<std::size_t>(a)] = (q.rad(a) - Interval(r_)).lo;
    }
    largest_in_ = (q.rad(m) + Interval(r_)).hi;
    largest_out_ = (q.rad(m) - Interval(r_)).hi;
    saturating_ = (Interval(q.gamma) * Interval(static_cast<double>(m) + 0.5)).hi;
    half_sigma_ = sigma * 0.5;  // exact
  }

  // ---- the grid ----------------------------------------------------------------------------

  struct Failure {
    bool failed = false;
    Index<n> cell{};
  };

  void grid(Grid<n>& out, std::int32_t fill) {
    const Index<n> per_axis = out.chunk_counts();
    std::mutex lock;
    std::int64_t first = std::numeric_limits<std::int64_t>::max();
    Failure failure;
    detail::parallel_chunks(out.chunk_count(), options_.exec, [&](std::int64_t k) {
      const Index<n> c = detail::unlinear<n>(k, per_axis);
      Failure f;
      typename G::ChunkBuilder builder = chunk(out, c, fill, f);
      out.set_chunk(c, std::move(builder));
      if (f.failed) {
        const std::lock_guard<std::mutex> guard(lock);
        if (k < first) {
          first = k;
          failure = f;
        }
      }
    });
    if (failure.failed) {
      throw Error(
          "offset: the input CDR is inconsistent (check it with check_consistent): "
          "output cell " +
          detail::index_text<n>(failure.cell) + " would be claimed both inside and outside");
    }
  }

  std::int32_t saturated_kind(Kind inner, Kind outer) const noexcept {
    if (inner == Kind::clipped) return -cdr_.quant.m;
    if (outer == Kind::clipped) return cdr_.quant.m;
    return 0;
  }

  typename G::ChunkBuilder chunk(const Grid<n>& out, const Index<n>& c, std::int32_t fill,
                                 Failure& failure) const {
    const std::int32_t whole =
        saturated_kind(not_interior_->chunk_kind(c), not_exterior_->chunk_kind(c));
    if (whole != 0) return out.chunk_builder(whole);
    typename G::ChunkBuilder builder = out.chunk_builder(fill);
    Scratch s;
    detail::for_each_tile_of_chunk<n>(out, c, [&](int t, const Index<n>& tile) {
      const Kind inner = not_interior_->tile_kind(tile), outer = not_exterior_->tile_kind(tile);
      const std::int32_t uniform = saturated_kind(inner, outer);
      if (uniform != 0) {
        builder.set_uniform(t, uniform);
        return;
      }
      kernel_tile(*not_interior_, inner, tile, s.inner, s);
      kernel_tile(*not_exterior_, outer, tile, s.outer, s);
      if (near_) kernel_tile(*near_, near_->tile_kind(tile), tile, s.near, s);
      s.window_ready = false;
      {
        const RoundingScope scope(RoundingScope::Mode::upward);
        tile_values(tile, s, failure);
      }
      detail::tile_mask<n>(out, c, t, tile, s.mask);
      builder.set_values(t, s.values, s.mask);
    });
    return builder;
  }

  struct Scratch {
    typename CellSetDistance<n>::Workspace ws;
    std::vector<std::int32_t> inner = std::vector<std::int32_t>(G::kTileCells),
                              outer = std::vector<std::int32_t>(G::kTileCells),
                              near = std::vector<std::int32_t>(G::kTileCells),
                              values = std::vector<std::int32_t>(G::kTileCells);
    std::array<std::uint8_t, static_cast<std::size_t>(G::kTileCells)> mask;
    detail::Window<n> window;
    std::vector<std::int64_t> window_offsets;
    bool window_ready = false;
  };

  static void kernel_tile(const CellSetDistance<n>& kernel, Kind kind, const Index<n>& tile,
                          std::vector<std::int32_t>& squared, Scratch& s) {
    if (kind == Kind::mixed) {
      kernel.tile(tile, squared, s.ws);
    } else {
      squared.assign(squared.size(),
                     kind == Kind::zero ? 0 : static_cast<std::int32_t>(kernel.clip()));
    }
  }

  // RU of the distance D = h·√S (S < S_clip) plus the lattice slack.
  double upper_distance(std::int64_t squared) const noexcept {
    const double root = upward::sqrt_up(static_cast<double>(squared));
    return add_up(upward::mul_up(half_sigma_, root), slack_);
  }

  // Inside RoundingScope(upward).
  [[gnu::noinline]] void tile_values(const Index<n>& tile, Scratch& s, Failure& failure) const {
    const Quant& q = cdr_.quant;
    const double minus_inf = -std::numeric_limits<double>::infinity();
    const double r = upward::fence(r_);
    for (int j = 0; j < G::kTileCells; ++j) {
      const std::size_t k = static_cast<std::size_t>(j);
      double in = minus_inf, ex = minus_inf;
      // Cell-set bounds (the kernels' distances less the lattice slack).
      const double depth = sub_down(not_interior_->lower_bound(s.inner[k]), slack_);
      const double apart = sub_down(not_exterior_->lower_bound(s.outer[k]), slack_);
      if (depth > 0.0) in = add_down(depth, r);
      if (apart > 0.0) ex = sub_down(apart, r);
      if (near_ && s.near[k] < near_->clip()) {
        const double d = upper_distance(s.near[k]);
        if (r > 0.0) in = std::max(in, sub_down(r, d));
        if (r < 0.0) ex = std::max(ex, sub_down(-r, d));
      }
      if (!(in >= saturating_ || ex >= saturating_)) ball_scan(tile, j, s, in, ex);
      const std::int32_t a = detail::magnitude_down(in, q.gamma, q.m);
      const std::int32_t b = detail::magnitude_down(ex, q.gamma, q.m);
      if (a > 0 && b > 0 && !failure.failed) {
        failure.failed = true;
        failure.cell = detail::tile_cell<n>(tile, j);
      }
      s.values[k] = a > 0 ? -a : b;
    }
  }

  // The grown balls of the input cells near output cell j of the tile (see the file comment).
  void ball_scan(const Index<n>& tile, int j, Scratch& s, double& in, double& ex) const {
    if (!s.window_ready) {
      Index<n> lo, extent;
      for (int i = 0; i < n; ++i) {
        lo[i] = tile[i] * G::kTileSide - g_ - radius_;
        extent[i] = G::kTileSide + 2 * radius_;
      }
      detail::fill_window<n>(cdr_, lo, extent, s.window);
      s.window_offsets.resize(offsets_.size());
      for (std::size_t k = 0; k < offsets_.size(); ++k) {
        std::int64_t o = 0;
        for (int i = 0; i < n; ++i) o += offsets_[k][i] * s.window.stride[i];
        s.window_offsets[k] = o;
      }
      s.window_ready = true;
    }
    std::int64_t base = 0;
    for (int i = 0; i < n; ++i) base += (((j >> (3 * i)) & 7) + radius_) * s.window.stride[i];
    for (std::size_t k = 0; k < offsets_.size(); ++k) {
      // No farther ball does more. Unclaimed, both sides must be out of reach. A cell claimed on
      // the shrinking side (exterior for R > 0) needs only its own side's balls (the other side's
      // reach rad(m) + |R| is what makes scans long). A cell claimed on the growing side is also
      // scanned for the shrinking side's balls to their short reach rad(m) − |R|, so that an
      // inconsistent input shows as a cell claimed both ways.
      const bool in_done = largest_in_ - dist_lo_[k] <= std::max(in, 0.0);
      const bool ex_done = largest_out_ - dist_lo_[k] <= std::max(ex, 0.0);
      const bool growing_in = r_ >= 0.0;
      const double shrinking = growing_in ? ex : in;
      const bool shrinking_done = growing_in ? ex_done : in_done;
      const bool growing_done = growing_in ? in_done : ex_done;
      if (shrinking > 0.0 ? shrinking_done : growing_done && shrinking_done) break;
      const std::int32_t u = s.window.values[static_cast<std::size_t>(base + s.window_offsets[k])];
      if (u < 0) {
        in = std::max(in, sub_down(grown_in_[static_cast<std::size_t>(-u)], dist_hi_[k]));
      } else if (u > 0) {
        ex = std::max(ex, sub_down(grown_out_[static_cast<std::size_t>(u)], dist_hi_[k]));
      }
    }
  }

  const Cdr<n>& cdr_;
  double r_;
  const OffsetOptions& options_;
  std::int64_t g_ = 0;
  double slack_ = 0.0;
  std::int64_t radius_ = 0;
  std::vector<Index<n>> offsets_;
  std::vector<double> dist_hi_, dist_lo_;
  std::vector<double> grown_in_, grown_out_;
  double largest_in_ = 0.0, largest_out_ = 0.0, saturating_ = 0.0, half_sigma_ = 0.5;
  std::unique_ptr<CellSetDistance<n>> not_interior_, not_exterior_, near_;
};

}  // namespace

template <int n>
Frame<n> grown_frame(const Frame<n>& frame, std::int64_t cells) {
  if (cells < 0) throw Error("grown_frame: cells must be >= 0");
  Vec<n> origin;
  Index<n> size;
  for (int i = 0; i < n; ++i) {
    origin[i] = frame.origin[i] - static_cast<double>(cells) * frame.sigma;
    size[i] = frame.size[i] + 2 * cells;
  }
  return Frame<n>::make(frame.sigma, origin, size);
}

template <int n>
std::int64_t offset_growth(const Cdr<n>& cdr, double r) {
  check_input<n>(cdr, r, "offset");
  return growth<n>(cdr, own_ball_tir<n>(cdr, Exec{}), r);
}

template <int n>
bool offset_needs_larger_delta(const Cdr<n>& cdr, double r) noexcept {
  return std::abs(r) + 2.0 * cdr.frame.sigma > cdr.quant.delta();
}

template <int n>
std::string larger_delta_advice(const Cdr<n>& cdr, double r, bool shell) {
  if (!offset_needs_larger_delta<n>(cdr, r)) return {};
  using detail::format_number;
  return std::string(shell ? "T" : "|R|") +
         " + 2 sigma = " + format_number(std::abs(r) + 2.0 * cdr.frame.sigma) +
         " > delta = " + format_number(cdr.quant.delta()) +
         ": the input knows nothing beyond delta, so cells near " +
         (shell ? "the cavity" : "the offset boundary") +
         " stay uncertified (0); remake the input with a delta of " +
         format_number(std::abs(r) + 3.0 * cdr.frame.sigma) + " or more";
}

template <int n>
Operated<Cdr<n>> offset_with_stats(const Cdr<n>& cdr, double r, const OffsetOptions& options) {
  return Offsetter<n>(cdr, r, options).run();
}

#define CEDAR_INSTANTIATE(N)                                                  \
  template Frame<N> grown_frame<N>(const Frame<N>&, std::int64_t);            \
  template std::int64_t offset_growth<N>(const Cdr<N>&, double);              \
  template bool offset_needs_larger_delta<N>(const Cdr<N>&, double) noexcept; \
  template std::string larger_delta_advice<N>(const Cdr<N>&, double, bool);   \
  template Operated<Cdr<N>> offset_with_stats<N>(const Cdr<N>&, double, const OffsetOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)

}  // namespace cedar
