// Issue 15: hollowing. shell(A, T) = A ∖ (A ⊖ B_T): the offset by −T (offset.cpp) is correct for
// A ⊖ B_T and the input for A, so the difference (subtract.cpp) is correct for the shell of every
// shape A the input is correct for; every point of the cavity A ⊖ B_T is at depth ≥ T in A, so the
// wall is at least T thick (docs/operations.md "Shell"). Outward: (A ⊕ B_T) ∖ A, a mould.
//
// Drain holes: each drain is a capsule of diameter D from the given point (in the cavity) along
// its axis to where the axis leaves the input's domain — beyond the part, since the input's
// surround claims the outside of its domain — rasterised by to_cdr (SPEC §4, exact for a capsule)
// on the shell's frame grown so that the capsule's surround can be certified (the shell copied
// onto it: the same lattice, exact), and subtracted like any CSG operand. Within the wall the hole
// is a cylinder of diameter D; its round cap lies at the point.

#include <cmath>
#include <string>
#include <utility>

#include "cedar/convert.hpp"
#include "cedar/detail/format.hpp"
#include "cedar/error.hpp"
#include "cedar/shape.hpp"
#include "operations/combine.hpp"

namespace cedar {
namespace {

template <int n>
Cdr<n> drill(const Cdr<n>& part, const Frame<n>& input_frame, const Drain<n>& drain,
             const Exec& exec, std::size_t which) {
  const std::string what = "shell: drain " + std::to_string(which + 1);
  if (!(std::isfinite(drain.diameter) && drain.diameter > 0.0)) {
    throw Error(what + ": the diameter must be > 0, got " + detail::format_number(drain.diameter));
  }
  double length = 0.0;
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(drain.axis[i]) || !std::isfinite(drain.point[i])) {
      throw Error(what + ": the point and the axis must be finite");
    }
    length += drain.axis[i] * drain.axis[i];
  }
  length = std::sqrt(length);
  if (!(length > 0.0)) throw Error(what + ": the axis must not be 0");
  // Where the ray from the point along the axis leaves the input's domain.
  const IBox<n> domain = input_frame.domain();
  double exit = std::numeric_limits<double>::infinity();
  Vec<n> direction;
  for (int i = 0; i < n; ++i) {
    direction[i] = drain.axis[i] / length;
    if (drain.point[i] < domain[i].lo || drain.point[i] > domain[i].hi) {
      throw Error(what + ": the point lies outside the image's domain");
    }
    if (direction[i] > 0.0) exit = std::min(exit, (domain[i].hi - drain.point[i]) / direction[i]);
    if (direction[i] < 0.0) exit = std::min(exit, (domain[i].lo - drain.point[i]) / direction[i]);
  }
  IBox<n> a, b;
  for (int i = 0; i < n; ++i) {
    a[i] = Interval(drain.point[i]);
    b[i] = Interval(drain.point[i] + exit * direction[i]);
  }
  const Shape<n> hole = capsule<n>(a, b, Interval(drain.diameter / 2.0));
  // Room around the capsule for its surround's claim: δ + 2σ beyond its radius.
  const double sigma = part.frame.sigma;
  const auto cells = static_cast<std::int64_t>(
      std::ceil((drain.diameter / 2.0 + part.quant.delta() + 2.0 * sigma) / sigma) + 1.0);
  Frame<n> frame = part.frame;
  Cdr<n> grown = part;
  std::int64_t have = (part.frame.size[0] - input_frame.size[0]) / 2;
  if (have < cells) {
    // The same lattice, grown: every claim carries over exactly (embed_image).
    frame = grown_frame<n>(input_frame, cells);
    Index<n> shift;
    if (detail::same_lattice_inside<n>(part.frame, frame, shift)) {
      grown = detail::embed_image<Cdr<n>>(part, frame, shift, exec);
    } else {
      ConvertOptions convert;
      convert.exec = exec;
      grown = resample<n>(part, frame, part.quant, convert);
    }
  }
  ConvertOptions convert;
  convert.exec = exec;
  const Cdr<n> cylinder = to_cdr<n>(hole, frame, part.quant, convert);
  return detail::subtract_pair<Cdr<n>>(grown, cylinder, exec);
}

}  // namespace

template <int n>
Operated<Cdr<n>> shell_with_stats(const Cdr<n>& cdr, double thickness,
                                  const ShellOptions<n>& options) {
  if (!(std::isfinite(thickness) && thickness > 0.0)) {
    throw Error("shell: the thickness must be > 0, got " + detail::format_number(thickness));
  }
  OffsetOptions offset_options;
  offset_options.exec = options.exec;
  CsgOptions csg_options;
  csg_options.exec = options.exec;
  // The difference by address (no copy of either image, no statistics of its own): on one frame
  // the stored-form combination of combine.hpp; the outward shell's input lies on the grown
  // frame's lattice and is embedded exactly (csg.cpp).
  Cdr<n> s;
  if (!options.outward) {
    const Cdr<n> cavity = offset<n>(cdr, -thickness, offset_options);
    const Cdr<n>* both[] = {&cdr, &cavity};
    s = std::move(
        detail::csg_images<Cdr<n>>(CsgOperation::subtract, both, csg_options, false).image);
  } else {
    const Cdr<n> outer = offset<n>(cdr, thickness, offset_options);
    const Cdr<n>* both[] = {&outer, &cdr};
    s = std::move(
        detail::csg_images<Cdr<n>>(CsgOperation::subtract, both, csg_options, false).image);
  }
  for (std::size_t k = 0; k < options.drains.size(); ++k)
    s = drill<n>(s, cdr.frame, options.drains[k], options.exec, k);
  Operated<Cdr<n>> r;
  const std::int64_t shift = (s.frame.size[0] - cdr.frame.size[0]) / 2;
  r.stats = detail::operation_stats<n>(s, cdr, shift, false, options.exec);
  r.image = std::move(s);
  return r;
}

#define CEDAR_INSTANTIATE(N) \
  template Operated<Cdr<N>> shell_with_stats<N>(const Cdr<N>&, double, const ShellOptions<N>&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)

}  // namespace cedar
