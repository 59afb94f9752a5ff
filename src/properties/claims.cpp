// SPEC §3.2 [seed §6.2]: the union-of-balls reading of a CDR at arbitrary points — for a point x,
// the largest certified rad(K[q]) − ‖x − ċ(q)‖ over the cells q (surround included) whose open
// ball holds x. Only cells within rad(m) of x can, so each point scans the cells of a window of
// ⌈rad(m)/σ⌉ + 1 cells around its own cell (core/window.hpp reads it, surround included).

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
#include "core/window.hpp"

namespace cedar {

namespace {

/// Points farther than this many cells from the origin are refused: their cell index and the
/// window around it must stay far from int64 and double-precision limits.
constexpr double kMaxCellOffset = 1099511627776.0;  // 2^40

/// The window of cells whose balls may hold `point`: checks the point, throws naming it.
template <int n>
void window_of(const Cdr<n>& cdr, const Vec<n>& point, std::int64_t reach, const std::string& name,
               Index<n>& lo, Index<n>& extent) {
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
    extent[i] = 2 * reach + 1;
  }
}

template <int n>
double claim_in_window(const Cdr<n>& cdr, const Vec<n>& point, const detail::Window<n>& w) {
  const IBox<n> x = to_ibox<n>(point);
  const double sigma = cdr.frame.sigma;
  double outside = 0.0, inside = 0.0;  // the best bounds found on each side (0: none)
  Index<n> hi;
  for (int i = 0; i < n; ++i) hi[i] = w.lo[i] + w.extent[i];
  detail::for_each_index<n>(w.lo, hi, [&](const Index<n>& q) {
    const std::int32_t u = w.at(q);
    if (u == 0) return;
    const Interval rad = cdr.quant.rad(u);
    // A cheap rejection in round-to-nearest, with a margin far above its rounding error (relative
    // 1e-16 of the coordinates): cells whose centre is clearly farther than rad from x cannot
    // hold it, and most cells of the window are such.
    double d2 = 0.0, scale = 0.0;
    for (int i = 0; i < n; ++i) {
      const double c = cdr.frame.origin[i] + sigma * (static_cast<double>(q[i]) + 0.5);
      d2 += (point[i] - c) * (point[i] - c);
      scale += std::fabs(point[i]) + std::fabs(c);
    }
    const double margin = 1e-6 * (rad.hi + sigma) + 1e-12 * scale;
    if (d2 > (rad.hi + margin) * (rad.hi + margin)) return;
    const IBox<n> c = cdr.frame.centre(q);
    const Interval bound = rad - distance(c.c, x.c);
    if (!(bound.lo > 0.0)) return;
    double& best = u > 0 ? outside : inside;
    if (bound.lo > best) best = bound.lo;
  });
  if (outside > 0.0 && inside > 0.0) return std::numeric_limits<double>::quiet_NaN();
  return outside > 0.0 ? outside : inside > 0.0 ? -inside : 0.0;  // +0 where nothing is claimed
}

template <int n>
std::int64_t reach_of(const Cdr<n>& cdr) {
  return static_cast<std::int64_t>(std::ceil(cdr.quant.rad(cdr.quant.m).hi / cdr.frame.sigma)) + 1;
}

}  // namespace

template <int n>
double claim_at(const Cdr<n>& cdr, const Vec<n>& point) {
  const std::int64_t reach = reach_of<n>(cdr);
  Index<n> lo, extent;
  window_of<n>(cdr, point, reach, "point", lo, extent);
  detail::Window<n> w;
  detail::fill_window<n>(cdr, lo, extent, w);
  return claim_in_window<n>(cdr, point, w);
}

template <int n>
std::vector<double> claims_at(const Cdr<n>& cdr, std::span<const Vec<n>> points,
                              const ClaimsOptions& options) {
  const std::int64_t reach = reach_of<n>(cdr);
  const auto count = static_cast<std::int64_t>(points.size());
  // Every point is checked before any work, so that the parallel loop cannot fail.
  std::vector<Index<n>> lows(points.size());
  Index<n> extent;
  for (std::int64_t k = 0; k < count; ++k) {
    const auto s = static_cast<std::size_t>(k);
    window_of<n>(cdr, points[s], reach, "points[" + std::to_string(k) + "]", lows[s], extent);
  }
  std::vector<double> out(points.size(), 0.0);
  constexpr std::int64_t kPointsPerPiece = 256;
  const std::int64_t pieces = (count + kPointsPerPiece - 1) / kPointsPerPiece;
  detail::parallel_chunks_in_arena(pieces, options.exec, [&](std::int64_t piece) {
    detail::Window<n> w;
    const std::int64_t end = std::min(count, (piece + 1) * kPointsPerPiece);
    for (std::int64_t k = piece * kPointsPerPiece; k < end; ++k) {
      const auto s = static_cast<std::size_t>(k);
      detail::fill_window<n>(cdr, lows[s], extent, w);
      out[s] = claim_in_window<n>(cdr, points[s], w);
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
