#pragma once
// SPEC §3: what BIR, TIR and CDR share — a frame, a sparse grid of values, and the surround value
// that every cell outside the domain has [seed eq 3.4]. The images themselves: bir.hpp, tir.hpp,
// cdr.hpp; all of them at once, and AnyImage: image.hpp.

#include <cstdint>

#include "cedar/frame.hpp"
#include "cedar/grid.hpp"

namespace cedar {

enum class ImageKind : std::uint8_t { bir = 1, tir = 2, cdr = 3 };

/// "bir", "tir" or "cdr".
const char* image_kind_name(ImageKind kind) noexcept;

template <int n>
struct ImageBase {
  Frame<n> frame;
  Grid<n> grid;
  std::int32_t surround = 0;

  /// The value of any cell of ℤⁿ: the grid inside the domain, the surround outside.
  std::int32_t value(const Index<n>& p) const noexcept {
    return frame.contains(p) ? grid.get(p) : surround;
  }
};

}  // namespace cedar
