// SPEC §3.2 [seed §6.2]: the union-of-balls reading of a CDR at arbitrary points — for a point x,
// the largest certified rad(K[q]) − ‖x − ċ(q)‖ over the cells q (surround included) whose open
// ball holds x. Only cells within rad(m) of x can, so each point scans the cells of a window of
// ⌈rad(m)/σ⌉ + 1 cells around its own cell (ImageBase::value: surround cells included).

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "cedar/claims.hpp"
#include "core/errors.hpp"
#include "core/index.hpp"
#include "core/instantiate.hpp"
#include "core/parallel.hpp"

namespace cedar {

namespace {

/// Points farther than this many cells from the origin are refused: their cell index and the
/// window around it must stay far from int64 and double-precision limits.
constexpr double kMaxCellOffset = 1099511627776.0;  // 2^40

/// The box lo ≤ q < hi of the cells whose balls may hold `point` (surround cells included):
/// checks the point, throws naming it.
template <int n>
void window_of(const Cdr<n>& cdr, const Vec<n>& point, std::int64_t reach, const std::string& name,
               Index<n>& lo, Index<n>& hi) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(point[i])) {
      detail::fail("claims_at", name + "[" + std::to_string(i) + "]", "must be finite");
    }
    const double t = std::floor((point[i] - cdr.frame.origin[i]) / cdr.frame.sigma);
    if (!(std::fabs(t) <= kMaxCellOffset)) {
      detail::fail("claims_at", name + "[" + std::to_string(i) + "]",
                   "lies more than 2^40 cells from the image's origin");
    }
    lo[i] = static_cast<std::int64_t>(t) - reach;
    hi[i] = static_cast<std::int64_t>(t) + reach + 1;
  }
}

/// The bound at `point` from the cells lo ≤ q < hi. Each cell is first judged in round-to-nearest
/// with a margin far above its rounding error (relative 1e-16 of the coordinates): a centre
/// clearly farther than rad(m) from x is skipped before its value is read, one clearly farther
/// than rad(u) after. Of the rest, the ball with the largest approximate bound on each side is
/// then certified with interval arithmetic (rad(u) rounded down, the distance up); a ball whose
/// approximate bound is not the largest can beat it only by rounding, which makes no claim
/// weaker than the largest ball's by more than a few ulps.
template <int n>
double claim_in_cells(const Cdr<n>& cdr, const Vec<n>& point, const Index<n>& lo,
                      const Index<n>& hi) {
  const double sigma = cdr.frame.sigma;
  const double reach = cdr.quant.rad(cdr.quant.m).hi;
  struct Side {
    double approximate = -std::numeric_limits<double>::infinity();
    Index<n> cell{};
    std::int32_t value = 0;
  } side[2];  // [0] inside (u < 0), [1] outside (u > 0)
  detail::for_each_index<n>(lo, hi, [&](const Index<n>& q) {
    double d2 = 0.0, scale = 0.0;
    for (int i = 0; i < n; ++i) {
      const double c = cdr.frame.origin[i] + sigma * (static_cast<double>(q[i]) + 0.5);
      d2 += (point[i] - c) * (point[i] - c);
      scale += std::fabs(point[i]) + std::fabs(c);
    }
    const double margin = 1e-6 * (reach + sigma) + 1e-12 * scale;
    if (d2 > (reach + margin) * (reach + margin)) return;
    const std::int32_t u = cdr.value(q);
    if (u == 0) return;
    const double rad = cdr.quant.gamma * (std::fabs(static_cast<double>(u)) - 0.5);
    if (d2 > (rad + margin) * (rad + margin)) return;
    Side& s = side[u > 0 ? 1 : 0];
    const double approximate = rad - std::sqrt(d2);
    if (approximate > s.approximate) s = {approximate, q, u};
  });
  const IBox<n> x = to_ibox<n>(point);
  double bound[2] = {0.0, 0.0};
  for (int k = 0; k < 2; ++k) {
    if (side[k].value == 0) continue;
    const IBox<n> c = cdr.frame.centre(side[k].cell);
    const Interval b = cdr.quant.rad(side[k].value) - distance(c.c, x.c);
    if (b.lo > 0.0) bound[k] = b.lo;
  }
  if (bound[0] > 0.0 && bound[1] > 0.0) return std::numeric_limits<double>::quiet_NaN();
  return bound[1] > 0.0 ? bound[1] : bound[0] > 0.0 ? -bound[0] : 0.0;  // +0: no claim
}

template <int n>
std::int64_t reach_of(const Cdr<n>& cdr) {
  return static_cast<std::int64_t>(std::ceil(cdr.quant.rad(cdr.quant.m).hi / cdr.frame.sigma)) + 1;
}

}  // namespace

template <int n>
double claim_at(const Cdr<n>& cdr, const Vec<n>& point) {
  const std::int64_t reach = reach_of<n>(cdr);
  Index<n> lo, hi;
  window_of<n>(cdr, point, reach, "point", lo, hi);
  return claim_in_cells<n>(cdr, point, lo, hi);
}

template <int n>
std::vector<double> claims_at(const Cdr<n>& cdr, std::span<const Vec<n>> points,
                              const ClaimsOptions& options) {
  const std::int64_t reach = reach_of<n>(cdr);
  const auto count = static_cast<std::int64_t>(points.size());
  // Every point is checked before any work, so that the parallel loop cannot fail.
  std::vector<Index<n>> lows(points.size()), highs(points.size());
  for (std::int64_t k = 0; k < count; ++k) {
    const auto s = static_cast<std::size_t>(k);
    window_of<n>(cdr, points[s], reach, "points[" + std::to_string(k) + "]", lows[s], highs[s]);
  }
  std::vector<double> out(points.size(), 0.0);
  constexpr std::int64_t kPointsPerPiece = 256;
  const std::int64_t pieces = (count + kPointsPerPiece - 1) / kPointsPerPiece;
  detail::parallel_chunks_in_arena(pieces, options.exec, [&](std::int64_t piece) {
    const std::int64_t end = std::min(count, (piece + 1) * kPointsPerPiece);
    for (std::int64_t k = piece * kPointsPerPiece; k < end; ++k) {
      const auto s = static_cast<std::size_t>(k);
      out[s] = claim_in_cells<n>(cdr, points[s], lows[s], highs[s]);
    }
  });
  return out;
}

#define CEDAR_INSTANTIATE_CLAIMS(n)                                                 \
  template double claim_at<n>(const Cdr<n>&, const Vec<n>&);                        \
  template std::vector<double> claims_at<n>(const Cdr<n>&, std::span<const Vec<n>>, \
                                            const ClaimsOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE_CLAIMS)
#undef CEDAR_INSTANTIATE_CLAIMS

}  // namespace cedar
