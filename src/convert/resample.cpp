// SPEC §6.4, seed §7.4: changing a CDR's parameters, from K (σ, γ, m) to K′ (σ′, γ′, m′) on a
// frame that may differ in cell size, origin and size, using only K.
//
// Same frame: every claim carries over exactly, u′ = sign(u)·min(m′, ⌊rad(u)/γ′ + ½⌋), the floor
// decided exactly (binary128 products), so the same quantisation gives K back bit for bit and a
// smaller m never claims more.
//
// New centres c′: a ball around c′ is certified when it lies inside one ball β(q) of K (SPEC
// §3.2, surround cells included) — ℓ₁(c′) = max_q (rad(K[q]) − ‖c′ − ċ(q)‖) over same-sign q —
// or, when rad(m) > σ√n/2 so that every saturated cell (value ±m) lies inside its own open ball,
// inside the union of the closed saturated cells of one sign — ℓ₂(c′) = the distance from c′ to
// the nearest cell of K not saturated with that sign (only when c′ lies in such a cell). The
// claim is u′ = ±min(m′, ⌊max(ℓ₁, ℓ₂)/γ′ + ½⌋), rounded down from certified lower bounds (outward
// rounding); a centre that coincides exactly with a centre of K carries that claim over exactly.
// ℓ₂ is what keeps a saturated region saturated: one ball of radius rad(m) certifies only
// rad(m) − (the offset to the nearest centre of K) at a new centre, the union certifies the
// distance to the band. If balls of both signs hold c′, K is inconsistent: cedar::Error.
//
// Every ball claimed lies inside the interior (exterior) balls of K, so K′ is consistent when K
// is, and correct for every shape K is correct for.
//
// The surround keeps K's sign and must be saturated, ±m′ (docs/format.md; issue 11, bug 6): the
// least claim certified at the centres outside the new domain must reach m′, else cedar::Error
// says how much was certified and what to change (never an image its validator rejects). On the
// same frame the values carry over and only a surround that no longer carries to ±m′ is
// certified this way. The least claim is found as follows: those near cells of K that are not
// saturated with the surround's sign (or, without ℓ₂, near K's domain) are evaluated like grid
// cells; all the others are covered by the saturated cells (claim m′), or, without ℓ₂, by K's
// surround balls (rad(v) minus a certified bound on the distance from any new centre to the nearest
// centre of K, found per axis when σ′/σ is a small fraction a/b).
//
// Cost: candidates come from ball-shaped neighbourhoods of K (radius rad(m) for ℓ₁, nearest
// first with an early exit for ℓ₂, reaching γ′m′); new blocks, tiles and chunks whose whole
// neighbourhood in K is saturated with one sign are m′ at once (the same value the cell-by-cell
// evaluation gives, so ConvertOptions::prune = false changes only the time).

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/detail/frame_upward.hpp"
#include "cedar/error.hpp"
#include "core/first_failure.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/quantize.hpp"
#include "core/window.hpp"

namespace cedar {
namespace {

using upward::add_down;
using upward::add_up;
using upward::mul_down;
using upward::opaque;
using upward::sub_down;

CEDAR_KERNEL double square_up(double x) noexcept {
  return x * x;
}

/// The new value of a claim u on the same centre (SPEC §6.4).
std::int32_t carry_value(std::int32_t u, const Quant& from, const Quant& to) noexcept {
  if (u == 0) return 0;
  const std::int32_t a = detail::carry_magnitude(std::abs(u), from.gamma, to.gamma, to.m);
  return u > 0 ? a : -a;
}

template <int n>
Cdr<n> carry_over(const Cdr<n>& cdr, const Quant& quant, const ConvertOptions& options,
                  std::int32_t surround) {
  using G = Grid<n>;
  Cdr<n> out;
  out.frame = cdr.frame;
  out.quant = quant;
  out.surround = surround;
  // The new value of every magnitude, when m is small enough to tabulate.
  std::vector<std::int32_t> table;
  if (cdr.quant.m <= (1 << 16)) {
    table.resize(static_cast<std::size_t>(cdr.quant.m) + 1);
    for (std::int32_t a = 0; a <= cdr.quant.m; ++a)
      table[static_cast<std::size_t>(a)] = carry_value(a, cdr.quant, quant);
  }
  const auto map = [&](std::int32_t u) {
    if (table.empty()) return carry_value(u, cdr.quant, quant);
    const std::int32_t a = table[static_cast<std::size_t>(std::abs(u))];
    return u < 0 ? -a : a;
  };
  out.grid = Grid<n>(cdr.frame.size, Grid<n>::width_for(quant.m), out.surround);
  const Index<n> per_axis = out.grid.chunk_counts();
  detail::in_arena(options.exec, [&] {
    detail::parallel_chunks(out.grid.chunk_count(), options.exec, [&](std::int64_t j) {
      const Index<n> c = detail::unlinear<n>(j, per_axis);
      std::int32_t v;
      if (cdr.grid.chunk_uniform(c, v)) {
        out.grid.set_chunk(c, out.grid.chunk_builder(map(v)));
        return;
      }
      typename G::ChunkBuilder builder = out.grid.chunk_builder(out.surround);
      std::array<std::int32_t, static_cast<std::size_t>(G::kTileCells)> values;
      std::array<std::uint8_t, static_cast<std::size_t>(G::kTileCells)> mask;
      detail::for_each_tile_of_chunk<n>(cdr.grid, c, [&](int t, const Index<n>& tile) {
        if (cdr.grid.tile_uniform(tile)) {
          builder.set_uniform(t, map(cdr.grid.tile_value(tile)));
          return;
        }
        cdr.grid.read_tile(tile, values);
        for (std::int32_t& x : values) x = map(x);
        cdr.grid.in_grid_mask(c, t, mask);
        builder.set_values(t, values, mask);
      });
      out.grid.set_chunk(c, std::move(builder));
    });
  });
  return out;
}

template <int n>
class Resampler {
 public:
  using G = Grid<n>;

