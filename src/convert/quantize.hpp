#pragma once
// SPEC §3.1: the largest CDR magnitude a certified distance bound allows, shared by the
// conversions that quantise a distance (to_cdr from a shape, BIR / TIR → CDR).

#include <cstdint>

#include "cedar/detail/interval_upward.hpp"

namespace cedar::detail {

// PRECONDITION: inside RoundingScope(upward).
// ℓ > 0 a certified lower bound of the distance; the largest u with γ(u − ½) ≤ ℓ, capped at m:
// t = RD(RD(ℓ/γ) + ½) ≤ ℓ/γ + ½, so ⌊t⌋ ≤ ⌊ℓ/γ + ½⌋ (never an overestimate).
inline std::int32_t magnitude(double lower, double gamma, std::int32_t m) noexcept {
  using upward::opaque;
  const double q = -(opaque(-lower) / gamma);
  const double t = -(opaque(-q) - 0.5);  // ≥ ½, so truncation is the floor
  return t >= static_cast<double>(m) ? m : static_cast<std::int32_t>(t);
}

}  // namespace cedar::detail
