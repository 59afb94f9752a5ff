// SPEC §0, §4: the frames the conversions are usually given — covering a domain, around a shape's
// padded certified bounding box, and the frame `cedar make` uses for a scene.

#include <cmath>
#include <string>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"

namespace cedar {

template <int n>
Frame<n> frame_covering(const Box<n>& domain, double sigma) {
  Index<n> size;
  for (int i = 0; i < n; ++i) {
    const double extent = domain.hi[i] - domain.lo[i];
    if (!(extent > 0.0) || !std::isfinite(extent))
      throw Error("domain: max must exceed min on every axis");
    double k = std::ceil(extent / sigma);
    while (domain.lo[i] + k * sigma < domain.hi[i]) k += 1.0;
    if (!(k <= static_cast<double>(kMaxCellsPerAxis))) {
      throw Error("domain: " + detail::format_number(k) + " cells along axis " + std::to_string(i) +
                  " at sigma " + detail::format_number(sigma) + " (at most " +
                  std::to_string(kMaxCellsPerAxis) + ")");
    }
    size[i] = static_cast<std::int64_t>(k);
  }
  return Frame<n>::make(sigma, domain.lo, size);
}

template <int n>
Frame<n> frame_around(const Shape<n>& shape, double sigma, double pad) {
  const Bounds<n> b = shape.bounds();
  if (b.kind == Bounds<n>::Kind::empty)
    throw Error("shape: empty (no point belongs to it): no domain to rasterise");
  if (b.kind == Bounds<n>::Kind::unbounded) {
    throw Error(
        "shape: unbounded (it contains a half-space or a complement): give the scene a domain");
  }
  Box<n> domain;
  for (int i = 0; i < n; ++i) {
    const double lo = b.box.lo[i] - pad, hi = b.box.hi[i] + pad;
    double k = std::floor(lo / sigma);
    while (k * sigma > lo) k -= 1.0;  // snapped to whole cells, never inside the padded box
    domain.lo[i] = k * sigma;
    domain.hi[i] = hi;
  }
  return frame_covering<n>(domain, sigma);
}

template <int n>
Frame<n> frame_for(const Scene<n>& scene, double sigma, double delta) {
  if (scene.domain) return frame_covering<n>(*scene.domain, sigma);
  const double pad = delta + 2 * sigma;
  if (scene.shape.bounds().kind == Bounds<n>::Kind::unbounded &&
      complement<n>(scene.shape).bounds().kind != Bounds<n>::Kind::unbounded) {
    return frame_around<n>(complement<n>(scene.shape), sigma, pad);  // a hole in all of space
  }
  return frame_around<n>(scene.shape, sigma, pad);
}

#define CEDAR_INSTANTIATE(N)                                          \
  template Frame<N> frame_covering<N>(const Box<N>&, double);         \
  template Frame<N> frame_around<N>(const Shape<N>&, double, double); \
  template Frame<N> frame_for<N>(const Scene<N>&, double, double);
CEDAR_INSTANTIATE(1)
CEDAR_INSTANTIATE(2)
CEDAR_INSTANTIATE(3)
CEDAR_INSTANTIATE(4)
#undef CEDAR_INSTANTIATE

}  // namespace cedar