  Resampler(const Cdr<n>& cdr, const Frame<n>& frame, const Quant& quant,
            const ConvertOptions& options)
      : cdr_(cdr), frame_(frame), quant_(quant), options_(options) {
    const Quant& q = cdr.quant;
    const Interval sigma(cdr.frame.sigma);
    reach_ = q.rad(q.m).hi;
    saturation_ = (Interval(quant.gamma) * Interval(static_cast<double>(quant.m))).hi;
    saturated_cells_ = detail::sabotage_saturated_cells(  // core/sabotage.hpp: tests only
        sqr(Interval(q.rad(q.m).lo)).lo > (sqr(sigma) * Interval(n / 4.0)).hi);  // SPEC §3.2
    half_sigma_up_ = (sigma * Interval(0.5)).hi;
    same_sigma_ = frame.sigma == cdr.frame.sigma;
    for (int i = 0; i < n; ++i)
      shift_[i] = Interval(frame.origin[i]) - Interval(cdr.frame.origin[i]);
    const RoundingScope scope(RoundingScope::Mode::nearest);
    make_offsets();
  }

  /// The surround alone (±m′, or cedar::Error saying why it cannot be certified).
  std::int32_t saturated_surround() const { return surround(); }

  Cdr<n> run() {
    Cdr<n> out;
    out.frame = frame_;
    out.quant = quant_;
    detail::in_arena(options_.exec, [&] {
      out.surround = surround();
      out.grid = grid(out.surround);
    });
    return out;
  }

 private:
  struct BallOffset {
    Index<n> d;
    std::int32_t too_small;  // |u| ≤ too_small: the ball cannot reach a point of the cell
    double distance;         // from the (slightly grown) cell to ċ(p + d)
    double lower;            // a certified lower bound of that distance
  };
  struct GapOffset {
    Index<n> d;
    double squared;  // a lower bound of the squared distance from the cell to cell p + d
  };
  /// What went wrong at a new cell: an inconsistency (balls of both signs hold its centre) or a
  /// surround claim that cannot be certified.
  struct Failure {
    bool failed = false;
    bool inconsistent = false;
    Index<n> cell{};
    std::int32_t value = 0;
    std::array<Index<n>, 2> ball{};            // K cells by sign (0: interior, 1: exterior)
    std::array<std::int32_t, 2> ball_value{};  // their values
  };
  using FirstFailure = detail::FirstFailure<Failure>;

  // ---- set-up (RoundingScope(nearest)) ------------------------------------------------------

  [[gnu::noinline]] void make_offsets() {
    const double sigma = cdr_.frame.sigma;
    const double gamma = cdr_.quant.gamma;
    // Slack for a new centre that the rounded division puts in a neighbour of its cell.
    constexpr double eta = 1e-3;
    const auto r_max =
        static_cast<std::int64_t>(std::floor(std::max(reach_, saturation_) / sigma + 2.0));
    Index<n> lo, hi;
    for (int i = 0; i < n; ++i) {
      lo[i] = -r_max;
      hi[i] = r_max + 1;
    }
    radius_ = 0;
    detail::for_each_index<n>(lo, hi, [&](const Index<n>& d) {
      double s1 = 0.0, s2 = 0.0;
      for (int i = 0; i < n; ++i) {
        const double a = std::fabs(static_cast<double>(d[i]));
        const double g1 = std::max(a - 0.5 - eta, 0.0), g2 = std::max(a - 1.0 - eta, 0.0);
        s1 += g1 * g1;
        s2 += g2 * g2;
      }
      bool used = false;
      const double d1 = sigma * std::sqrt(s1);
      if (d1 < reach_ * (1.0 + 1e-9)) {
        const double a = std::floor(d1 * (1.0 - 1e-9) / gamma + 0.5) - 1.0;
        balls_.push_back(BallOffset{
            d, static_cast<std::int32_t>(std::clamp(a, 0.0, static_cast<double>(cdr_.quant.m))), d1,
            d1 * (1.0 - 1e-9)});
        used = true;
      }
      if (saturated_cells_ && sigma * std::sqrt(s2) < saturation_ * (1.0 + 1e-9)) {
        gaps_.push_back(GapOffset{d, sigma * sigma * s2 * (1.0 - 1e-9)});
        used = true;
      }
      if (used) {
        for (int i = 0; i < n; ++i) radius_ = std::max<std::int64_t>(radius_, std::abs(d[i]));
      }
    });
    const auto lexicographic = [](const Index<n>& a, const Index<n>& b) {
      for (int i = n - 1; i >= 0; --i) {
        if (a[i] != b[i]) return a[i] < b[i];
      }
      return false;
    };
    std::sort(balls_.begin(), balls_.end(), [&](const BallOffset& a, const BallOffset& b) {
      return a.distance != b.distance ? a.distance < b.distance : lexicographic(a.d, b.d);
    });
    std::sort(gaps_.begin(), gaps_.end(), [&](const GapOffset& a, const GapOffset& b) {
      return a.squared != b.squared ? a.squared < b.squared : lexicographic(a.d, b.d);
    });
    ball_radius_ = gap_radius_ = 0;
    near_balls_ = 0;
    for (const BallOffset& o : balls_) {
      std::int64_t r = 0;
      for (int i = 0; i < n; ++i) r = std::max<std::int64_t>(r, std::abs(o.d[i]));
      ball_radius_ = std::max(ball_radius_, r);
      if (r <= 1) ++near_balls_;  // they come first: D ≤ 0.5σ√n < 1.5σ
    }
    for (const GapOffset& o : gaps_) {
      for (int i = 0; i < n; ++i)
        gap_radius_ = std::max<std::int64_t>(gap_radius_, std::abs(o.d[i]));
    }
    // Blocks of new cells whose neighbourhood in K stays small: at most 8 cells of K per axis.
    block_ = 8;
    while (block_ > 1 && static_cast<double>(block_ - 1) * frame_.sigma > 8.0 * sigma) block_ /= 2;
  }

