// Issue 16, docs/slices.md "The slice rule" (SPEC §6.4 in the plane, §3.2): the 2-D CDR of the
// section of a 3-D CDR by the plane x_axis = h. A 2-D centre x claims the largest disc that one
// 3-D ball certifies — ball β(q) cuts the plane in the disc of radius ρ_q = √(rad(u)² − t²),
// t = c_axis(q) − h, which holds the disc of radius ρ_q − ‖x − c_P(q)‖ around x (Lemma 1) — or
// that the union of the saturated cells cut by the plane certifies: the distance in the plane from
// x to the nearest column whose cut cells are not all saturated with that sign (Lemma 2, when
// rad(m) > σ√3/2). All bounds are rounded in the safe direction inside RoundingScope(upward).
//
// Cost follows the band: the layers within rad(m) of the plane are collapsed per column first
// (the best disc radius per sign), and a 2-D tile whose neighbourhood of 3-D tiles is uniformly
// saturated with one sign gets ±m′ at once (the value the cell-by-cell rule gives, so
// SliceOptions::prune = false changes only the time).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "cedar/detail/format.hpp"
#include "cedar/detail/frame_upward.hpp"
#include "cedar/detail/interval_upward.hpp"
#include "cedar/error.hpp"
#include "cedar/slice.hpp"
#include "core/first_failure.hpp"
#include "core/index.hpp"
#include "core/parallel.hpp"
#include "core/quantize.hpp"

namespace cedar {
namespace {

using upward::add_down;
using upward::opaque;
using upward::sub_down;

constexpr double kClamp = 4503599627370496.0;  // 2⁵²: indices far beyond any image

std::int64_t floor_index(double x) noexcept {
  return static_cast<std::int64_t>(std::clamp(std::floor(x), -kClamp, kClamp));
}

void check_axis(int axis, const char* what) {
  if (axis < 0 || axis > 2) {
    throw Error(std::string(what) + ": axis must be 0, 1 or 2 (x, y or z), got " +
                std::to_string(axis));
  }
}

class Slicer {
 public:
  Slicer(const Cdr<3>& cdr, int axis, double h, const Frame<2>& frame, const Quant& quant,
         const SliceOptions& options)
      : cdr_(cdr), axis_(axis), h_(h), frame_(frame), quant_(quant), options_(options) {
    const auto plane = slice_plane_axes(axis);
    au_ = plane[0];
    av_ = plane[1];
    sigma_ = cdr.frame.sigma;
    const Quant& q = cdr.quant;
    reach_ = q.rad(q.m).hi;
    saturation_ = (Interval(quant.gamma) * Interval(static_cast<double>(quant.m))).hi;
    saturated_cells_ =
        sqr(Interval(q.rad(q.m).lo)).lo > (sqr(Interval(sigma_)) * Interval(0.75)).hi;
    // Column windows (docs/slices.md): balls within rad(m), the saturation test within γ′m′;
    // +2 for a centre whose rounded column is a neighbour of its true one.
    wb_ = static_cast<std::int64_t>(std::ceil(reach_ / sigma_)) + 2;
    ws_ = static_cast<std::int64_t>(std::ceil(saturation_ / sigma_)) + 2;
    w_ = saturated_cells_ ? std::max(wb_, ws_) : wb_;
    // Ball layers: centres within rad(m) of h, generously; cut layers: slabs holding h.
    const double o = cdr.frame.origin[axis];
    k_lo_ = floor_index((h - reach_ - o) / sigma_ - 0.5) - 1;
    k_hi_ = floor_index((h + reach_ - o) / sigma_ - 0.5) + 2;  // exclusive
    const std::int64_t k0 = floor_index((h - o) / sigma_);
    for (std::int64_t k = k0 - 1; k <= k0 + 1; ++k) {
      const Interval a = Interval(o) + Interval(sigma_) * Interval(static_cast<double>(k));
      const Interval b = Interval(o) + Interval(sigma_) * Interval(static_cast<double>(k) + 1.0);
      if (a.lo <= h && h <= b.hi) cut_.push_back(k);
    }
    k_lo_ = std::min(k_lo_, cut_.front());
    k_hi_ = std::max(k_hi_, cut_.back() + 1);
    cut_lo_ = cut_.front();
    cut_hi_ = cut_.back();
    {
      const RoundingScope scope(RoundingScope::Mode::upward);
      // Drop the layers at either end that no ball reaches (t² ≥ rad(m)²), except cut layers.
      const double reach2 = upward::mul_up(reach_, reach_);
      const auto far_layer = [&](std::int64_t k) {
        const Interval t = upward::sub(upward::affine(o, sigma_, static_cast<double>(k) + 0.5),
                                       Interval::raw(h, h));
        return upward::sqr(t).lo >= reach2 && (k < cut_lo_ || k > cut_hi_);
      };
      while (k_hi_ - k_lo_ > 1 && far_layer(k_lo_)) ++k_lo_;
      while (k_hi_ - k_lo_ > 1 && far_layer(k_hi_ - 1)) --k_hi_;
      layer_t2_up_.resize(static_cast<std::size_t>(k_hi_ - k_lo_));
      for (std::int64_t k = k_lo_; k < k_hi_; ++k) {
        const Interval t = upward::sub(upward::affine(o, sigma_, static_cast<double>(k) + 0.5),
                                       Interval::raw(h, h));
        layer_t2_up_[static_cast<std::size_t>(k - k_lo_)] = upward::sqr(t).hi;
      }
      // ρ per ball layer and magnitude, when m is small enough to tabulate.
      if (q.m <= 4096) {
        const std::size_t row = static_cast<std::size_t>(q.m) + 1;
        disc_table_.resize(row * static_cast<std::size_t>(k_hi_ - k_lo_));
        for (std::int64_t k = k_lo_; k < k_hi_; ++k)
          for (std::int32_t a = 0; a <= q.m; ++a)
            disc_table_[static_cast<std::size_t>(k - k_lo_) * row + static_cast<std::size_t>(a)] =
                disc_radius(k, a);
      }
    }
    const std::int64_t ring_cells =
        static_cast<std::int64_t>(
            std::ceil((std::max(reach_, saturation_) + 3.0 * sigma_) / frame.sigma)) +
        2 + static_cast<std::int64_t>(std::ceil(sigma_ / frame.sigma));
    ring_ = ring_cells;
    make_offsets();
    classify_column_tiles();
  }

