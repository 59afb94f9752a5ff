#pragma once
// SPEC §3 [seed §6.1–§6.2]: the clipped signed distance representation. Integer values −m..m,
// quantum γ, clip distance δ = γ·m, surround −m or +m. A cell of value u ≠ 0 with centre c claims
// c ∈ ext(A) (u > 0) or int(A) (u < 0) and d(c, ∂A) ≥ rad(u) = γ(|u| − ½); u = 0 claims nothing.

#include <cstdint>

#include "cedar/image_base.hpp"
#include "cedar/interval.hpp"

namespace cedar {

/// The quantisation of a CDR: γ, m and the storage width b = bits per value.
struct Quant {
  double gamma = 1.0;  ///< quantum, > 0
  std::int32_t m = 1;  ///< largest magnitude, ≥ 1
  int bits = 2;        ///< storage bits per value, ⌈log₂(2m + 1)⌉ ≤ bits ≤ 32

  /// m = 2^(b−1) − 1 and γ = δ/m (the experiments' choice, SPEC §3). δ > 0 in world units.
  static Quant from_delta(double delta, int bits);
  /// Validated; throws cedar::Error naming the field.
  static Quant make(double gamma, std::int64_t m, int bits);
  /// The fewest bits that hold −m..m.
  static int bits_for(std::int64_t m) noexcept;

  /// δ = γ·m (rounded to nearest; for display).
  double delta() const noexcept;
  /// Enclosure of rad(u) = γ(|u| − ½) for u ≠ 0, and [0, 0] for u = 0.
  Interval rad(std::int32_t u) const noexcept;

  bool operator==(const Quant&) const = default;
};

template <int n>
struct Cdr : ImageBase<n> {
  static constexpr ImageKind kind = ImageKind::cdr;
  Quant quant;
  bool operator==(const Cdr& o) const noexcept {
    return this->frame == o.frame && this->surround == o.surround && quant == o.quant &&
           this->grid == o.grid;
  }
};

}  // namespace cedar