  // ---- certified pieces (RoundingScope(upward)) ---------------------------------------------

  /// The cell of K holding the new centre j along axis i (up to rounding: the offsets allow for
  /// a neighbour), clamped far beyond any image.
  std::int64_t cell_of(int i, std::int64_t j) const noexcept {
    const Interval a = upward::add(
        shift_[i],
        upward::unchecked::mul(Interval(frame_.sigma), Interval(static_cast<double>(j) + 0.5)));
    const double t = std::floor((0.5 * a.lo + 0.5 * a.hi) / cdr_.frame.sigma);
    constexpr double limit = 4503599627370496.0;  // 2⁵²
    return static_cast<std::int64_t>(std::clamp(t, -limit, limit));
  }
  /// Enclosure of the offset c′_i − ċ_i(q) from the centre of K's cell q to the new centre j.
  Interval offset(int i, std::int64_t j, std::int64_t q) const noexcept {
    using upward::unchecked::mul;
    Interval term;
    if (same_sigma_) {
      term = mul(Interval(frame_.sigma), Interval(static_cast<double>(j - q)));
    } else {
      term = upward::sub(mul(Interval(frame_.sigma), Interval(static_cast<double>(j) + 0.5)),
                         mul(Interval(cdr_.frame.sigma), Interval(static_cast<double>(q) + 0.5)));
    }
    return upward::add(shift_[i], term);
  }

  static constexpr std::size_t kCells = static_cast<std::size_t>(G::kTileCells);

  struct Scratch {
    detail::Window<n> window;
    std::array<std::vector<std::int64_t>, n> cell;  // per axis: K cell of each new index
    std::array<std::vector<double>, n> distance;    // per axis [new × window]: RU(offset²)
    std::array<std::vector<std::uint8_t>, n> zero;  // offset exactly 0
    std::array<std::vector<double>, n> gap;         // RD(gap²) to the cell
    std::vector<std::int64_t> ball_at, gap_at;      // window offsets of the candidates
    std::vector<std::uint8_t> ball_core, gap_core;  // saturated_core of the window, per list
    std::vector<std::int64_t> run_start, run_end;   // saturated_core's line buffers
    std::array<std::int32_t, kCells> values;
    std::array<std::uint8_t, kCells> mask;
  };

  /// core[k] = 1 when every cell within Chebyshev distance `radius` of window cell k lies in the
  /// window and holds k's value, ±m. Separable: per axis, runs of equal cells whose lower-
  /// dimensional cubes are already uniform.
  void saturated_core(Scratch& s, std::int64_t radius, std::vector<std::uint8_t>& core) const {
    const detail::Window<n>& w = s.window;
    const std::int32_t* values = w.values.data();
    core.resize(w.values.size());
    std::uint8_t* c = core.data();
    for (std::size_t k = 0; k < core.size(); ++k) c[k] = std::abs(values[k]) == cdr_.quant.m;
    for (int a = 0; a < n; ++a) {
      Index<n> lines = w.extent;
      lines[a] = 1;
      const std::int64_t length = w.extent[a], step = w.stride[a];
      s.run_start.resize(static_cast<std::size_t>(length));
      s.run_end.resize(static_cast<std::size_t>(length));
      std::int64_t* start = s.run_start.data();
      std::int64_t* end = s.run_end.data();
      detail::for_each_index<n>(Index<n>{}, lines, [&](const Index<n>& line) {
        std::int64_t base = 0;
        for (int i = 0; i < n; ++i) base += line[i] * w.stride[i];
        const std::int32_t* v = values + base;
        std::uint8_t* cl = c + base;
        // start[x] (end[x]): the first (last) cell of the run of equal, uniform cells holding x.
        for (std::int64_t x = 0, at = 0; x < length; ++x, at += step) {
          start[x] = !cl[at]                                           ? x + 1
                     : x > 0 && cl[at - step] && v[at - step] == v[at] ? start[x - 1]
                                                                       : x;
        }
        for (std::int64_t x = length - 1, at = x * step; x >= 0; --x, at -= step) {
          end[x] = !cl[at]                                                    ? x - 1
                   : x + 1 < length && cl[at + step] && v[at + step] == v[at] ? end[x + 1]
                                                                              : x;
        }
        for (std::int64_t x = 0, at = 0; x < length; ++x, at += step)
          cl[at] = start[x] <= x - radius && end[x] >= x + radius;
      });
    }
  }

