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

CEDAR_MAKE_HOOK_INSTANTIATIONS()

}  // namespace cedar::cli