  Cdr<2> run() {
    Cdr<2> out;
    out.frame = frame_;
    out.quant = quant_;
    detail::in_arena(options_.exec, [&] {
      out.surround = surround();
      out.grid = grid(out.surround);
    });
    return out;
  }

 private:
  static constexpr int kSide = Grid<2>::kTileSide;

  /// A column offset of the windows, with a certified lower bound (RD) of the distance from
  /// the home column's centre to the column's centre (balls) or closed box (gaps).
  struct Offset {
    std::int64_t du, dv;
    double lower;
  };
  static constexpr std::size_t kTileCells = static_cast<std::size_t>(Grid<2>::kTileCells);

  struct Failure {
    bool failed = false;
    bool inconsistent = false;
    Index<2> cell{};
    std::int32_t value = 0;
  };
  using FirstFailure = detail::FirstFailure<Failure>;

  /// The 3-D index of column (cu, cv) in layer k.
  Index<3> index3(std::int64_t cu, std::int64_t cv, std::int64_t k) const noexcept {
    Index<3> p;
    p[au_] = cu;
    p[av_] = cv;
    p[axis_] = k;
    return p;
  }

  /// The column holding the 2-D centre j along in-plane axis i (0: u, 1: v), up to rounding.
  std::int64_t column_of(int i, std::int64_t j) const noexcept {
    const int a = i == 0 ? au_ : av_;
    const double x = frame_.origin[i] + frame_.sigma * (static_cast<double>(j) + 0.5);
    return floor_index((x - cdr_.frame.origin[a]) / sigma_);
  }

  /// The window offsets, nearest first (ties in a fixed order: deterministic).
  void make_offsets() {
    const RoundingScope scope(RoundingScope::Mode::upward);
    const auto lower = [&](double a, double b) {
      // RD(σ √(a² + b²)) for whole or half-integer a, b ≥ 0 (a² + b² is exact).
      return upward::mul_down(sigma_, upward::sqrt_down(a * a + b * b));
    };
    for (std::int64_t dv = -wb_; dv <= wb_; ++dv)
      for (std::int64_t du = -wb_; du <= wb_; ++du)
        ball_offsets_.push_back(Offset{
            du, dv, lower(static_cast<double>(std::abs(du)), static_cast<double>(std::abs(dv)))});
    const auto gap = [](std::int64_t d) {
      return std::max(0.0, static_cast<double>(std::abs(d)) - 0.5);
    };
    for (std::int64_t dv = -ws_; dv <= ws_; ++dv)
      for (std::int64_t du = -ws_; du <= ws_; ++du)
        gap_offsets_.push_back(Offset{du, dv, lower(gap(du), gap(dv))});
    const auto order = [](const Offset& a, const Offset& b) {
      if (a.lower != b.lower) return a.lower < b.lower;
      return a.dv != b.dv ? a.dv < b.dv : a.du < b.du;
    };
    std::sort(ball_offsets_.begin(), ball_offsets_.end(), order);
    std::sort(gap_offsets_.begin(), gap_offsets_.end(), order);
  }

  // ---- the column tiles: which 8×8 columns are saturated in every ball layer ---------------