  /// The K cells the new cells lo ≤ j < hi may draw on: [w_lo, w_lo + w_ext).
  void neighbourhood(const Index<n>& lo, const Index<n>& hi, Index<n>& w_lo,
                     Index<n>& w_ext) const noexcept {
    for (int i = 0; i < n; ++i) {
      const std::int64_t a = cell_of(i, lo[i]), b = cell_of(i, hi[i] - 1);
      w_lo[i] = a - radius_;
      w_ext[i] = b - a + 1 + 2 * radius_;
    }
  }

  /// True (with the value) when every K cell the new cells lo ≤ j < hi draw on is saturated with
  /// one sign: each of them then evaluates to that sign times m′ (no ball of the other sign, and
  /// the nearest unsaturated cell lies beyond γ′m′).
  bool saturated(const Index<n>& lo, const Index<n>& hi, std::int32_t& value) const {
    if (!saturated_cells_) return false;
    Index<n> w_lo, w_ext, w_hi;
    neighbourhood(lo, hi, w_lo, w_ext);
    for (int i = 0; i < n; ++i) w_hi[i] = w_lo[i] + w_ext[i];
    const std::int32_t u = cdr_.value(w_lo);
    if (std::abs(u) != cdr_.quant.m || !detail::window_uniform<n>(cdr_, w_lo, w_hi, u))
      return false;
    value = u > 0 ? quant_.m : -quant_.m;
    return true;
  }

  /// Evaluates the new cells lo ≤ j < hi for which want(j), handing each value to put(j, v).
  /// The first failure is recorded (its cell gets 0).
  template <class Want, class Put>
  void block(const Index<n>& lo, const Index<n>& hi, Scratch& s, Failure& failure, Want&& want,
             Put&& put) const {
    Index<n> w_lo, w_ext;
    neighbourhood(lo, hi, w_lo, w_ext);
    detail::fill_window<n>(cdr_, w_lo, w_ext, s.window);
    const detail::Window<n>& w = s.window;
    for (int i = 0; i < n; ++i) {
      const auto ai = static_cast<std::size_t>(i);
      const auto count = static_cast<std::size_t>(hi[i] - lo[i]);
      const auto ext = static_cast<std::size_t>(w_ext[i]);
      s.cell[ai].resize(count);
      s.distance[ai].resize(count * ext);
      s.zero[ai].resize(count * ext);
      s.gap[ai].resize(count * ext);
      for (std::size_t jl = 0; jl < count; ++jl) {
        const std::int64_t j = lo[i] + static_cast<std::int64_t>(jl);
        s.cell[ai][jl] = cell_of(i, j);
        for (std::size_t ql = 0; ql < ext; ++ql) {
          const Interval d = offset(i, j, w_lo[i] + static_cast<std::int64_t>(ql));
          const std::size_t k = jl * ext + ql;
          s.distance[ai][k] = upward::sqr(d).hi;
          s.zero[ai][k] = d.lo == 0.0 && d.hi == 0.0;
          const double mig = std::max({d.lo, -d.hi, 0.0});  // exact
          const double g = std::max(sub_down(mig, half_sigma_up_), 0.0);
          s.gap[ai][k] = mul_down(g, g);
        }
      }
    }
    s.ball_at.resize(balls_.size());
    for (std::size_t k = 0; k < balls_.size(); ++k) {
      std::int64_t o = 0;
      for (int i = 0; i < n; ++i) o += balls_[k].d[i] * w.stride[i];
      s.ball_at[k] = o;
    }
    s.gap_at.resize(gaps_.size());
    for (std::size_t k = 0; k < gaps_.size(); ++k) {
      std::int64_t o = 0;
      for (int i = 0; i < n; ++i) o += gaps_[k].d[i] * w.stride[i];
      s.gap_at[k] = o;
    }
    saturated_core(s, ball_radius_, s.ball_core);
    if (saturated_cells_) saturated_core(s, gap_radius_, s.gap_core);
    detail::for_each_index<n>(lo, hi, [&](const Index<n>& j) {
      if (!want(j)) return;
      put(j, evaluate(s, lo, w_lo, w_ext, j, failure));
    });
  }

