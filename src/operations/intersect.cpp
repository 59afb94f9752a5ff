// Issue 15, SPEC §2 (intersection = max) on images: the intersection of two images on one frame,
// cell by cell, surround included. CDR / TIR: max(a, b); BIR: a AND b. Proof (docs/operations.md
// "CSG"): a positive max is one input's exterior claim, and ext(A) ⊆ ext(A ∩ B); a negative max
// means both claim the interior and the smaller ball lies in int(A) ∩ int(B) = int(A ∩ B).

#include "operations/combine.hpp"

namespace cedar::detail {

template <class Image>
Image intersect_pair(const Image& a, const Image& b, const Exec& exec) {
  return combine_images<Image>(
      a, b, exec, [](std::int32_t x, std::int32_t y) { return intersect_value<Image>(x, y); });
}

#define CEDAR_INSTANTIATE(N)                                                         \
  template Bir<N> intersect_pair<Bir<N>>(const Bir<N>&, const Bir<N>&, const Exec&); \
  template Tir<N> intersect_pair<Tir<N>>(const Tir<N>&, const Tir<N>&, const Exec&); \
  template Cdr<N> intersect_pair<Cdr<N>>(const Cdr<N>&, const Cdr<N>&, const Exec&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)

}  // namespace cedar::detail