  /// Column tiles (8×8 columns, aligned with the 3-D tiles) over the columns any evaluation
  /// reads; class −1 / +1 when every cell of the ball layers there is −m / +m, else 0; and
  /// summed-area tables of the tiles that are not of each class.
  void classify_column_tiles() {
    for (int i = 0; i < 2; ++i) {
      // The blocks surround() evaluates: 8-aligned, from −ring to size + ring.
      const std::int64_t first = kSide * detail::floor_div(-ring_, kSide);
      const std::int64_t last = kSide * (detail::floor_div(frame_.size[i] + ring_ - 1, kSide) + 1);
      const std::int64_t lo = column_of(i, first) - w_ - 2;
      const std::int64_t hi = column_of(i, last) + w_ + 3;
      tile_lo_[i] = detail::floor_div(lo, kSide);
      tile_n_[i] = detail::floor_div(hi, kSide) - tile_lo_[i] + 1;
    }
    const std::int32_t m = cdr_.quant.m, v = cdr_.surround;
    const Grid<3>& g = cdr_.grid;
    const Index<3> tiles = g.tile_counts(), size = cdr_.frame.size;
    const std::int64_t ta_lo = detail::floor_div(k_lo_, kSide);
    const std::int64_t ta_hi = detail::floor_div(k_hi_ - 1, kSide);
    const std::int64_t nu = tile_n_[0], nv = tile_n_[1];
    std::vector<std::int8_t> cls(static_cast<std::size_t>(nu * nv), 0);
    if (saturated_cells_ && options_.prune) {
      for (std::int64_t b = 0; b < nv; ++b) {
        for (std::int64_t a = 0; a < nu; ++a) {
          std::int32_t common = 0;
          bool ok = true;
          for (std::int64_t ta = ta_lo; ta <= ta_hi && ok; ++ta) {
            const Index<3> t = index3(tile_lo_[0] + a, tile_lo_[1] + b, ta);
            bool inside = true, edge = false;
            for (int i = 0; i < 3; ++i) {
              inside = inside && t[i] >= 0 && t[i] < tiles[i];
              edge = edge || (t[i] + 1) * kSide > size[i];
            }
            std::int32_t value;
            if (!inside) {
              value = v;
            } else if (g.tile_uniform(t)) {
              value = g.tile_value(t);
              if (edge && value != v) ok = false;
            } else {
              ok = false;
              break;
            }
            if (std::abs(value) != m || (common != 0 && value != common)) ok = false;
            common = value;
          }
          if (ok)
            cls[static_cast<std::size_t>(a + nu * b)] =
                static_cast<std::int8_t>(common > 0 ? 1 : -1);
        }
      }
    }
    for (int s = 0; s < 2; ++s) {
      std::vector<std::int32_t>& sum = not_class_[s];
      sum.assign(static_cast<std::size_t>((nu + 1) * (nv + 1)), 0);
      const std::int8_t want = s == 0 ? -1 : 1;
      for (std::int64_t b = 0; b < nv; ++b) {
        for (std::int64_t a = 0; a < nu; ++a) {
          const std::int32_t x = cls[static_cast<std::size_t>(a + nu * b)] != want;
          sum[static_cast<std::size_t>((a + 1) + (nu + 1) * (b + 1))] =
              x + sum[static_cast<std::size_t>(a + (nu + 1) * (b + 1))] +
              sum[static_cast<std::size_t>((a + 1) + (nu + 1) * b)] -
              sum[static_cast<std::size_t>(a + (nu + 1) * b)];
        }
      }
    }
  }

  /// ±m′ when every column within the windows of the 2-D cells lo ≤ j < hi lies in a column
  /// tile saturated with one sign; 0 otherwise.
  std::int32_t saturated_block(const Index<2>& lo, const Index<2>& hi) const noexcept {
    if (!saturated_cells_ || !options_.prune) return 0;
    std::array<std::int64_t, 2> a, b;
    for (int i = 0; i < 2; ++i) {
      a[i] = detail::floor_div(column_of(i, lo[i]) - w_ - 1, kSide) - tile_lo_[i];
      b[i] = detail::floor_div(column_of(i, hi[i] - 1) + w_ + 1, kSide) - tile_lo_[i] + 1;
      if (a[i] < 0 || b[i] > tile_n_[i]) return 0;
    }
    const std::int64_t nu1 = tile_n_[0] + 1;
    for (int s = 0; s < 2; ++s) {
      const std::vector<std::int32_t>& sum = not_class_[s];
      const std::int64_t count = sum[static_cast<std::size_t>(b[0] + nu1 * b[1])] -
                                 sum[static_cast<std::size_t>(a[0] + nu1 * b[1])] -
                                 sum[static_cast<std::size_t>(b[0] + nu1 * a[1])] +
                                 sum[static_cast<std::size_t>(a[0] + nu1 * a[1])];
      if (count == 0) return s == 0 ? -quant_.m : quant_.m;
    }
    return 0;
  }

  // ---- the rule, cell by cell (RoundingScope(upward)) ---------------------------------------

  struct Scratch {
    Index<2> col_lo{}, col_n{};
    std::vector<std::int32_t> values;                // [column × ball layer] values of K
    std::array<std::int32_t, 512> tile;              // one 3-D tile (8³ values)
    std::array<std::vector<double>, 2> radius;       // per column and sign: best ρ (0: none)
    std::array<std::vector<std::uint8_t>, 2> unsat;  // per column and sign: cut cells not ±m
    std::array<std::vector<std::int32_t>, 2> mixed;  // summed-area: columns not ±m in all layers
    std::array<std::vector<double>, 2> off2;         // per axis [cell × column]: RU(offset²)
    std::array<std::vector<double>, 2> gap2;         // per axis: RD(gap to the column box²)
    std::array<std::vector<std::int64_t>, 2> home;   // per axis: the column of each cell
  };

