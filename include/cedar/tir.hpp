#pragma once
// SPEC §3 [seed §3.4, eq 3.11–3.17]: ternary image representation. Values −1 (cell certainly
// inside), +1 (certainly outside), 0 (boundary or unknown); surround −1 or +1.

#include "cedar/image_base.hpp"

namespace cedar {

template <int n>
struct Tir : ImageBase<n> {
  static constexpr ImageKind kind = ImageKind::tir;
  bool operator==(const Tir& o) const noexcept {
    return this->frame == o.frame && this->surround == o.surround && this->grid == o.grid;
  }
};

}  // namespace cedar
