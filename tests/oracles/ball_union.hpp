#pragma once
// Issue 18, item 5: the extreme shapes a CDR represents (SPEC §3.2). Every claim u ≠ 0 of a CDR
// says that the open ball β(q) = B°(ċ(q), γ(|u| − ½)) lies inside (u < 0) or outside (u > 0)
// every shape the CDR is correct for; so the smallest such shape is (the closure of) the union
// of the interior balls, and the largest the complement of the union of the exterior balls. A
// conversion that is "correct for every shape the CDR represents" must therefore put each
// interior (exterior) claim it makes inside the union of the interior (exterior) open balls.
//
// BallUnion decides exactly whether a point lies in that union: every coordinate (origin, cell
// centres, radii and the query points) must be an integer multiple of one power of two `unit`,
// so the test |x − ċ(q)|² < rad² is done in 64-bit integers with no rounding (a coordinate that
// is not such a multiple, or too large, is refused — the oracle never answers approximately).
// The candidate balls of a point are the cells within rad(m) of it, nearest first, so a covered
// point usually needs a few comparisons. Shares nothing with cedar: the image is given as a
// function from cell index to value.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace cedar::oracle {

__extension__ typedef __int128 BallUnionWide;  // squared distances of 2⁴⁰-unit coordinates

template <int n>
class BallUnion {
 public:
  using Cell = std::array<std::int64_t, n>;
  using Point = std::array<double, n>;

  /// value(q) for any q (cells outside the domain: the surround). `unit`: a power of two that
  /// divides the origin, σ/2, γ/2 and every point queried.
  BallUnion(std::function<std::int32_t(const Cell&)> value, const Point& origin, double sigma,
            double gamma, std::int32_t m, double unit)
      : value_(std::move(value)), unit_(unit), m_(m) {
    for (int i = 0; i < n; ++i) origin_[i] = scaled(origin[i], "origin");
    sigma_ = scaled(sigma, "sigma");
    half_sigma_ = scaled(sigma / 2, "sigma/2");
    half_gamma_ = scaled(gamma / 2, "gamma/2");
    // Offsets d with σ·(‖d‖ − √n) < rad(m): a cell farther than that holds no ball reaching
    // any point of the cell the query lies in. Sorted by length: nearest balls first.
    const double reach = gamma * (m - 0.5) / sigma + std::sqrt(static_cast<double>(n)) + 1;
    const auto r = static_cast<std::int64_t>(std::ceil(reach));
    Cell d{};
    for (int i = 0; i < n; ++i) d[i] = -r;
    while (true) {
      double len = 0;
      for (int i = 0; i < n; ++i) len += static_cast<double>(d[i] * d[i]);
      if (std::sqrt(len) <= reach) offsets_.push_back({d, len});
      int i = 0;
      for (; i < n; ++i) {
        if (++d[i] <= r) break;
        d[i] = -r;
      }
      if (i == n) break;
    }
    std::sort(offsets_.begin(), offsets_.end(),
              [](const Offset& a, const Offset& b) { return a.length2 < b.length2; });
  }

  /// Whether x lies in the open ball of some cell whose value has the given sign (−1 or +1).
  bool covered(const Point& x, int sign) const {
    std::array<std::int64_t, n> X;
    Cell home;
    for (int i = 0; i < n; ++i) {
      X[i] = scaled(x[i], "point");
      // The cell whose closed box holds x: ⌊(X − O)/σ⌋.
      const std::int64_t rel = X[i] - origin_[i];
      home[i] = rel >= 0 ? rel / sigma_ : -((-rel + sigma_ - 1) / sigma_);
    }
    for (const Offset& o : offsets_) {
      Cell q;
      for (int i = 0; i < n; ++i) q[i] = home[i] + o.d[i];
      const std::int32_t u = value_(q);
      if (u == 0 || (u < 0) != (sign < 0)) continue;
      const std::int64_t mag = u < 0 ? -static_cast<std::int64_t>(u) : u;
      // rad = γ(|u| − ½) = (γ/2)(2|u| − 1); centre O + σq + σ/2.
      const std::int64_t rad = half_gamma_ * (2 * std::min<std::int64_t>(mag, m_) - 1);
      BallUnionWide d2 = 0;
      for (int i = 0; i < n; ++i) {
        const std::int64_t c = origin_[i] + sigma_ * q[i] + half_sigma_;
        const BallUnionWide e = X[i] - c;
        d2 += e * e;
      }
      if (d2 < static_cast<BallUnionWide>(rad) * rad) return true;
    }
    return false;
  }

  /// Whether the open ball of cell q holds the closed box [lo, hi] (exact: its farthest corner is
  /// nearer than the radius; a ball is convex). Sufficient for the box to lie in the union.
  bool ball_holds_box(const Cell& q, const Point& lo, const Point& hi) const {
    const std::int32_t u = value_(q);
    if (u == 0) return false;
    const std::int64_t mag = u < 0 ? -static_cast<std::int64_t>(u) : u;
    const std::int64_t rad = half_gamma_ * (2 * std::min<std::int64_t>(mag, m_) - 1);
    BallUnionWide d2 = 0;
    for (int i = 0; i < n; ++i) {
      const std::int64_t c = origin_[i] + sigma_ * q[i] + half_sigma_;
      const std::int64_t a = scaled(lo[i], "box") - c, b = scaled(hi[i], "box") - c;
      const BallUnionWide e = std::max(a < 0 ? -a : a, b < 0 ? -b : b);
      d2 += e * e;
    }
    return d2 < static_cast<BallUnionWide>(rad) * rad;
  }

  double unit() const { return unit_; }

 private:
  struct Offset {
    Cell d;
    double length2;
  };
  std::int64_t scaled(double v, const char* what) const {
    const double s = v / unit_;  // exact: unit is a power of two
    if (!(std::fabs(s) < 0x1p40) || s != std::floor(s)) {
      throw std::invalid_argument(std::string("BallUnion: ") + what + " " + std::to_string(v) +
                                  " is not a multiple of the unit " + std::to_string(unit_));
    }
    return static_cast<std::int64_t>(s);
  }

  std::function<std::int32_t(const Cell&)> value_;
  double unit_;
  std::int32_t m_;
  std::array<std::int64_t, n> origin_{};
  std::int64_t sigma_ = 0, half_sigma_ = 0, half_gamma_ = 0;
  std::vector<Offset> offsets_;
};

}  // namespace cedar::oracle