  /// ρ lower bound for a value of magnitude a in ball layer k. PRECONDITION: RoundingScope(up).
  CEDAR_KERNEL double disc(std::int64_t k, std::int32_t a) const noexcept {
    if (!disc_table_.empty())
      return disc_table_[static_cast<std::size_t>(k - k_lo_) *
                             static_cast<std::size_t>(cdr_.quant.m + 1) +
                         static_cast<std::size_t>(a)];
    return disc_radius(k, a);
  }
  CEDAR_KERNEL double disc_radius(std::int64_t k, std::int32_t a) const noexcept {
    if (a == 0) return 0.0;
    const double r = upward::mul_down(cdr_.quant.gamma, static_cast<double>(a) - 0.5);
    const double rho2 =
        sub_down(upward::mul_down(r, r), layer_t2_up_[static_cast<std::size_t>(k - k_lo_)]);
    return rho2 > 0.0 ? upward::sqrt_down(rho2) : 0.0;
  }

  /// The values of K on the column box × the ball layers, tile by tile (uniform tiles at once;
  /// cells outside K's domain read the surround).
  void read_values(Scratch& s) const {
    const std::int64_t nk = k_hi_ - k_lo_;
    s.values.resize(static_cast<std::size_t>(s.col_n[0] * s.col_n[1] * nk));
    const Grid<3>& g = cdr_.grid;
    const Index<3> tiles = g.tile_counts();
    Index<3> lo = index3(s.col_lo[0], s.col_lo[1], k_lo_);
    Index<3> hi = index3(s.col_lo[0] + s.col_n[0], s.col_lo[1] + s.col_n[1], k_hi_);
    Index<3> t_lo, t_hi;
    for (int i = 0; i < 3; ++i) {
      t_lo[i] = detail::floor_div(lo[i], kSide);
      t_hi[i] = detail::floor_div(hi[i] - 1, kSide) + 1;
    }
    detail::for_each_index<3>(t_lo, t_hi, [&](const Index<3>& t) {
      bool inside = true;
      for (int i = 0; i < 3; ++i) inside = inside && t[i] >= 0 && t[i] < tiles[i];
      const bool uniform = !inside || g.tile_uniform(t);
      const std::int32_t fill = !inside ? cdr_.surround : uniform ? g.tile_value(t) : 0;
      if (!uniform) g.read_tile(t, s.tile);
      Index<3> a, b;
      for (int i = 0; i < 3; ++i) {
        a[i] = std::max(lo[i], t[i] * kSide);
        b[i] = std::min(hi[i], (t[i] + 1) * kSide);
      }
      detail::for_each_index<3>(a, b, [&](const Index<3>& p) {
        std::int32_t u;
        if (!inside || !cdr_.frame.contains(p)) {
          u = cdr_.surround;
        } else if (uniform) {
          u = fill;
        } else {
          u = s.tile[static_cast<std::size_t>(
              (p[0] - t[0] * kSide) +
              kSide * ((p[1] - t[1] * kSide) + kSide * (p[2] - t[2] * kSide)))];
        }
        const std::int64_t c = (p[au_] - s.col_lo[0]) + s.col_n[0] * (p[av_] - s.col_lo[1]);
        s.values[static_cast<std::size_t>(c * nk + (p[axis_] - k_lo_))] = u;
      });
    });
  }

