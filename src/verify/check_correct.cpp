// SPEC §5.1 correctness for a shape A given by its IDR h̃: every non-zero cell's claim holds —
// h̃ on the centre's enclosure gives lo ≥ rad(u) (u > 0) or hi ≤ −rad(u) (u < 0). A tile whose
// claims are all certified by one evaluation on the hull of its centres is not looked at cell by
// cell. Violated when the opposite bound certifies failure: a sign error always, a distance
// shortfall when the shape's interval bounds the distance from that side (Shape flags).
//
// Issue 18: h̃ is evaluated on the check path's own terms (src/verify/tree_shape.hpp: the node
// tree walked with the safe Interval operations, its own centre enclosures, the surround from
// its own bounding box), never by the tape interpreter or the rasteriser that made the image.

#include <string>

#include "../properties/neighbourhood.hpp"
#include "core/instantiate.hpp"
#include "core/parallel.hpp"
#include "tiles.hpp"
#include "tree_shape.hpp"

namespace cedar {

namespace {

template <int n>
PropertyReport check_correct_in_arena(const Cdr<n>& cdr, const Shape<n>& shape,
                                      const CheckOptions& options) {
  const Quant& q = cdr.quant;
  const bool upper = shape.root().upper, lower = shape.root().lower;
  const verify::TreeShape<n> h(shape.root());
  PropertyReport report = detail::scan_chunks<n>(
      cdr.grid, options, [&](std::int64_t chunk, detail::ReportBuilder& out) {
        verify::for_tiles_of_chunk<n>(
            cdr.grid, chunk, [&](const Index<n>& t, const auto& values, const auto& mask) {
              // The largest claims of each sign in the tile.
              std::int32_t most = 0, least = 0;
              std::int64_t claims = 0;
              for (int k = 0; k < Grid<n>::kTileCells; ++k) {
                if (!mask[static_cast<std::size_t>(k)]) continue;
                const std::int32_t u = values[static_cast<std::size_t>(k)];
                most = std::max(most, u);
                least = std::min(least, u);
                claims += u != 0;
              }
              if (claims == 0) return;
              Index<n> lo, hi;
              verify::tile_cells<n>(t, cdr.frame.size, lo, hi);
              const Interval whole = h(verify::centres_between<n>(cdr.frame, lo, hi));
              if ((most == 0 || whole.lo >= q.rad(most).hi) &&
                  (least == 0 || whole.hi <= -q.rad(least).hi)) {
                out.report.checked += claims;  // all certified at once
                return;
              }
              for (int k = 0; k < Grid<n>::kTileCells; ++k) {
                const std::int32_t u = values[static_cast<std::size_t>(k)];
                if (!mask[static_cast<std::size_t>(k)] || u == 0) continue;
                ++out.report.checked;
                const Index<n> p = detail::tile_cell<n>(t, k);
                const Interval x = h(verify::centre_of<n>(cdr.frame, p));
                const Interval rad = q.rad(u);
                const bool holds = u > 0 ? x.lo >= rad.hi : x.hi <= -rad.hi;
                if (holds) continue;
                // Certain failure: the wrong side, or (with a bound from that side) too close.
                const bool wrong_side = u > 0 ? x.hi < 0.0 : x.lo > 0.0;
                const bool too_close = u > 0 ? upper && x.hi < rad.lo : lower && x.lo > -rad.lo;
                if (wrong_side || too_close) {
                  ++out.report.violated;
                  const double bound = u > 0 ? x.hi : -x.lo;  // the largest the distance can be
                  const double slack = (bound - rad.lo) / q.gamma;
                  out.add_worst(
                      -slack, detail::cell_report<n>(
                                  cdr.frame, p, u, slack,
                                  wrong_side ? "its centre is on the other side of the boundary"
                                             : "its centre is closer to the boundary than rad(u)"));
                } else {
                  ++out.report.undecided;
                }
              }
            });
      });
  // The surround: one claim for all the cells outside the domain.
  ++report.checked;
  if (!verify::surround_certified<n>(shape.root(), cdr.frame, cdr.surround, q.rad(q.m))) {
    ++report.undecided;
    report.note = "the surround's claim (every cell outside the domain is " +
                  std::to_string(cdr.surround) + ") is not certified by the shape's bounding box";
  }
  return report;
}

}  // namespace

template <int n>
PropertyReport check_correct(const Cdr<n>& cdr, const Shape<n>& shape,
                             const CheckOptions& options) {
  return detail::in_arena(options.exec,
                          [&] { return check_correct_in_arena<n>(cdr, shape, options); });
}

#define CEDAR_INSTANTIATE(n) \
  template PropertyReport check_correct<n>(const Cdr<n>&, const Shape<n>&, const CheckOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)
#undef CEDAR_INSTANTIATE

}  // namespace cedar
