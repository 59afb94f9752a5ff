// SPEC §5.2 tightness for a shape A with an exact IDR h̃ (it contains d⁺, so it bounds the
// distance from both sides): for |u| < m, d(ċ, ∂A) < γ(|u| + ½) — no value could grow by one
// step and stay correct; for u = 0 the centre is within γ/2 of ∂A. Per cell: certified tight,
// certified loose (counted with the steps it could gain), or undecided. A weak IDR cannot bound
// the distance from above: every cell is undecided and the note says so.
//
// Issue 18: h̃ is evaluated on the check path's own terms (src/verify/tree_shape.hpp), never by
// the tape interpreter or the rasteriser that made the image.

#include <string>

#include "../properties/neighbourhood.hpp"
#include "core/instantiate.hpp"
#include "core/parallel.hpp"
#include "tiles.hpp"
#include "tree_shape.hpp"

namespace cedar {

namespace {

template <int n>
PropertyReport check_tight_in_arena(const Cdr<n>& cdr, const Shape<n>& shape,
                                    const CheckOptions& options) {
  const Quant& q = cdr.quant;
  const verify::TreeShape<n> h(shape.root());
  const bool exact = shape.exact();
  PropertyReport report = detail::scan_chunks<n>(
      cdr.grid, options, [&](std::int64_t chunk, detail::ReportBuilder& out) {
        verify::for_tiles_of_chunk<n>(
            cdr.grid, chunk, [&](const Index<n>& t, const auto& values, const auto& mask) {
              for (int k = 0; k < Grid<n>::kTileCells; ++k) {
                const std::int32_t u = values[static_cast<std::size_t>(k)];
                if (!mask[static_cast<std::size_t>(k)] || u == q.m || u == -q.m) continue;
                ++out.report.checked;
                if (!exact) {
                  ++out.report.undecided;
                  continue;
                }
                const Index<n> p = detail::tile_cell<n>(t, k);
                const Interval x = h(verify::centre_of<n>(cdr.frame, p));
                // |d| bounds on the side u claims (for u = 0: either side).
                const std::int32_t a = u < 0 ? -u : u;
                const Interval next =
                    u == 0 ? Interval(q.gamma) * Interval(0.5) : q.rad(a + 1);  // γ(|u| + ½)
                const double far = u > 0   ? x.hi
                                   : u < 0 ? -x.lo
                                           : std::max(x.hi, -x.lo);  // |d| ≤ far
                const double near = u > 0 ? x.lo
                                    : u < 0
                                        ? -x.hi
                                        : std::max(x.lo, -x.hi);  // |d| ≥ near, sign known if > 0
                if (far < next.lo) {
                  ++out.report.lost_steps[0];
                } else if (near >= next.hi) {
                  // Loose: the value could be this many steps larger.
                  const auto best = static_cast<std::int64_t>(
                      std::min<double>(q.m, std::floor(near / q.gamma + 0.5)));
                  const std::int64_t lost = std::max<std::int64_t>(1, best - a);
                  ++out.report.violated;
                  ++out.report.lost_steps[lost];
                  out.add_worst(static_cast<double>(lost),
                                detail::cell_report<n>(cdr.frame, p, u, static_cast<double>(lost),
                                                       "could claim " + std::to_string(lost) +
                                                           " more step(s) for this shape"));
                } else {
                  ++out.report.undecided;
                }
              }
            });
      });
  if (!exact) {
    report.note = "the shape's interval distance is not exact (it is a bound from " +
                  std::string(shape.root().upper   ? "above"
                              : shape.root().lower ? "below"
                                                   : "neither side") +
                  "), so it cannot show that a value could not be larger";
  }
  return report;
}

}  // namespace

template <int n>
PropertyReport check_tight(const Cdr<n>& cdr, const Shape<n>& shape, const CheckOptions& options) {
  return detail::in_arena(options.exec,
                          [&] { return check_tight_in_arena<n>(cdr, shape, options); });
}

#define CEDAR_INSTANTIATE(n) \
  template PropertyReport check_tight<n>(const Cdr<n>&, const Shape<n>&, const CheckOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)
#undef CEDAR_INSTANTIATE

}  // namespace cedar
