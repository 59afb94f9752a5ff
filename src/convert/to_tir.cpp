// SPEC §4, seed Alg 9: IDR → TIR, evaluating h̃ on the whole closed cell: −1 if hi < 0, +1 if
// lo > 0, else 0 (the strict form is what the weak contract certifies). Conservative:
// int(T) ⊆ int(A) and ext(T) ⊆ ext(A).

#include "core/rasterize.hpp"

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
  std::int32_t cell(const Interval& x) const noexcept {
    return x.hi < 0.0 ? -1 : x.lo > 0.0 ? 1 : 0;
  }
};

}  // namespace

template <int n>
Converted<Tir<n>> to_tir_with_stats(const Shape<n>& shape, const Frame<n>& frame,
                                    const ConvertOptions& options) {
  const std::int32_t surround =
      detail::certified_surround<n>(shape, frame, 0.0, true, 1, -1, "to_tir");
  Converted<Tir<n>> result;
  Tir<n>& out = result.image;
  out.frame = frame;
  out.surround = surround;
  out.grid =
      detail::rasterize<n>(shape.tape(), frame, TirRule<n>{}, 1, surround, options, result.stats);
  return result;
}

template <int n>
Tir<n> to_tir(const Shape<n>& shape, const Frame<n>& frame, const ConvertOptions& options) {
  return to_tir_with_stats<n>(shape, frame, options).image;
}

template Tir<1> to_tir<1>(const Shape<1>&, const Frame<1>&, const ConvertOptions&);
template Converted<Tir<1>> to_tir_with_stats<1>(const Shape<1>&, const Frame<1>&,
                                                const ConvertOptions&);
template Tir<2> to_tir<2>(const Shape<2>&, const Frame<2>&, const ConvertOptions&);
template Converted<Tir<2>> to_tir_with_stats<2>(const Shape<2>&, const Frame<2>&,
                                                const ConvertOptions&);
template Tir<3> to_tir<3>(const Shape<3>&, const Frame<3>&, const ConvertOptions&);
template Converted<Tir<3>> to_tir_with_stats<3>(const Shape<3>&, const Frame<3>&,
                                                const ConvertOptions&);
template Tir<4> to_tir<4>(const Shape<4>&, const Frame<4>&, const ConvertOptions&);
template Converted<Tir<4>> to_tir_with_stats<4>(const Shape<4>&, const Frame<4>&,
                                                const ConvertOptions&);

}  // namespace cedar