  /// Fills the scratch for the 2-D cells lo ≤ j < hi.
  [[gnu::noinline]] void prepare(const Index<2>& lo, const Index<2>& hi, Scratch& s) const {
    for (int i = 0; i < 2; ++i) {
      s.col_lo[i] = column_of(i, lo[i]) - w_ - 1;
      s.col_n[i] = column_of(i, hi[i] - 1) + w_ + 2 - s.col_lo[i];
    }
    read_values(s);
    const std::size_t nc = static_cast<std::size_t>(s.col_n[0] * s.col_n[1]);
    const std::int64_t nk = k_hi_ - k_lo_;
    const std::int32_t m = cdr_.quant.m;
    std::array<std::vector<std::uint8_t>, 2> all;  // every ball layer ±m
    for (int sign = 0; sign < 2; ++sign) {
      s.radius[sign].assign(nc, 0.0);
      s.unsat[sign].assign(nc, 0);
      all[sign].assign(nc, 1);
    }
    for (std::size_t c = 0; c < nc; ++c) {
      const std::int32_t* v = s.values.data() + c * static_cast<std::size_t>(nk);
      for (std::int64_t k = k_lo_; k < k_hi_; ++k) {
        const std::int32_t u = v[k - k_lo_];
        if (u != -m) all[0][c] = 0;
        if (u != m) all[1][c] = 0;
        if (k >= cut_lo_ && k <= cut_hi_) {
          if (u != -m) s.unsat[0][c] = 1;
          if (u != m) s.unsat[1][c] = 1;
        }
        if (u == 0) continue;
        const double rho = disc(k, std::abs(u));
        double& best = s.radius[u > 0 ? 1 : 0][c];
        best = std::max(best, rho);
      }
    }
    const std::int64_t nu1 = s.col_n[0] + 1;
    for (int sign = 0; sign < 2; ++sign) {
      std::vector<std::int32_t>& sum = s.mixed[sign];
      sum.assign(static_cast<std::size_t>(nu1 * (s.col_n[1] + 1)), 0);
      for (std::int64_t b = 0; b < s.col_n[1]; ++b) {
        for (std::int64_t a = 0; a < s.col_n[0]; ++a) {
          sum[static_cast<std::size_t>((a + 1) + nu1 * (b + 1))] =
              (all[sign][static_cast<std::size_t>(a + s.col_n[0] * b)] ? 0 : 1) +
              sum[static_cast<std::size_t>(a + nu1 * (b + 1))] +
              sum[static_cast<std::size_t>((a + 1) + nu1 * b)] -
              sum[static_cast<std::size_t>(a + nu1 * b)];
        }
      }
    }
    const double half = 0.5 * sigma_;  // exact
    for (int i = 0; i < 2; ++i) {
      const int ax = i == 0 ? au_ : av_;
      const std::int64_t cells = hi[i] - lo[i];
      s.off2[i].resize(static_cast<std::size_t>(cells * s.col_n[i]));
      s.gap2[i].resize(static_cast<std::size_t>(cells * s.col_n[i]));
      s.home[i].resize(static_cast<std::size_t>(cells));
      for (std::int64_t j = 0; j < cells; ++j) {
        s.home[i][static_cast<std::size_t>(j)] = column_of(i, lo[i] + j) - s.col_lo[i];
        const Interval x =
            upward::affine(frame_.origin[i], frame_.sigma, static_cast<double>(lo[i] + j) + 0.5);
        for (std::int64_t c = 0; c < s.col_n[i]; ++c) {
          const Interval centre = upward::affine(cdr_.frame.origin[ax], sigma_,
                                                 static_cast<double>(s.col_lo[i] + c) + 0.5);
          const Interval d = upward::sub(x, centre);
          const std::size_t at = static_cast<std::size_t>(j * s.col_n[i] + c);
          s.off2[i][at] = upward::sqr(d).hi;
          const double g = std::max(0.0, sub_down(upward::abs(d).lo, half));
          s.gap2[i][at] = upward::mul_down(g, g);
        }
      }
    }
  }

  /// The rule at 2-D cell j (lo + (a, b)); sets failure on an inconsistency.
  [[gnu::noinline]] std::int32_t cell(const Index<2>& lo, std::int64_t a, std::int64_t b,
                                      const Scratch& s, Failure& failure) const {
    const std::int64_t hu = s.home[0][static_cast<std::size_t>(a)];
    const std::int64_t hv = s.home[1][static_cast<std::size_t>(b)];
    const double* off_u = s.off2[0].data() + a * s.col_n[0];
    const double* off_v = s.off2[1].data() + b * s.col_n[1];
    const double* gap_u = s.gap2[0].data() + a * s.col_n[0];
    const double* gap_v = s.gap2[1].data() + b * s.col_n[1];
    if (saturated_cells_ && options_.prune) {
      // Every column within both windows saturated with one sign in every ball layer: the rule
      // gives ±m′ (ℓ₂ ≥ (ws − 1)σ ≥ γ′m′ and no disc of the other sign), so give it at once.
      const std::int64_t nu1 = s.col_n[0] + 1;
      const std::int64_t a0 = hu - w_ - 1, a1 = hu + w_ + 2, b0 = hv - w_ - 1, b1 = hv + w_ + 2;
      for (int sign = 0; sign < 2; ++sign) {
        const std::vector<std::int32_t>& sum = s.mixed[sign];
        if (sum[static_cast<std::size_t>(a1 + nu1 * b1)] -
                sum[static_cast<std::size_t>(a0 + nu1 * b1)] -
                sum[static_cast<std::size_t>(a1 + nu1 * b0)] +
                sum[static_cast<std::size_t>(a0 + nu1 * b0)] ==
            0)
          return sign ? quant_.m : -quant_.m;
      }
    }
    // e ≥ ‖x − ċ(home)‖: the remaining offsets D (nearest first) are at least lb(D) − e away.
    const double e = upward::sqrt_up(off_u[hu] + off_v[hv]);
    std::array<double, 2> best{0.0, 0.0};
    for (const Offset& o : ball_offsets_) {
      // No column from here on can beat the smaller best: r − d ≤ rad(m) − (lb − e).
      if (sub_down(o.lower, e) >= reach_ - std::min(best[0], best[1])) break;
      const std::int64_t cu = hu + o.du, cv = hv + o.dv;
      const std::size_t c = static_cast<std::size_t>(cu + s.col_n[0] * cv);
      for (int sign = 0; sign < 2; ++sign) {
        const double r = s.radius[sign][c];
        if (r <= best[sign]) continue;
        const double d = upward::sqrt_up(off_u[cu] + off_v[cv]);
        best[sign] = std::max(best[sign], sub_down(r, d));
      }
    }
    if (saturated_cells_) {
      // Without an unsaturated column in the window the disc of radius (ws − 1)σ avoids them
      // all (the centre lies in column home ± 1).
      const double cap = upward::mul_down(sigma_, static_cast<double>(ws_ - 1));
      for (int sign = 0; sign < 2; ++sign) {
        if (best[sign] >= saturation_) continue;  // already ±m′
        if (best[1 - sign] > 0.0) continue;       // a disc of the other sign holds the centre
        if (s.unsat[sign][static_cast<std::size_t>(hu + s.col_n[0] * hv)]) continue;  // ℓ₂ ≈ 0
        double nearest = std::numeric_limits<double>::infinity();                     // RD(gap²)
        for (const Offset& o : gap_offsets_) {
          const double lower = sub_down(o.lower, e);  // the remaining gaps are at least this
          if (lower >= cap || (lower > 0.0 && upward::mul_down(lower, lower) >= nearest)) break;
          const std::int64_t cu = hu + o.du, cv = hv + o.dv;
          if (s.unsat[sign][static_cast<std::size_t>(cu + s.col_n[0] * cv)])
            nearest = std::min(nearest, add_down(gap_u[cu], gap_v[cv]));
        }
        const double l2 = nearest == std::numeric_limits<double>::infinity()
                              ? cap
                              : std::min(cap, upward::sqrt_down(nearest));
        best[sign] = std::max(best[sign], l2);
      }
    }
    if (best[0] > 0.0 && best[1] > 0.0) {
      if (!failure.failed) {
        failure.failed = true;
        failure.inconsistent = true;
        failure.cell = Index<2>{{lo[0] + a, lo[1] + b}};
      }
      return 0;
    }
    if (best[1] > 0.0) return detail::magnitude(best[1], quant_.gamma, quant_.m);
    if (best[0] > 0.0) return -detail::magnitude(best[0], quant_.gamma, quant_.m);
    return 0;
  }

