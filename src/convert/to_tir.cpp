// SPEC §4, seed Alg 9: IDR → TIR, evaluating h̃ on the whole closed cell: −1 if hi < 0, +1 if
// lo > 0, else 0 (the strict form is what the weak contract certifies). Conservative:
// int(T) ⊆ int(A) and ext(T) ⊆ ext(A).

#include "core/instantiate.hpp"
#include "core/rasterize.hpp"
#include "core/sabotage.hpp"

namespace cedar {
namespace {

template <int n>
struct TirRule : detail::CellBoxes<n> {
  bool uniform(const Interval& x, std::int32_t& v) const noexcept {
    if (x.hi < 0.0) return v = -1, true;
    if (x.lo > 0.0) return v = 1, true;
    return false;
  }
  bool may_decide(const Interval& x) const noexcept { return x.lo < 0.0 || x.hi > 0.0; }
  std::int32_t cell(const Interval& h) const noexcept {
    const Interval x = detail::sabotage_zero_outside(h);  // test builds only (core/sabotage.hpp)
    return x.hi < 0.0 ? -1 : x.lo > 0.0 ? 1 : 0;
  }
};

}  // namespace

template <int n>
Converted<Tir<n>> to_tir_with_stats(const Shape<n>& shape, const Frame<n>& frame,
                                    const ConvertOptions& options) {
  const std::int32_t surround =
      detail::certified_surround<n>(shape, frame, 0.0, true, 1, -1, "to_tir");
  return detail::rasterize_image<n>(shape, frame, TirRule<n>{}, 1, surround, options, Tir<n>{});
}

#define CEDAR_INSTANTIATE(n)                                                        \
  template Converted<Tir<n>> to_tir_with_stats<n>(const Shape<n>&, const Frame<n>&, \
                                                  const ConvertOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)
#undef CEDAR_INSTANTIATE

}  // namespace cedar
