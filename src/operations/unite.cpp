// Issue 15, SPEC §2 (union = min) on images: the union of two images on one frame, cell by cell,
// surround included. CDR / TIR: min(a, b); BIR: a OR b. Proof (docs/operations.md "CSG"): a
// negative min is one input's interior claim, and int(A) ⊆ int(A ∪ B); a positive min means both
// claim the exterior and the smaller ball lies in ext(A) ∩ ext(B) = ext(A ∪ B).

#include "operations/combine.hpp"

namespace cedar::detail {

template <class Image>
Image unite_pair(const Image& a, const Image& b, const Exec& exec) {
  return combine_images<Image>(
      a, b, exec, [](std::int32_t x, std::int32_t y) { return unite_value<Image>(x, y); });
}

#define CEDAR_INSTANTIATE(N)                                                     \
  template Bir<N> unite_pair<Bir<N>>(const Bir<N>&, const Bir<N>&, const Exec&); \
  template Tir<N> unite_pair<Tir<N>>(const Tir<N>&, const Tir<N>&, const Exec&); \
  template Cdr<N> unite_pair<Cdr<N>>(const Cdr<N>&, const Cdr<N>&, const Exec&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)

}  // namespace cedar::detail