  // ---- the grid ----------------------------------------------------------------------------

  Grid<2> grid(std::int32_t fill) const {
    Grid<2> g(frame_.size, Grid<2>::width_for(quant_.m), fill);
    const Index<2> per_axis = g.chunk_counts();
    FirstFailure first;
    detail::parallel_chunks(g.chunk_count(), options_.exec, [&](std::int64_t k) {
      const Index<2> c = detail::unlinear<2>(k, per_axis);
      Grid<2>::ChunkBuilder builder = g.chunk_builder(fill);
      Failure failure;
      Scratch s;
      std::array<std::int32_t, kTileCells> values;
      std::array<std::uint8_t, kTileCells> mask;
      // Groups of 4 × 4 tiles share one prepare over the box of their tiles that need the rule
      // (neighbouring tiles read mostly the same columns).
      constexpr int kGroup = 4;
      for (int group = 0; group < (8 / kGroup) * (8 / kGroup); ++group) {
        std::array<int, kGroup * kGroup> todo;
        int count = 0;
        Index<2> box_lo{
            {std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max()}};
        Index<2> box_hi{
            {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::min()}};
        for (int q = 0; q < kGroup * kGroup; ++q) {
          const int tu = (group % (8 / kGroup)) * kGroup + q % kGroup;
          const int tv = (group / (8 / kGroup)) * kGroup + q / kGroup;
          const int t = tu + 8 * tv;
          Index<2> lo, hi;
          bool inside = true;
          for (int i = 0; i < 2; ++i) {
            lo[i] = c[i] * Grid<2>::kChunkSide + (i == 0 ? tu : tv) * kSide;
            hi[i] = std::min<std::int64_t>(lo[i] + kSide, frame_.size[i]);
            inside = inside && lo[i] < frame_.size[i];
          }
          if (!inside) continue;
          if (const std::int32_t u = saturated_block(lo, hi); u != 0) {
            builder.set_uniform(t, u);
            continue;
          }
          todo[static_cast<std::size_t>(count++)] = t;
          for (int i = 0; i < 2; ++i) {
            box_lo[i] = std::min(box_lo[i], lo[i]);
            box_hi[i] = std::max(box_hi[i], hi[i]);
          }
        }
        if (count == 0) continue;
        {
          const RoundingScope scope(RoundingScope::Mode::upward);
          prepare(box_lo, box_hi, s);
        }
        for (int q = 0; q < count; ++q) {
          const int t = todo[static_cast<std::size_t>(q)];
          Index<2> lo, hi;
          for (int i = 0; i < 2; ++i) {
            lo[i] = c[i] * Grid<2>::kChunkSide + ((t >> (3 * i)) & 7) * kSide;
            hi[i] = std::min<std::int64_t>(lo[i] + kSide, frame_.size[i]);
          }
          values.fill(0);
          {
            const RoundingScope scope(RoundingScope::Mode::upward);
            for (std::int64_t b = lo[1]; b < hi[1]; ++b)
              for (std::int64_t a = lo[0]; a < hi[0]; ++a)
                values[static_cast<std::size_t>((a - lo[0]) + kSide * (b - lo[1]))] =
                    cell(box_lo, a - box_lo[0], b - box_lo[1], s, failure);
          }
          g.in_grid_mask(c, t, mask);
          builder.set_values(t, values, mask);
        }
      }
      first.offer(k, failure);
      g.set_chunk(c, std::move(builder));
    });
    if (first.failure.failed) throw Error(message(first.failure));
    return g;
  }

