// make_hook.hpp in one process (linked into `cedar`): the conversion as the library does it.

#include "make_hook.hpp"

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/tir.hpp"

namespace cedar::cli {

template <class Image, int n>
std::optional<Converted<Image>> convert_for_make(const Shape<n>& shape, const Frame<n>& frame,
                                                 const Quant& quant,
                                                 const ConvertOptions& options) {
  if constexpr (Image::kind == ImageKind::cdr) {
    return to_cdr_with_stats<n>(shape, frame, quant, options);
  } else if constexpr (Image::kind == ImageKind::tir) {
    return to_tir_with_stats<n>(shape, frame, options);
  } else {
    return to_bir_with_stats<n>(shape, frame, options);
  }
}

bool runs_unsplit_work() {
  return true;
}

#define CEDAR_MAKE_HOOK(n)                                                    \
  template std::optional<Converted<Bir<n>>> convert_for_make<Bir<n>, n>(      \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&); \
  template std::optional<Converted<Tir<n>>> convert_for_make<Tir<n>, n>(      \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&); \
  template std::optional<Converted<Cdr<n>>> convert_for_make<Cdr<n>, n>(      \
      const Shape<n>&, const Frame<n>&, const Quant&, const ConvertOptions&);
CEDAR_MAKE_HOOK(1)
CEDAR_MAKE_HOOK(2)
CEDAR_MAKE_HOOK(3)
CEDAR_MAKE_HOOK(4)
#undef CEDAR_MAKE_HOOK

}  // namespace cedar::cli
