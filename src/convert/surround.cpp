// SPEC §3 [seed eq 3.4], §4: the certified surround value of an image made from a shape.

#include <cmath>
#include <optional>
#include <string>

#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "core/rasterize.hpp"

namespace cedar {
namespace detail {
namespace {

template <int n>
std::string box_text(const Box<n>& b) {
  std::string s;
  for (int i = 0; i < n; ++i) {
    s += std::string(i ? " x " : "") + "[" + format_number(b.lo[i]) + ", " +
         format_number(b.hi[i]) + "]";
  }
  return s;
}

// Every cell outside the domain has its centre at least σ/2 beyond the border and its closed box
// touching it. The surround's claim holds when the set (enclosed by `b`) keeps `margin − σ/2`
// from the border (centre claims, margin > 0), or lies strictly inside (cell claims, margin 0).
template <int n>
bool keeps_away(const Box<n>& b, const Frame<n>& frame, double margin, bool strict) {
  const Interval need = Interval(margin) - Interval(frame.sigma) * Interval(0.5);
  for (int i = 0; i < n; ++i) {
    const Interval far = Interval(frame.origin[i]) +
                         Interval(frame.sigma) * Interval(static_cast<double>(frame.size[i]));
    const Interval below = Interval(b.lo[i]) - Interval(frame.origin[i]);
    const Interval above = far - Interval(b.hi[i]);
    if (strict) {
      if (!(below.lo > 0.0) || !(above.lo > 0.0)) return false;
    } else if (!(below.lo >= need.hi) || !(above.lo >= need.hi)) {
      return false;
    }
  }
  return true;
}

}  // namespace

template <int n>
std::optional<bool> certifiable_surround(const Shape<n>& shape, const Frame<n>& frame,
                                         double margin, bool strict) {
  using Kind = typename Bounds<n>::Kind;
  const Bounds<n> set = shape.bounds();
  if (set.kind == Kind::empty ||
      (set.kind == Kind::bounded && keeps_away<n>(set.box, frame, margin, strict))) {
    return true;
  }
  const Bounds<n> rest = complement<n>(shape).bounds();
  if (rest.kind == Kind::empty ||
      (rest.kind == Kind::bounded && keeps_away<n>(rest.box, frame, margin, strict))) {
    return false;
  }
  return std::nullopt;
}

template <int n>
std::int32_t certified_surround(const Shape<n>& shape, const Frame<n>& frame, double margin,
                                bool strict, std::int32_t outside, std::int32_t inside,
                                const char* kind) {
  using Kind = typename Bounds<n>::Kind;
  if (const std::optional<bool> exterior = certifiable_surround<n>(shape, frame, margin, strict)) {
    return *exterior ? outside : inside;
  }
  const Bounds<n> set = shape.bounds();
  Box<n> domain;
  const IBox<n> d = frame.domain();
  for (int i = 0; i < n; ++i) {
    domain.lo[i] = d[i].lo;
    domain.hi[i] = d[i].hi;
  }
  std::string why;
  if (set.kind == Kind::bounded) {
    why = "the shape's certified bounding box " + box_text<n>(set.box) + " comes within " +
          format_number(margin) + " of the border of the domain " + box_text<n>(domain);
  } else {
    why = "the shape and its complement are both unbounded (a half-space, or a complement)";
  }
  throw Error(std::string(kind) + ": cannot certify the value of the cells outside the domain: " +
              why + "; enlarge the domain (or give none, so that the shape's box is padded)");
}

}  // namespace detail

#define CEDAR_INSTANTIATE(N)                                                                     \
  template std::optional<bool> detail::certifiable_surround<N>(const Shape<N>&, const Frame<N>&, \
                                                               double, bool);                    \
  template std::int32_t detail::certified_surround<N>(                                           \
      const Shape<N>&, const Frame<N>&, double, bool, std::int32_t, std::int32_t, const char*);

CEDAR_INSTANTIATE(1)
CEDAR_INSTANTIATE(2)
CEDAR_INSTANTIATE(3)
CEDAR_INSTANTIATE(4)

}  // namespace cedar