  /// The value of new cell j (see the file comment).
  std::int32_t evaluate(const Scratch& s, const Index<n>& lo, const Index<n>& w_lo,
                        const Index<n>& w_ext, const Index<n>& j, Failure& failure) const {
    const detail::Window<n>& w = s.window;
    std::array<std::size_t, n> row;  // per axis: the table entry of the new index and K cell p
    Index<n> p;
    std::int64_t own = 0;
    for (int i = 0; i < n; ++i) {
      const auto ai = static_cast<std::size_t>(i);
      const auto jl = static_cast<std::size_t>(j[i] - lo[i]);
      p[i] = s.cell[ai][jl];
      own += (p[i] - w_lo[i]) * w.stride[i];
      row[ai] = jl * static_cast<std::size_t>(w_ext[i]) + static_cast<std::size_t>(p[i] - w_lo[i]);
    }
    const Quant& q = cdr_.quant;
    std::array<double, 2> best = {0.0, 0.0};     // ℓ by sign (0: interior, 1: exterior)
    std::array<std::int32_t, 2> exact = {0, 0};  // carried-over claims of coincident centres
    std::array<bool, 2> found = {false, false};
    std::array<std::size_t, 2> from = {0, 0};  // the ball, for messages
    // Inside a cube of one saturated value, the nearest centres decide (a farther ball, of the
    // same radius, is skipped by the test below anyway).
    const std::size_t ball_count =
        s.ball_core[static_cast<std::size_t>(own)] ? near_balls_ : balls_.size();
    for (std::size_t k = 0; k < ball_count; ++k) {
      const BallOffset& o = balls_[k];
      const std::int32_t u = w.values[static_cast<std::size_t>(own + s.ball_at[k])];
      if (std::abs(u) <= o.too_small) continue;  // u = 0 included
      const std::size_t sign = u > 0 ? 1 : 0;
      const double r = mul_down(q.gamma, std::fabs(static_cast<double>(u)) - 0.5);
      // ℓ ≤ r − (distance) ≤ best: this ball can neither raise the claim of its sign nor, when
      // best = 0, hold the centre. (The own cell, first, is never skipped: its distance is 0.)
      if (r <= add_down(best[sign], o.lower)) continue;
      double d2 = 0.0;
      bool zero = true;
      for (int i = 0; i < n; ++i) {
        const auto ai = static_cast<std::size_t>(i);
        const std::size_t at =
            static_cast<std::size_t>(static_cast<std::int64_t>(row[ai]) + o.d[i]);
        d2 = add_up(d2, s.distance[ai][at]);
        zero = zero && s.zero[ai][at];
      }
      if (zero) {
        const std::int32_t a =
            detail::carry_magnitude(std::abs(u), q.gamma, quant_.gamma, quant_.m);
        if (!found[sign] || a > exact[sign]) from[sign] = k;
        exact[sign] = std::max(exact[sign], a);
        found[sign] = true;
        continue;
      }
      if (d2 >= square_up(r)) continue;
      const double l = sub_down(r, upward::sqrt_up(d2));
      if (!(l > 0.0)) continue;
      if (!found[sign] || l > best[sign]) from[sign] = k;
      best[sign] = std::max(best[sign], l);
      found[sign] = true;
    }
    std::array<bool, 2> union_found = {false, false};
    if (saturated_cells_) {
      const std::int32_t u = w.values[static_cast<std::size_t>(own)];
      // (ℓ₂ ≤ γ′m′: nothing to gain once the single balls certify that much.)
      if (std::abs(u) == q.m && best[u > 0 ? 1 : 0] < saturation_) {
        const std::size_t sign = u > 0 ? 1 : 0;
        double g2 = std::numeric_limits<double>::infinity();
        // No unsaturated cell among the candidates when the whole cube is saturated.
        const std::size_t gap_count = s.gap_core[static_cast<std::size_t>(own)] ? 0 : gaps_.size();
        for (std::size_t k = 0; k < gap_count; ++k) {
          const GapOffset& o = gaps_[k];
          if (o.squared >= g2) break;  // no farther candidate can be nearer
          if (w.values[static_cast<std::size_t>(own + s.gap_at[k])] == u) continue;
          double sum = 0.0;
          for (int i = 0; i < n; ++i) {
            const auto ai = static_cast<std::size_t>(i);
            sum = add_down(
                sum,
                s.gap[ai][static_cast<std::size_t>(static_cast<std::int64_t>(row[ai]) + o.d[i])]);
          }
          g2 = std::min(g2, sum);
        }
        const double l = std::min(saturation_, upward::sqrt_down(std::min(g2, 1e300)));
        if (l > 0.0) {
          best[sign] = std::max(best[sign], l);
          union_found[sign] = true;
        }
      }
    }
    const bool interior = found[0] || union_found[0], exterior = found[1] || union_found[1];
    if (interior && exterior) {
      if (!failure.failed) {
        failure.failed = true;
        failure.inconsistent = true;
        failure.cell = j;
        for (std::size_t sign = 0; sign < 2; ++sign) {
          Index<n> b = p;
          if (found[sign]) {
            for (int i = 0; i < n; ++i) b[i] += balls_[from[sign]].d[i];
          }
          failure.ball[sign] = b;
          failure.ball_value[sign] = w.at(b);
        }
      }
      return 0;
    }
    if (!interior && !exterior) return 0;
    const std::size_t sign = exterior ? 1 : 0;
    const std::int32_t a =
        std::max(detail::magnitude_down(best[sign], quant_.gamma, quant_.m), exact[sign]);
    return sign ? a : -a;
  }

  // ---- the grid ----------------------------------------------------------------------------

  Grid<n> grid(std::int32_t fill) const {
    Grid<n> g(frame_.size, Grid<n>::width_for(quant_.m), fill);
    const Index<n> per_axis = g.chunk_counts();
    FirstFailure first;
    detail::parallel_chunks(g.chunk_count(), options_.exec, [&](std::int64_t k) {
      const Index<n> c = detail::unlinear<n>(k, per_axis);
      typename G::ChunkBuilder builder = g.chunk_builder(fill);
      Failure failure;
      {
        const RoundingScope scope(RoundingScope::Mode::upward);
        chunk(g, c, builder, failure);
      }
      first.offer(k, failure);
      g.set_chunk(c, std::move(builder));
    });
    if (first.failure.failed) throw Error(message(first.failure));
    return g;
  }