  // ---- the surround (docs/slices.md "Surround of K′") ----------------------------------------

  std::int32_t surround() const {
    const std::int32_t v = cdr_.surround;
    const std::int32_t sign = v > 0 ? 1 : -1;
    // Beyond the ring every column a centre reads is a 3-D surround column.
    std::int32_t far;
    if (saturated_cells_ && std::abs(v) == cdr_.quant.m) {
      far = quant_.m;
    } else {
      const RoundingScope scope(RoundingScope::Mode::upward);
      const double r = upward::fence(cdr_.quant.rad(v).lo);
      const double half = 0.5 * sigma_;
      const double rho2 = sub_down(upward::mul_down(r, r), upward::mul_up(half, half));
      const double rho = rho2 > 0.0 ? upward::sqrt_down(rho2) : 0.0;
      const double lateral = upward::sqrt_up(upward::mul_up(half, half) * 2.0);
      far = detail::magnitude_down(sub_down(rho, lateral), quant_.gamma, quant_.m);
    }
    if (far == 0) {
      throw Error(
          "slice: cannot certify the value of the cells outside the 2-D domain: the 3-D "
          "surround's balls (radius " +
          detail::format_number(cdr_.quant.rad(v).lo) +
          ") certify no disc there (use a larger delta)");
    }
    std::int32_t least = far;
    Failure failure;
    Scratch s;
    std::array<std::int64_t, 2> b_lo, b_hi;
    for (int i = 0; i < 2; ++i) {
      b_lo[i] = detail::floor_div(-ring_, kSide);
      b_hi[i] = detail::floor_div(frame_.size[i] + ring_ - 1, kSide) + 1;
    }
    for (std::int64_t bv = b_lo[1]; bv < b_hi[1]; ++bv) {
      for (std::int64_t bu = b_lo[0]; bu < b_hi[0]; ++bu) {
        Index<2> lo{{bu * kSide, bv * kSide}}, hi{{lo[0] + kSide, lo[1] + kSide}};
        bool all_inside = true;
        for (int i = 0; i < 2; ++i)
          all_inside = all_inside && lo[i] >= 0 && hi[i] <= frame_.size[i];
        if (all_inside) continue;
        if (const std::int32_t u = saturated_block(lo, hi); u != 0) {
          if (u * sign <= 0) {
            failure = Failure{true, false, lo, u};
            break;
          }
          least = std::min(least, std::abs(u));
          continue;
        }
        const RoundingScope scope(RoundingScope::Mode::upward);
        prepare(lo, hi, s);
        for (std::int64_t b = 0; b < kSide && !failure.failed; ++b) {
          for (std::int64_t a = 0; a < kSide && !failure.failed; ++a) {
            const Index<2> j{{lo[0] + a, lo[1] + b}};
            if (frame_.contains(j)) continue;
            const std::int32_t u = cell(lo, a, b, s, failure);
            if (failure.failed) break;
            if (u * sign <= 0) {
              failure = Failure{true, false, j, u};
              break;
            }
            least = std::min(least, std::abs(u));
          }
        }
        if (failure.failed) break;
      }
      if (failure.failed) break;
    }
    if (failure.failed) throw Error(message(failure));
    return sign * least;
  }

  std::string message(const Failure& f) const {
    const double x = frame_.origin[0] + frame_.sigma * (static_cast<double>(f.cell[0]) + 0.5);
    const double y = frame_.origin[1] + frame_.sigma * (static_cast<double>(f.cell[1]) + 0.5);
    const std::string where = "2-D cell " + detail::index_text<2>(f.cell) + " centre (" +
                              detail::format_number(x) + ", " + detail::format_number(y) +
                              ") of the plane x" + std::to_string(axis_) + " = " +
                              detail::format_number(h_);
    if (f.inconsistent) {
      return "slice: the 3-D CDR is inconsistent (check it with check_consistent): the " + where +
             " lies in an interior and an exterior disc";
    }
    return "slice: cannot certify the value of the cells outside the 2-D domain: the " + where +
           " gets " + std::to_string(f.value) + ", not a claim of the surround's sign (the 2-D " +
           "frame cuts into the section's band; enlarge it)";
  }

