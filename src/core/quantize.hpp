#pragma once
// src/core, SPEC §3.1, §6.4: the largest CDR magnitude a certified distance bound allows (every
// conversion that quantises a distance: to_cdr from a shape, BIR / TIR → CDR, resampling), and
// the exact carry-over of a claim to another quantum.

#include <cmath>
#include <cstdint>

#include "cedar/detail/interval_upward.hpp"
#include "cedar/interval.hpp"
#include "sabotage.hpp"

namespace cedar::detail {

// PRECONDITION: inside RoundingScope(upward).
// ℓ > 0 a certified lower bound of the distance; the largest u with γ(u − ½) ≤ ℓ, capped at m:
// t = RD(RD(ℓ/γ) + ½) ≤ ℓ/γ + ½, so ⌊t⌋ ≤ ⌊ℓ/γ + ½⌋ (never an overestimate).
inline std::int32_t magnitude(double lower, double gamma, std::int32_t m) noexcept {
  using upward::opaque;
  const double q = -(opaque(-lower) / gamma);
  const double t = -(opaque(-q) - 0.5);  // ≥ ½, so truncation is the floor
  return sabotage_magnitude(t >= static_cast<double>(m) ? m : static_cast<std::int32_t>(t), m, t);
}

/// SPEC §3.1 quantisation of a certified lower bound ℓ of a distance (quantize.hpp), 0 for ℓ ≤ 0.
/// PRECONDITION: inside RoundingScope(upward).
inline std::int32_t magnitude_down(double lower, double gamma, std::int32_t m) noexcept {
  return lower > 0.0 ? magnitude(lower, gamma, m) : 0;
}

/// Exact comparison x·(a − ½) ≤ y·(b − ½) of the radii of two quantisations (x, y > 0 finite;
/// a, b ≥ 1 integers < 2³¹): the products of a double and a half-integer have at most 86
/// significant bits, so they are exact in binary128 and the comparison decides exactly.
#if defined(__SIZEOF_FLOAT128__)
__extension__ typedef __float128 ExactProduct;
#define CEDAR_EXACT_PRODUCT 1
#endif
inline bool radius_at_most(double x, std::int64_t a, double y, std::int64_t b) noexcept {
#if CEDAR_EXACT_PRODUCT
  const ExactProduct left = static_cast<ExactProduct>(x) * (static_cast<double>(a) - 0.5);
  const ExactProduct right = static_cast<ExactProduct>(y) * (static_cast<double>(b) - 0.5);
  return left <= right;
#else
  // Certified but not exact: claims "at most" only when interval arithmetic proves it.
  const Interval left = Interval(x) * Interval(static_cast<double>(a) - 0.5);
  const Interval right = Interval(y) * Interval(static_cast<double>(b) - 0.5);
  return left.hi <= right.lo;
#endif
}

/// SPEC §6.4 carry-over of a claim: the largest v in 0..m′ with γ′(v − ½) ≤ γ(a − ½), decided
/// exactly (so γ′ = γ gives back min(a, m′)). a ≥ 1.
inline std::int32_t carry_magnitude(std::int32_t a, double gamma, double gamma2,
                                    std::int32_t m2) noexcept {
  double estimate = std::floor(gamma / gamma2 * (static_cast<double>(a) - 0.5) + 0.5);
  if (!(estimate >= 0.0)) estimate = 0.0;
  std::int64_t v = estimate >= static_cast<double>(m2) ? m2 : static_cast<std::int64_t>(estimate);
  while (v > 0 && !radius_at_most(gamma2, v, gamma, a)) --v;
  while (v < m2 && radius_at_most(gamma2, v + 1, gamma, a)) ++v;
  return static_cast<std::int32_t>(v);
}

}  // namespace cedar::detail
