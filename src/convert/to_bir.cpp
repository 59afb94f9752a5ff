// SPEC §4, seed Alg 8: IDR → BIR. B[p] = 1 iff h̃(ċ(p)).hi ≤ 0 — the centre is certainly inside
// or on the boundary. Not conservative: a cell is classified by its centre only.

#include "core/instantiate.hpp"
#include "core/rasterize.hpp"
#include "core/sabotage.hpp"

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
  std::int32_t cell(const Interval& x) const noexcept {
    return detail::sabotage_zero_outside(x).hi <= 0.0 ? 1 : 0;  // core/sabotage.hpp: tests only
  }
};

}  // namespace

template <int n>
Converted<Bir<n>> to_bir_with_stats(const Shape<n>& shape, const Frame<n>& frame,
                                    const ConvertOptions& options) {
  const std::int32_t surround =
      detail::certified_surround<n>(shape, frame, 0.0, false, 0, 1, "to_bir");
  return detail::rasterize_image<n>(shape, frame, BirRule<n>{}, 1, surround, options, Bir<n>{});
}

#define CEDAR_INSTANTIATE(n)                                                        \
  template Converted<Bir<n>> to_bir_with_stats<n>(const Shape<n>&, const Frame<n>&, \
                                                  const ConvertOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)
#undef CEDAR_INSTANTIATE

}  // namespace cedar
