// Issue 15, SPEC §2 (difference = max(a, −b)) on images: A ∖ B = A ∩ ∁B on one frame, cell by
// cell, surround included. CDR / TIR: max(a, −b); BIR: a AND NOT b. Proof (docs/operations.md
// "CSG"): the complement image −b is correct for ∁B (complement.cpp), and the intersection rule
// (intersect.cpp) then gives A ∩ ∁B.

#include "operations/combine.hpp"

namespace cedar::detail {

template <class Image>
Image subtract_pair(const Image& a, const Image& b, const Exec& exec) {
  return combine_images<Image>(
      a, b, exec, [](std::int32_t x, std::int32_t y) { return subtract_value<Image>(x, y); });
}

#define CEDAR_INSTANTIATE(N)                                                        \
  template Bir<N> subtract_pair<Bir<N>>(const Bir<N>&, const Bir<N>&, const Exec&); \
  template Tir<N> subtract_pair<Tir<N>>(const Tir<N>&, const Tir<N>&, const Exec&); \
  template Cdr<N> subtract_pair<Cdr<N>>(const Cdr<N>&, const Cdr<N>&, const Exec&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)

}  // namespace cedar::detail
