#pragma once
// SPEC §3 [seed §3.3, eq 3.8–3.10]: binary image representation. Values 0 (exterior) and
// 1 (interior); the interior is the interior of the union of 1-cells. Not conservative when made
// from a shape (seed Alg 8 samples only the cell centres).

#include "cedar/image_base.hpp"

namespace cedar {

template <int n>
struct Bir : ImageBase<n> {
  static constexpr ImageKind kind = ImageKind::bir;
  bool operator==(const Bir& o) const noexcept {
    return this->frame == o.frame && this->surround == o.surround && this->grid == o.grid;
  }
};

}  // namespace cedar
