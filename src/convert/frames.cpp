// SPEC §0, §4: the frames the conversions are usually given — covering a domain, around a shape's
// padded certified bounding box, and the frame `cedar make` uses for a scene.

#include <algorithm>
#include <cmath>
#include <string>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"

namespace cedar {

namespace {

// Coordinates are kept within 2^48 cells of 0 (issue 11, bug 2): beyond that a cell's centre and
// borders are no longer distinct doubles at a useful precision, and counting cells by repeated
// addition (as this code once did) can never reach the far border.
constexpr double kMaxCoordinateCells = 281474976710656.0;  // 2^48

std::string axis_text(int i) {
  return "axis " + std::to_string(i);
}

// Refuses a coordinate whose magnitude is too large for cells of size sigma.
void check_coordinate(double x, double sigma, int axis, const char* which) {
  using detail::format_number;
  if (!std::isfinite(x)) {
    throw Error("domain: " + axis_text(axis) + ": " + which + " " + format_number(x) +
                " is not a finite number");
  }
  if (!(std::fabs(x) / sigma <= kMaxCoordinateCells)) {
    throw Error("domain: " + axis_text(axis) + ": " + which + " " + format_number(x) + " lies " +
                format_number(std::fabs(x) / sigma) + " cells of size " + format_number(sigma) +
                " from 0, more than " + format_number(kMaxCoordinateCells) +
                " (the coordinates of cells so far out overflow double precision)");
  }
}

// Refuses an axis [lo, hi] that cannot be cut into cells of size sigma: reversed or not a
// number, more than kMaxCellsPerAxis cells (counted in closed form), or coordinates too far out.
void check_axis(double lo, double hi, double sigma, int i) {
  using detail::format_number;
  const double cells = (hi - lo) / sigma;  // inf when the extent overflows
  if (hi > lo && !(cells <= static_cast<double>(kMaxCellsPerAxis))) {
    throw Error(
        "domain: " + axis_text(i) + ": [" + format_number(lo) + ", " + format_number(hi) + "] is " +
        (std::isfinite(cells) ? format_number(std::ceil(cells)) : std::string("over 1e308")) +
        " cells per axis at sigma " + format_number(sigma) + ", more than " +
        std::to_string(kMaxCellsPerAxis));
  }
  check_coordinate(lo, sigma, i, "min");
  check_coordinate(hi, sigma, i, "max");
  if (!(hi > lo)) {
    throw Error("domain: " + axis_text(i) + ": max must exceed min, got min " + format_number(lo) +
                " and max " + format_number(hi));
  }
}

}  // namespace

template <int n>
Frame<n> frame_covering(const Box<n>& domain, double sigma) {
  using detail::format_number;
  if (!std::isfinite(sigma) || !(sigma > 0.0))
    throw Error("sigma: must be a finite number > 0, got " + format_number(sigma));
  Index<n> size;
  for (int i = 0; i < n; ++i) {
    const double lo = domain.lo[i], hi = domain.hi[i];
    check_axis(lo, hi, sigma, i);  // the cell count in closed form, before any loop (bug 2)
    const double cells = (hi - lo) / sigma;
    // ceil rounds the quotient; the far border o + σN must reach hi, which one or two more cells
    // always achieve once the coordinates are within 2^48 cells of 0.
    double k = std::max(1.0, std::ceil(cells));
    for (int extra = 0; extra < 4 && lo + k * sigma < hi; ++extra) k += 1.0;
    if (lo + k * sigma < hi || k > static_cast<double>(kMaxCellsPerAxis)) {
      throw Error("domain: " + axis_text(i) + ": cannot cover [" + format_number(lo) + ", " +
                  format_number(hi) + "] with at most " + std::to_string(kMaxCellsPerAxis) +
                  " cells of size " + format_number(sigma));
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
    check_axis(lo, hi, sigma, i);  // so that k below is an exact integer (bug 2)
    double k = std::floor(lo / sigma);
    for (int fix = 0; fix < 4 && k * sigma > lo; ++fix) k -= 1.0;  // snapped to whole cells,
    if (k * sigma > lo) throw Error("domain: " + axis_text(i) + ": cannot snap the origin");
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
