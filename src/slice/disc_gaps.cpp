// Issue 16, docs/slices.md Lemma 3: distances from a point to the certified interior and exterior
// of a 2-D CDR (SPEC §3.2: the unions of the open discs B°(ċ(q), rad(K[q])), surround cells
// included), rounded up, from the cells in a window around the point that grows until it holds a
// claim of each sign.

#include "slice/disc_gaps.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cedar/detail/frame_upward.hpp"
#include "cedar/detail/interval_upward.hpp"

namespace cedar::detail {
namespace {

constexpr double kClamp = 4503599627370496.0;  // 2⁵²

Index<2> cell_of(const Frame<2>& f, const Vec<2>& p) {
  Index<2> j;
  for (int i = 0; i < 2; ++i)
    j[i] = static_cast<std::int64_t>(
        std::clamp(std::floor((p[i] - f.origin[i]) / f.sigma), -kClamp, kClamp));
  return j;
}

/// RU(‖p − ċ(q)‖ − rad(u)) for u ≠ 0. PRECONDITION: RoundingScope(upward).
CEDAR_KERNEL double gap_up(const Cdr<2>& k, const Vec<2>& p, const Index<2>& q, std::int32_t u) {
  const IBox<2> c = upward::centre<2>(k.frame, q);
  double s = 0.0;
  for (int i = 0; i < 2; ++i) s += upward::sqr(upward::sub(Interval::raw(p[i], p[i]), c[i])).hi;
  const double rad = upward::mul_down(k.quant.gamma, static_cast<double>(std::abs(u)) - 0.5);
  return upward::sqrt_up(s) - rad;
}

std::int64_t first_radius(const Cdr<2>& k) {
  return static_cast<std::int64_t>(std::ceil(k.quant.rad(k.quant.m).hi / k.frame.sigma)) + 2;
}

[[gnu::noinline]] DiscGaps scan(const Cdr<2>& k, const Vec<2>& p, const Index<2>& j,
                                std::int64_t r) {
  DiscGaps g{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  for (std::int64_t b = j[1] - r; b <= j[1] + r; ++b) {
    for (std::int64_t a = j[0] - r; a <= j[0] + r; ++a) {
      const Index<2> q{{a, b}};
      const std::int32_t u = k.value(q);
      if (u == 0) continue;
      double& best = u < 0 ? g.interior : g.exterior;
      best = std::min(best, gap_up(k, p, q, u));
    }
  }
  return g;
}

}  // namespace

DiscGaps disc_gaps(const Cdr<2>& section, const Vec<2>& p) {
  const Index<2> j = cell_of(section.frame, p);
  // Beyond this radius the window holds the whole domain and its surround band: a sign still
  // missing is missing from the image.
  const std::int64_t limit = std::max(section.frame.size[0], section.frame.size[1]) +
                             first_radius(section) + std::max(std::abs(j[0]), std::abs(j[1])) + 2;
  const RoundingScope scope(RoundingScope::Mode::upward);
  for (std::int64_t r = first_radius(section);; r *= 2) {
    const DiscGaps g = scan(section, p, j, std::min(r, limit));
    if ((g.interior < std::numeric_limits<double>::infinity() &&
         g.exterior < std::numeric_limits<double>::infinity()) ||
        r >= limit)
      return g;
  }
}

DiscGapFinder::DiscGapFinder(const Cdr<2>& section)
    : section_(section), reach_(section.quant.rad(section.quant.m).hi) {
  const std::int64_t r = first_radius(section);
  const RoundingScope scope(RoundingScope::Mode::upward);
  for (std::int64_t dv = -r; dv <= r; ++dv) {
    for (std::int64_t du = -r; du <= r; ++du) {
      const double a = static_cast<double>(du), b = static_cast<double>(dv);
      offsets_.push_back(
          Offset{du, dv, upward::mul_down(section.frame.sigma, upward::sqrt_down(a * a + b * b))});
    }
  }
  std::sort(offsets_.begin(), offsets_.end(), [](const Offset& x, const Offset& y) {
    if (x.lower != y.lower) return x.lower < y.lower;
    return x.dv != y.dv ? x.dv < y.dv : x.du < y.du;
  });
}

[[gnu::noinline]] DiscGaps DiscGapFinder::operator()(const Vec<2>& p) const {
  const Index<2> j = cell_of(section_.frame, p);
  DiscGaps g{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  {
    const RoundingScope scope(RoundingScope::Mode::upward);
    // e ≥ ‖p − ċ(j)‖, so cell j + D is at least lower(D) − e from p and its disc's gap at least
    // lower(D) − e − rad(m).
    const IBox<2> c = upward::centre<2>(section_.frame, j);
    double e2 = 0.0;
    for (int i = 0; i < 2; ++i) e2 += upward::sqr(upward::sub(Interval::raw(p[i], p[i]), c[i])).hi;
    const double e = upward::sqrt_up(e2) + reach_;
    for (const Offset& o : offsets_) {
      const double worst = std::max(g.interior, g.exterior);
      if (worst < std::numeric_limits<double>::infinity() &&
          -(upward::opaque(-o.lower) + e) >= worst)
        return g;
      const Index<2> q{{j[0] + o.du, j[1] + o.dv}};
      const std::int32_t u = section_.value(q);
      if (u == 0) continue;
      double& best = u < 0 ? g.interior : g.exterior;
      best = std::min(best, gap_up(section_, p, q, u));
    }
  }
  if (g.interior < std::numeric_limits<double>::infinity() &&
      g.exterior < std::numeric_limits<double>::infinity())
    return g;
  return disc_gaps(section_, p);  // a sign not in the window: grow it
}

int certified_side(const Cdr<2>& section, const Vec<2>& p) {
  const Index<2> j = cell_of(section.frame, p);
  const RoundingScope scope(RoundingScope::Mode::upward);
  // The own cell first (most pixels are decided there), then the window.
  if (const std::int32_t u = section.value(j); u != 0 && gap_up(section, p, j, u) < 0.0)
    return u < 0 ? -1 : 1;
  const std::int64_t r = first_radius(section);
  for (std::int64_t b = j[1] - r; b <= j[1] + r; ++b) {
    for (std::int64_t a = j[0] - r; a <= j[0] + r; ++a) {
      const Index<2> q{{a, b}};
      const std::int32_t u = section.value(q);
      if (u != 0 && gap_up(section, p, q, u) < 0.0) return u < 0 ? -1 : 1;
    }
  }
  return 0;
}

}  // namespace cedar::detail