  [[gnu::noinline]] void chunk(const Grid<n>& g, const Index<n>& c,
                               typename G::ChunkBuilder& builder, Failure& failure) const {
    Index<n> base, end;
    for (int i = 0; i < n; ++i) {
      base[i] = c[i] * G::kChunkSide;
      end[i] = std::min<std::int64_t>(base[i] + G::kChunkSide, frame_.size[i]);
    }
    std::int32_t v;
    if (options_.prune && saturated(base, end, v)) {
      for (int t = 0; t < G::kTilesPerChunk; ++t) builder.set_uniform(t, v);
      return;
    }
    Scratch s;
    for (int t = 0; t < G::kTilesPerChunk; ++t) {
      Index<n> lo, hi;
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        lo[i] = base[i] + ((t >> (3 * i)) & 7) * G::kTileSide;
        hi[i] = std::min<std::int64_t>(lo[i] + G::kTileSide, frame_.size[i]);
        inside = inside && lo[i] < frame_.size[i];
      }
      if (!inside) continue;
      if (options_.prune && saturated(lo, hi, v)) {
        builder.set_uniform(t, v);
        continue;
      }
      s.values.fill(0);
      const auto put = [&](const Index<n>& j, std::int32_t value) {
        int k = 0;
        for (int i = n - 1; i >= 0; --i) k = k * G::kTileSide + static_cast<int>(j[i] - lo[i]);
        s.values[static_cast<std::size_t>(k)] = value;
      };
      const auto all = [](const Index<n>&) { return true; };
      // Blocks of block_ⁿ new cells inside the tile.
      Index<n> b_lo, b_hi;
      for (int i = 0; i < n; ++i) {
        b_lo[i] = 0;
        b_hi[i] = (hi[i] - lo[i] + block_ - 1) / block_;
      }
      detail::for_each_index<n>(b_lo, b_hi, [&](const Index<n>& b) {
        Index<n> blo, bhi;
        for (int i = 0; i < n; ++i) {
          blo[i] = lo[i] + b[i] * block_;
          bhi[i] = std::min<std::int64_t>(blo[i] + block_, hi[i]);
        }
        std::int32_t u;
        if (block_ < G::kTileSide && options_.prune && saturated(blo, bhi, u)) {
          detail::for_each_index<n>(blo, bhi, [&](const Index<n>& j) { put(j, u); });
          return;
        }
        block(blo, bhi, s, failure, all, put);
      });
      g.in_grid_mask(c, t, s.mask);
      builder.set_values(t, s.values, s.mask);
    }
  }

  // ---- the surround ------------------------------------------------------------------------

  /// The bounding box [lo, hi) of K's cells that are not saturated with the surround's value;
  /// false when there is none.
  bool unsaturated_box(Index<n>& lo, Index<n>& hi) const {
    const Grid<n>& grid = cdr_.grid;
    const Index<n> tiles = grid.tile_counts();
    bool any = false;
    const auto include = [&](const Index<n>& a, const Index<n>& b) {
      for (int i = 0; i < n; ++i) {
        lo[i] = any ? std::min(lo[i], a[i]) : a[i];
        hi[i] = any ? std::max(hi[i], b[i]) : b[i];
      }
      any = true;
    };
    detail::for_each_index<n>(Index<n>{}, grid.chunk_counts(), [&](const Index<n>& c) {
      std::int32_t v;
      if (grid.chunk_uniform(c, v) && v == cdr_.surround) return;
      for (int t = 0; t < G::kTilesPerChunk; ++t) {
        Index<n> tile, a, b;
        bool inside = true;
        for (int i = 0; i < n; ++i) {
          tile[i] = c[i] * G::kChunkTiles + ((t >> (3 * i)) & 7);
          inside = inside && tile[i] < tiles[i];
          a[i] = tile[i] * G::kTileSide;
          b[i] = std::min<std::int64_t>(a[i] + G::kTileSide, cdr_.frame.size[i]);
        }
        if (!inside || (grid.tile_uniform(tile) && grid.tile_value(tile) == cdr_.surround))
          continue;
        include(a, b);
      }
    });
    return any;
  }

  /// A certified upper bound of the distance from any centre of the new lattice to the nearest
  /// centre of K's lattice: per axis σ/2, or less when σ′/σ = a/b (b ≤ 64) exactly, for then the
  /// new centres meet K's lattice at b offsets only.
  double lattice_gap() const {
    const double sigma = cdr_.frame.sigma;
    Interval sum(0.0);
    for (int i = 0; i < n; ++i) {
      double worst = (Interval(sigma) * Interval(0.5)).hi;
#if CEDAR_EXACT_PRODUCT
      for (std::int64_t b = 1; b <= 64; ++b) {
        const double a = std::nearbyint(frame_.sigma * static_cast<double>(b) / sigma);
        if (!(a >= 1.0 && a <= 1e15)) continue;
        if (static_cast<detail::ExactProduct>(frame_.sigma) * static_cast<double>(b) !=
            static_cast<detail::ExactProduct>(sigma) * a)
          continue;
        // New centre j sits at t = (o′ − o)/σ + (a/b)(j + ½) − ½ cell pitches from K's centres;
        // over all j, t mod 1 takes the values t₀ + r/b.
        const Interval t0 = shift_[i] / Interval(sigma) +
                            Interval(a) / Interval(2.0 * static_cast<double>(b)) - Interval(0.5);
        double far = 0.0;
        for (std::int64_t r = 0; r < b; ++r) {
          const Interval t =
              t0 + Interval(static_cast<double>(r)) / Interval(static_cast<double>(b));
          const double k = std::nearbyint(mid(t));
          far = std::max(far, std::min(0.5, abs(t - Interval(k)).hi));
        }
        worst = std::min(worst, (Interval(sigma) * Interval(far)).hi);
        break;
      }
#endif
      sum = sum + sqr(Interval(worst));
    }
    return sqrt(sum).hi;
  }

