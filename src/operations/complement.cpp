// Issue 15, SPEC §2 (complement = −h̃) on images: −u for a CDR or a TIR, 1 − b for a BIR, every
// cell and the surround. Proof (docs/operations.md "CSG"): for a closed regular shape A,
// int(∁A) = ext(A) and ext(∁A) = int(A), so every claim swaps sides and keeps its radius; the
// operation is exact (an involution on the bytes).

#include "operations/combine.hpp"

namespace cedar {

template <class Image>
Operated<Image> complement_with_stats(const Image& image, const Exec& exec) {
  constexpr int n = image_dimension<Image>;
  const auto rule = [](std::int32_t u) { return detail::complement_value<Image>(u); };
  Operated<Image> r;
  r.image.frame = image.frame;
  if constexpr (Image::kind == ImageKind::cdr) r.image.quant = image.quant;
  r.image.surround = rule(image.surround);
  r.image.grid = detail::map_grid<n>(image, image.grid.value_bytes(), r.image.surround, exec, rule);
  r.stats = detail::operation_stats<n>(r.image, image, 0, Image::kind == ImageKind::bir, exec);
  return r;
}

#define CEDAR_INSTANTIATE(N)                                                           \
  template Operated<Bir<N>> complement_with_stats<Bir<N>>(const Bir<N>&, const Exec&); \
  template Operated<Tir<N>> complement_with_stats<Tir<N>>(const Tir<N>&, const Exec&); \
  template Operated<Cdr<N>> complement_with_stats<Cdr<N>>(const Cdr<N>&, const Exec&);
CEDAR_EACH_DIMENSION(CEDAR_INSTANTIATE)

}  // namespace cedar
