// SPEC §4 and §3.1, seed §7.1: IDR → CDR. x = h̃(enclosure of ċ(p));
// u = +min(m, ⌊x.lo/γ + ½⌋) if x.lo > 0, −min(m, ⌊−x.hi/γ + ½⌋) if x.hi < 0, else 0,
// with every rounding downward so that rad(u) = γ(|u| − ½) never exceeds the certified bound.

#include "core/instantiate.hpp"
#include "core/quantize.hpp"
#include "core/rasterize.hpp"
#include "core/sabotage.hpp"

namespace cedar {
namespace {

using detail::magnitude;  // src/convert/quantize.hpp

// SPEC §4's quantisation of an enclosure x of the signed distance (inside RoundingScope(upward)).
struct Quantizer {
  std::int32_t m;
  double gamma;
  explicit Quantizer(const Quant& q) noexcept : m(q.m), gamma(q.gamma) {}
  std::int32_t operator()(const Interval& x) const noexcept {
    if (x.lo > 0.0) return magnitude(x.lo, gamma, m);
    if (x.hi < 0.0) return -magnitude(-x.hi, gamma, m);
    return 0;
  }
  std::int32_t of_bound(double bound) const noexcept {
    return bound > 0.0 ? magnitude(bound, gamma, m) : 0;
  }
};

template <int n>
struct CdrRule : detail::CentreBoxes<n> {
  Quantizer q;
  bool uniform(const Interval& x, std::int32_t& v) const noexcept {
    v = q(x);
    return v == q.m || v == -q.m;
  }
  // A sub-box quantises to ±m only if the bound at the matching end of x already does.
  bool may_decide(const Interval& x) const noexcept {
    return q.of_bound(x.hi) == q.m || q.of_bound(-x.lo) == q.m;
  }
  std::int32_t cell(const Interval& x) const noexcept { return q(x); }
};

}  // namespace

std::int32_t quantize(const Interval& x, const Quant& quant) noexcept {
  if (x.is_empty()) return 0;
  const RoundingScope scope(RoundingScope::Mode::upward);
  const Interval y = Interval::raw(upward::fence(x.lo), upward::fence(x.hi));
  return Quantizer(quant)(y);
}

template <int n>
Converted<Cdr<n>> to_cdr_with_stats(const Shape<n>& shape, const Frame<n>& frame,
                                    const Quant& quant, const ConvertOptions& options) {
  const double claim = quant.rad(quant.m).hi;
  const std::int32_t surround =
      detail::certified_surround<n>(shape, frame, claim, false, quant.m, -quant.m, "to_cdr");
  Cdr<n> image;
  image.quant = quant;
  return detail::sabotage_cdr<n>(  // test-only mutations (core/sabotage.hpp); none in libcedar
      detail::rasterize_image<n>(shape, frame, CdrRule<n>{{}, Quantizer(quant)},
                                 Grid<n>::width_for(quant.m), surround, options, std::move(image)),
      shape.root());
}

#define CEDAR_INSTANTIATE(n)                                                                      \
  template Converted<Cdr<n>> to_cdr_with_stats<n>(const Shape<n>&, const Frame<n>&, const Quant&, \
                                                  const ConvertOptions&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)
#undef CEDAR_INSTANTIATE

}  // namespace cedar
