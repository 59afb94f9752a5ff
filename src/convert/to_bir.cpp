// SPEC §4, seed Alg 8: IDR → BIR. B[p] = 1 iff h̃(ċ(p)).hi ≤ 0 — the centre is certainly inside
// or on the boundary. Not conservative: a cell is classified by its centre only.

#include "core/rasterize.hpp"

namespace cedar {
namespace {

template <int n>
struct BirRule : detail::CentreBoxes<n> {
  bool uniform(const Interval& x, std::int32_t& v) const noexcept {
    if (x.hi <= 0.0) return v = 1, true;
    if (x.lo > 0.0) return v = 0, true;
    return false;
  }
  // A sub-box can be wholly inside only if x.lo ≤ 0, wholly outside only if x.hi > 0.
  bool may_decide(const Interval& x) const noexcept { return x.lo <= 0.0 || x.hi > 0.0; }
  std::int32_t cell(const Interval& x) const noexcept { return x.hi <= 0.0 ? 1 : 0; }
};

}  // namespace

template <int n>
Converted<Bir<n>> to_bir_with_stats(const Shape<n>& shape, const Frame<n>& frame,
                                    const ConvertOptions& options) {
  const std::int32_t surround =
      detail::certified_surround<n>(shape, frame, 0.0, false, 0, 1, "to_bir");
  Converted<Bir<n>> result;
  Bir<n>& out = result.image;
  out.frame = frame;
  out.surround = surround;
  out.grid =
      detail::rasterize<n>(shape.tape(), frame, BirRule<n>{}, 1, surround, options, result.stats);
  return result;
}

template <int n>
Bir<n> to_bir(const Shape<n>& shape, const Frame<n>& frame, const ConvertOptions& options) {
  return to_bir_with_stats<n>(shape, frame, options).image;
}

template Bir<1> to_bir<1>(const Shape<1>&, const Frame<1>&, const ConvertOptions&);
template Converted<Bir<1>> to_bir_with_stats<1>(const Shape<1>&, const Frame<1>&,
                                                const ConvertOptions&);
template Bir<2> to_bir<2>(const Shape<2>&, const Frame<2>&, const ConvertOptions&);
template Converted<Bir<2>> to_bir_with_stats<2>(const Shape<2>&, const Frame<2>&,
                                                const ConvertOptions&);
template Bir<3> to_bir<3>(const Shape<3>&, const Frame<3>&, const ConvertOptions&);
template Converted<Bir<3>> to_bir_with_stats<3>(const Shape<3>&, const Frame<3>&,
                                                const ConvertOptions&);
template Bir<4> to_bir<4>(const Shape<4>&, const Frame<4>&, const ConvertOptions&);
template Converted<Bir<4>> to_bir_with_stats<4>(const Shape<4>&, const Frame<4>&,
                                                const ConvertOptions&);

}  // namespace cedar
