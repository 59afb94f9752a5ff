// SPEC §6.2, seed §7.2: BIR → CDR with coarsening factor k ≥ 1. The BIR defines its own shape A,
// the union of its closed 1-cells (surround cells included). A coarse centre c lies in int(A)
// when its distance D to the union of the closed 0-cells is > 0, and then d(c, ∂A) = D exactly
// (∂A is made of faces of 0-cells, and the nearest point of the 0-cells is on it); symmetrically
// outside. u = ∓min(m, ⌊D/γ + ½⌋) from a certified lower bound of D (the kernel of SPEC §6.1,
// cell_set_distance.hpp), rounded down: correct, and tight up to rounding, for A.

#include <limits>

#include "cedar/convert.hpp"
#include "cell_set_distance.hpp"

namespace cedar {

template <int n>
Cdr<n> to_cdr(const Bir<n>& bir, int k, const Quant& quant, const ConvertOptions& options) {
  constexpr std::int32_t lowest = std::numeric_limits<std::int32_t>::min();
  constexpr std::int32_t highest = std::numeric_limits<std::int32_t>::max();
  // Not inside: the 0-cells; not outside: the 1-cells.
  return detail::coarsen_to_cdr<n>(bir, detail::ValueClass{lowest, 0},
                                   detail::ValueClass{1, highest}, k, quant, options,
                                   "to_cdr (BIR -> CDR)");
}

template Cdr<1> to_cdr<1>(const Bir<1>&, int, const Quant&, const ConvertOptions&);
template Cdr<2> to_cdr<2>(const Bir<2>&, int, const Quant&, const ConvertOptions&);
template Cdr<3> to_cdr<3>(const Bir<3>&, int, const Quant&, const ConvertOptions&);
template Cdr<4> to_cdr<4>(const Bir<4>&, int, const Quant&, const ConvertOptions&);

}  // namespace cedar