  const Cdr<3>& cdr_;
  int axis_, au_ = 0, av_ = 1;
  double h_;
  const Frame<2>& frame_;
  const Quant& quant_;
  const SliceOptions& options_;
  double sigma_ = 1.0;
  double reach_ = 0.0;       // RU(rad(m))
  double saturation_ = 0.0;  // RU(γ′m′)
  bool saturated_cells_ = false;
  std::int64_t wb_ = 0, ws_ = 0, w_ = 0;            // column windows: balls, saturation, both
  std::int64_t k_lo_ = 0, k_hi_ = 0;                // ball layers [k_lo, k_hi)
  std::vector<std::int64_t> cut_;                   // layers whose slab holds h
  std::int64_t cut_lo_ = 0, cut_hi_ = 0;            // their range (consecutive)
  std::vector<double> disc_table_;                  // ρ per ball layer and magnitude (small m)
  std::vector<Offset> ball_offsets_, gap_offsets_;  // the windows, nearest first
  std::vector<double> layer_t2_up_;                 // RU(t²) per ball layer
  std::int64_t ring_ = 0;  // 2-D cells outside the domain evaluated for the surround
  std::array<std::int64_t, 2> tile_lo_{}, tile_n_{};
  std::array<std::vector<std::int32_t>, 2> not_class_;
};

}  // namespace

std::array<int, 2> slice_plane_axes(int axis) {
  check_axis(axis, "slice");
  if (axis == 0) return {1, 2};
  if (axis == 1) return {0, 2};
  return {0, 1};
}

Frame<2> slice_frame(const Frame<3>& frame, int axis) {
  const auto p = slice_plane_axes(axis);
  return Frame<2>::make(frame.sigma, Vec<2>{{frame.origin[p[0]], frame.origin[p[1]]}},
                        Index<2>{{frame.size[p[0]], frame.size[p[1]]}});
}

Frame<2> slice_frame(const Frame<3>& frame, int axis, double sigma) {
  const auto p = slice_plane_axes(axis);
  if (!(sigma > 0.0) || !std::isfinite(sigma)) {
    throw Error("slice: sigma must be a finite number > 0, got " + detail::format_number(sigma));
  }
  Index<2> size;
  double widest = 0.0;
  for (int i = 0; i < 2; ++i) {
    const double extent = frame.sigma * static_cast<double>(frame.size[p[i]]);
    widest = std::max(widest, extent);
    // Counted in double and checked before the cast: at sigma 1e-300 the cast was undefined.
    const double cells = std::ceil(extent / sigma * (1.0 - 1e-12));
    if (!(cells <= static_cast<double>(kMaxCellsPerAxis))) {
      throw Error(
          "slice: sigma " + detail::format_number(sigma) + " gives " +
          (std::isfinite(cells) ? detail::format_number(cells) : std::string("over 1e308")) +
          " cells along plane axis " + std::to_string(i) + ", more than " +
          std::to_string(kMaxCellsPerAxis));
    }
    size[i] = std::max<std::int64_t>(1, static_cast<std::int64_t>(cells));
  }
  // Cells wider than the whole cross-section claim nothing more, and the columns each one's
  // ring reaches grow with sigma / the CDR's sigma (at 1e308 it asked for all memory).
  if (sigma > widest) {
    throw Error("slice: sigma " + detail::format_number(sigma) +
                " is larger than the cross-section (" + detail::format_number(widest) +
                " wide): one cell of that size already covers it");
  }
  return Frame<2>::make(sigma, Vec<2>{{frame.origin[p[0]], frame.origin[p[1]]}}, size);
}

Cdr<2> slice(const Cdr<3>& cdr, int axis, double h, const Frame<2>& frame, const Quant& quant,
             const SliceOptions& options) {
  check_axis(axis, "slice");
  if (!std::isfinite(h)) {
    throw Error("slice: the cut height must be a finite number, got " + detail::format_number(h));
  }
  if (cdr.surround == 0) throw Error("slice: the 3-D surround value is 0 (it must be -m or +m)");
  const Frame<2> f = Frame<2>::make(frame.sigma, frame.origin, frame.size);
  const Quant q = Quant::make(quant.gamma, quant.m, quant.bits);
  // docs/slices.md: the 2-D domain must hold the 3-D domain's cross-section (up to rounding, which
  // the surround ring's margin absorbs).
  const auto p = slice_plane_axes(axis);
  for (int i = 0; i < 2; ++i) {
    const double lo3 = cdr.frame.origin[p[i]];
    const double hi3 = lo3 + cdr.frame.sigma * static_cast<double>(cdr.frame.size[p[i]]);
    const double lo2 = f.origin[i];
    const double hi2 = lo2 + f.sigma * static_cast<double>(f.size[i]);
    const double slack = 1e-9 * (std::fabs(lo3) + std::fabs(hi3) + cdr.frame.sigma);
    if (lo2 > lo3 + slack || hi2 < hi3 - slack) {
      throw Error("slice: the 2-D frame [" + detail::format_number(lo2) + ", " +
                  detail::format_number(hi2) + "] along plane axis " + std::to_string(i) +
                  " does not hold the 3-D domain's cross-section [" + detail::format_number(lo3) +
                  ", " + detail::format_number(hi3) + "]");
    }
  }
  return Slicer(cdr, axis, h, f, q, options).run();
}

Cdr<2> slice(const Cdr<3>& cdr, int axis, double h, const SliceOptions& options) {
  return slice(cdr, axis, h, slice_frame(cdr.frame, axis), cdr.quant, options);
}

}  // namespace cedar
