// SPEC §6.3, seed §7.3 and Alg 14: TIR → CDR with coarsening factor k ≥ 1. A coarse centre c is
// interior when it lies in the interior of the union of the −1 cells, i.e. when its distance D to
// the union of the closed 0 and +1 cells is > 0; then u = −min(m, ⌊D/γ + ½⌋) (rounded down, from
// the certified lower bound of the kernel of SPEC §6.1, cell_set_distance.hpp); symmetrically
// exterior with the −1 and 0 cells; else 0. Because ∂A ⊆ ∂T (the union of the 0-cells) for every
// shape A the TIR represents, d(c, ∂A) ≥ D and the result is correct for each of them.

#include <limits>

#include "cedar/convert.hpp"
#include "cell_set_distance.hpp"

namespace cedar {

template <int n>
Cdr<n> to_cdr(const Tir<n>& tir, int k, const Quant& quant, const ConvertOptions& options) {
  constexpr std::int32_t lowest = std::numeric_limits<std::int32_t>::min();
  constexpr std::int32_t highest = std::numeric_limits<std::int32_t>::max();
  // Not inside: the 0 and +1 cells; not outside: the −1 and 0 cells.
  return detail::coarsen_to_cdr<n>(tir, detail::ValueClass{0, highest},
                                   detail::ValueClass{lowest, 0}, k, quant, options,
                                   "to_cdr (TIR -> CDR)");
}

template Cdr<1> to_cdr<1>(const Tir<1>&, int, const Quant&, const ConvertOptions&);
template Cdr<2> to_cdr<2>(const Tir<2>&, int, const Quant&, const ConvertOptions&);
template Cdr<3> to_cdr<3>(const Tir<3>&, int, const Quant&, const ConvertOptions&);
template Cdr<4> to_cdr<4>(const Tir<4>&, int, const Quant&, const ConvertOptions&);

}  // namespace cedar