  /// SPEC §6.4 surround (see the file comment).
  std::int32_t surround() const {
    const std::int32_t v = cdr_.surround;
    const std::int32_t sign = v > 0 ? 1 : -1;
    const double sigma = cdr_.frame.sigma;
    // The boxes of K cells (world) near which outside centres are evaluated, and the claim
    // certified everywhere else.
    Index<n> lo, hi;
    double margin;
    std::int32_t far;
    std::string far_why;
    if (saturated_cells_ && std::abs(v) == cdr_.quant.m) {
      if (!unsaturated_box(lo, hi)) return sign * quant_.m;
      margin = saturation_;
      far = quant_.m;
    } else {
      for (int i = 0; i < n; ++i) {
        lo[i] = 0;
        hi[i] = cdr_.frame.size[i];
      }
      margin = reach_;
      const double rho = lattice_gap();
      const double l = (Interval(cdr_.quant.rad(v).lo) - Interval(rho)).lo;
      {
        const RoundingScope scope(RoundingScope::Mode::upward);
        far = detail::magnitude_down(upward::fence(l), quant_.gamma, quant_.m);
      }
      far_why = "the surround balls of radius " + detail::format_number(cdr_.quant.rad(v).lo) +
                " reach centres outside the new domain that lie up to " +
                detail::format_number(rho) + " from the nearest centre of the input";
      if (far == 0) {
        throw Error(
            "resample: cannot certify the value of the cells outside the new domain: " + far_why +
            " (give the new frame a cell size σ·a/b and an origin on the "
            "input's lattice, or use a larger δ)");
      }
    }
    // The new cells (outside the new domain) whose centres lie within margin + 2σ of those K
    // cells; J = [j_lo, j_hi) with generous rounding.
    Index<n> j_lo, j_hi;
    {
      const RoundingScope scope(RoundingScope::Mode::nearest);
      for (int i = 0; i < n; ++i) {
        const double o = cdr_.frame.origin[i];
        const double a = o + sigma * static_cast<double>(lo[i]) - margin - 2.0 * sigma;
        const double b = o + sigma * static_cast<double>(hi[i]) + margin + 2.0 * sigma;
        constexpr double limit = 4503599627370496.0;  // 2⁵²
        j_lo[i] = static_cast<std::int64_t>(
            std::clamp(std::floor((a - frame_.origin[i]) / frame_.sigma) - 2.0, -limit, limit));
        j_hi[i] = static_cast<std::int64_t>(
            std::clamp(std::ceil((b - frame_.origin[i]) / frame_.sigma) + 3.0, -limit, limit));
      }
    }
    // Blocks of the new lattice (aligned to block_) meeting J outside the domain.
    std::vector<Index<n>> blocks;
    Index<n> b_lo, b_hi;
    for (int i = 0; i < n; ++i) {
      b_lo[i] = detail::floor_div(j_lo[i], block_);
      b_hi[i] = detail::floor_div(j_hi[i] - 1, block_) + 1;
    }
    detail::for_each_index<n>(b_lo, b_hi, [&](const Index<n>& b) {
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        const std::int64_t a = std::max(b[i] * block_, j_lo[i]);
        const std::int64_t e = std::min((b[i] + 1) * block_, j_hi[i]);
        inside = inside && a >= 0 && e <= frame_.size[i];
      }
      if (!inside) blocks.push_back(b);
    });
    std::atomic<std::int32_t> magnitude{far};
    FirstFailure first;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks.size(), 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        Scratch s;
                        for (std::size_t k = r.begin(); k < r.end(); ++k) {
                          std::int32_t least = quant_.m;
                          Failure failure;
                          {
                            const RoundingScope scope(RoundingScope::Mode::upward);
                            outside_block(blocks[k], j_lo, j_hi, sign, s, least, failure);
                          }
                          first.offer(static_cast<std::int64_t>(k), failure);
                          std::int32_t m = magnitude.load();
                          while (least < m && !magnitude.compare_exchange_weak(m, least)) {
                          }
                        }
                      });
    if (first.failure.failed) throw Error(message(first.failure));
    const std::int32_t least = magnitude.load();
    if (least != quant_.m) {
      // The format (docs/format.md) needs the surround saturated, ±m′: an image whose outside
      // cells claim less is refused by its own validator, so none is built (issue 11, bug 6).
      const double certified = (Interval(quant_.gamma) * Interval(least - 0.5)).lo;
      throw Error(
          "resample: cannot certify the value of the cells outside the new domain: the format "
          "needs them saturated (" +
          std::string(sign > 0 ? "+" : "-") + std::to_string(quant_.m) + ", at least delta " +
          detail::format_number(quant_.delta()) + " from the shape), but the input certifies " +
          "only " + std::to_string(least) + " (about " + detail::format_number(certified) +
          ") at some of them" + (far_why.empty() ? "" : " (" + far_why + ")") +
          "; give a delta of at most " + detail::format_number(certified) +
          ", or remake the input with a larger domain or a larger delta");
    }
    return sign * least;
  }

  [[gnu::noinline]] void outside_block(const Index<n>& b, const Index<n>& j_lo,
                                       const Index<n>& j_hi, std::int32_t sign, Scratch& s,
                                       std::int32_t& least, Failure& failure) const {
    Index<n> lo, hi;
    for (int i = 0; i < n; ++i) {
      lo[i] = std::max(b[i] * block_, j_lo[i]);
      hi[i] = std::min((b[i] + 1) * block_, j_hi[i]);
    }
    std::int32_t v;
    if (options_.prune && saturated(lo, hi, v) && v == sign * quant_.m) return;
    const auto outside = [&](const Index<n>& j) { return !frame_.contains(j); };
    block(lo, hi, s, failure, outside, [&](const Index<n>& j, std::int32_t u) {
      if (failure.failed) return;
      if (u * sign <= 0) {
        failure.failed = true;
        failure.cell = j;
        failure.value = u;
        return;
      }
      least = std::min(least, std::abs(u));
    });
  }

  std::string message(const Failure& f) const {
    std::vector<double> centre(n);
    {
      const RoundingScope scope(RoundingScope::Mode::nearest);
      for (int i = 0; i < n; ++i)
        centre[static_cast<std::size_t>(i)] =
            frame_.origin[i] + frame_.sigma * (static_cast<double>(f.cell[i]) + 0.5);
    }
    std::string at = "(";
    for (int i = 0; i < n; ++i)
      at += (i ? ", " : "") + detail::format_number(centre[static_cast<std::size_t>(i)]);
    at += ")";
    const std::string where = "new cell " + detail::index_text<n>(f.cell) + " centre " + at;
    if (f.inconsistent) {
      return "resample: the input CDR is inconsistent (check it with check_consistent): the " +
             where + " lies inside both an interior claim (cell " +
             detail::index_text<n>(f.ball[0]) + ", value " + std::to_string(f.ball_value[0]) +
             ") and an exterior claim (cell " + detail::index_text<n>(f.ball[1]) + ", value " +
             std::to_string(f.ball_value[1]) + ")";
    }
    return "resample: cannot certify the value of the cells outside the new domain: the " + where +
           (frame_.contains(f.cell) ? "" : " (outside the new domain)") + " gets " +
           std::to_string(f.value) + ", not a claim of the surround's sign " +
           (cdr_.surround > 0 ? "+" : "-") +
           " (the new domain cuts into the input's band; enlarge it)";
  }

  const Cdr<n>& cdr_;
  const Frame<n>& frame_;
  const Quant& quant_;
  const ConvertOptions& options_;
  double reach_ = 0.0;       // RU(rad(m)): no ball of K is larger
  double saturation_ = 0.0;  // RU(γ′m′): a certified distance this large quantises to m′
  bool saturated_cells_ = false;  // rad(m) > σ√n/2: each saturated closed cell is in its ball
  double half_sigma_up_ = 0.0;
  bool same_sigma_ = false;
  std::array<Interval, n> shift_;  // o′ − o per axis
  std::vector<BallOffset> balls_;
  std::vector<GapOffset> gaps_;
  std::int64_t radius_ = 0;                        // the largest |d_i| of any candidate
  std::int64_t ball_radius_ = 0, gap_radius_ = 0;  // the same per list
  std::size_t near_balls_ = 0;                     // the leading balls with |d_i| ≤ 1
  std::int64_t block_ = 8;                         // new cells per block and axis
};

}  // namespace

template <int n>
Cdr<n> resample(const Cdr<n>& cdr, const Frame<n>& frame, const Quant& quant,
                const ConvertOptions& options) {
  const Frame<n> f = Frame<n>::make(frame.sigma, frame.origin, frame.size);
  const Quant q = Quant::make(quant.gamma, quant.m, quant.bits);
  if (cdr.surround == 0) {
    throw Error("resample: the input's surround value is 0 (it must be -m or +m)");
  }
  if (f == cdr.frame && q == cdr.quant) return cdr;
  // Same frame: values carry over one by one, unless the carried surround is no longer
  // saturated (a larger δ′, or m′ that rounds rad(m) down); then the outside cells need the
  // union of the saturated cells, which only the general path certifies.
  if (f == cdr.frame) {
    std::int32_t surround = carry_value(cdr.surround, cdr.quant, q);
    if (std::abs(surround) != q.m) {
      detail::in_arena(options.exec,
                       [&] { surround = Resampler<n>(cdr, f, q, options).saturated_surround(); });
    }
    return carry_over<n>(cdr, q, options, surround);
  }
  return Resampler<n>(cdr, f, q, options).run();
}

template Cdr<1> resample<1>(const Cdr<1>&, const Frame<1>&, const Quant&, const ConvertOptions&);
template Cdr<2> resample<2>(const Cdr<2>&, const Frame<2>&, const Quant&, const ConvertOptions&);
template Cdr<3> resample<3>(const Cdr<3>&, const Frame<3>&, const Quant&, const ConvertOptions&);
template Cdr<4> resample<4>(const Cdr<4>&, const Frame<4>&, const Quant&, const ConvertOptions&);

}  // namespace cedar
