#pragma once
// SPEC §1: the inline interval kernels. PRECONDITION for every function in cedar::upward: the
// calling thread is inside a RoundingScope(RoundingScope::Mode::upward).
//
// Technique (measured in ../shared/anchors/interval/RESULTS.md, row e2_up_opp_barrier; chosen in
// docs/decisions.md): the rounding mode is set to upward once per kernel; upper bounds are
// computed directly, lower bounds as −((−a) ⊛ b), where the inner negation passes through an
// opaque value barrier so the compiler cannot cancel the two negations. Translation units that
// include this header must be compiled with -frounding-math -fno-fast-math (target cedar_fp).

#include <bit>
#include <cstdint>

#include "cedar/interval.hpp"

#if defined(__FAST_MATH__)
#error "cedar/detail/interval_upward.hpp must not be compiled with -ffast-math"
#endif

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace cedar::upward {

/// Returns x, but the compiler may not assume anything about the value, so it cannot cancel
/// the two negations of −((−a) ⊛ b). Not volatile: it may still be scheduled freely, which is
/// safe because kernels run in non-inlined functions called inside the rounding scope.
inline double opaque(double x) noexcept {
#if defined(__SSE2__)
  asm("" : "+x"(x));
#elif defined(__aarch64__)
  asm("" : "+w"(x));
#else
  volatile double v = x;
  x = v;
#endif
  return x;
}

/// Like opaque, and also ordered with respect to the rounding-mode switches (volatile asm is
/// never reordered across other volatile asm): values passed through fence() after entering a
/// RoundingScope are computed on inside it.
inline double fence(double x) noexcept {
#if defined(__SSE2__)
  asm volatile("" : "+x"(x));
#elif defined(__aarch64__)
  asm volatile("" : "+w"(x));
#else
  volatile double v = x;
  x = v;
#endif
  return x;
}

inline double fmax2(double a, double b) noexcept {
#if defined(__SSE2__)
  return _mm_cvtsd_f64(_mm_max_sd(_mm_set_sd(a), _mm_set_sd(b)));  // branch-free maxsd
#else
  return a > b ? a : b;
#endif
}
inline double fmin2(double a, double b) noexcept {
#if defined(__SSE2__)
  return _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(a), _mm_set_sd(b)));
#else
  return a < b ? a : b;
#endif
}
/// 0·∞ is NaN in IEEE arithmetic but 0 in interval arithmetic (the bound ∞ is never attained).
inline double nan_to_zero(double r) noexcept {
#if defined(__SSE2__)
  const __m128d v = _mm_set_sd(r);
  return _mm_cvtsd_f64(_mm_and_pd(_mm_cmpord_sd(v, v), v));
#else
  return r == r ? r : 0.0;
#endif
}
/// sqrt rounded upward (the current mode).
inline double sqrt_up(double x) noexcept {
#if defined(__SSE2__)
  return _mm_cvtsd_f64(_mm_sqrt_sd(_mm_setzero_pd(), _mm_set_sd(x)));
#else
  return __builtin_sqrt(x);
#endif
}
/// The largest double below a positive double or +∞.
inline double pred_positive(double x) noexcept {
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(x) - 1);
}
/// sqrt rounded downward, for x ≥ 0: RU(√x) if its square does not exceed x, else one step
/// below it (RD(√x) ≥ pred(RU(√x))). Exact squares such as 0, 1, 4 stay exact.
inline double sqrt_down(double x) noexcept {
  const double s = sqrt_up(x);
  const double sq = opaque(s) * s;  // rounded up: sq ≥ s², so sq ≤ x proves s ≤ √x
  return sq <= x ? s : pred_positive(s);
}
/// a·b rounded down, a·b rounded up.
inline double mul_down(double a, double b) noexcept { return -nan_to_zero(opaque(-a) * b); }
inline double mul_up(double a, double b) noexcept { return nan_to_zero(a * b); }
/// a/b rounded down (no 0/0 or ∞/∞ in the callers).
inline double div_down(double a, double b) noexcept { return -(opaque(-a) / b); }

// ---- unchecked kernels: PRECONDITION also that no operand is empty -------------------------
// The shape interpreter uses these: a non-empty box never yields an empty intermediate there
// (sqrt only sees sums of squares; divisors are validated never to be {0}).
namespace unchecked {

inline Interval add(Interval a, Interval b) noexcept {
  return Interval::raw(-(opaque(-a.lo) - b.lo), a.hi + b.hi);
}
inline Interval sub(Interval a, Interval b) noexcept {
  return Interval::raw(-(opaque(-a.lo) + b.hi), a.hi - b.lo);
}
/// Moore's sign cases: two products in eight of the nine cases, four when both straddle 0.
inline Interval mul(Interval a, Interval b) noexcept {
  if (a.lo >= 0.0) {
    if (b.lo >= 0.0) return Interval::raw(mul_down(a.lo, b.lo), mul_up(a.hi, b.hi));
    if (b.hi <= 0.0) return Interval::raw(mul_down(a.hi, b.lo), mul_up(a.lo, b.hi));
    return Interval::raw(mul_down(a.hi, b.lo), mul_up(a.hi, b.hi));
  }
  if (a.hi <= 0.0) {
    if (b.lo >= 0.0) return Interval::raw(mul_down(a.lo, b.hi), mul_up(a.hi, b.lo));
    if (b.hi <= 0.0) return Interval::raw(mul_down(a.hi, b.hi), mul_up(a.lo, b.lo));
    return Interval::raw(mul_down(a.lo, b.hi), mul_up(a.lo, b.lo));
  }
  if (b.lo >= 0.0) return Interval::raw(mul_down(a.lo, b.hi), mul_up(a.hi, b.hi));
  if (b.hi <= 0.0) return Interval::raw(mul_down(a.hi, b.lo), mul_up(a.lo, b.lo));
  return Interval::raw(fmin2(mul_down(a.lo, b.hi), mul_down(a.hi, b.lo)),
                       fmax2(mul_up(a.lo, b.lo), mul_up(a.hi, b.hi)));
}
inline Interval div(Interval a, Interval b) noexcept {
  constexpr double inf = std::numeric_limits<double>::infinity();
  if (b.lo > 0.0) {
    if (a.lo >= 0.0) return Interval::raw(div_down(a.lo, b.hi), a.hi / b.lo);
    if (a.hi <= 0.0) return Interval::raw(div_down(a.lo, b.lo), a.hi / b.hi);
    return Interval::raw(div_down(a.lo, b.lo), a.hi / b.lo);
  }
  if (b.hi < 0.0) {
    if (a.lo >= 0.0) return Interval::raw(div_down(a.hi, b.hi), a.lo / b.lo);
    if (a.hi <= 0.0) return Interval::raw(div_down(a.hi, b.lo), a.lo / b.hi);
    return Interval::raw(div_down(a.hi, b.hi), a.lo / b.hi);
  }
  // 0 ∈ b.
  if (b.lo == 0.0 && b.hi == 0.0) return Interval::empty();  // no real quotient exists
  if (a.lo == 0.0 && a.hi == 0.0) return Interval::raw(0.0, 0.0);
  if (a.lo >= 0.0) {
    if (b.lo == 0.0) return Interval::raw(div_down(a.lo, b.hi), inf);  // b = [0, d]
    if (b.hi == 0.0) return Interval::raw(-inf, a.lo / b.lo);          // b = [c, 0]
    return Interval::whole();
  }
  if (a.hi <= 0.0) {
    if (b.lo == 0.0) return Interval::raw(-inf, a.hi / b.hi);
    if (b.hi == 0.0) return Interval::raw(div_down(a.hi, b.lo), inf);
    return Interval::whole();
  }
  return Interval::whole();
}
/// [mig², mag²]; no 0·∞ can occur (both factors are the same bound).
inline Interval sqr(Interval a) noexcept {
  const double mig = fmax2(fmax2(a.lo, -a.hi), 0.0);
  const double mag = fmax2(-a.lo, a.hi);
  return Interval::raw(-(opaque(-mig) * mig), mag * mag);
}
/// sqr for a ≥ 0 (e.g. the result of max(·, 0)).
inline Interval sqr_nonnegative(Interval a) noexcept {
  return Interval::raw(-(opaque(-a.lo) * a.lo), a.hi * a.hi);
}
inline Interval sqrt(Interval a) noexcept {
  return Interval::raw(sqrt_down(fmax2(a.lo, 0.0)), sqrt_up(a.hi));
}
inline Interval abs(Interval a) noexcept {
  return Interval::raw(fmax2(fmax2(a.lo, -a.hi), 0.0), fmax2(-a.lo, a.hi));
}
inline Interval max(Interval a, Interval b) noexcept {
  return Interval::raw(fmax2(a.lo, b.lo), fmax2(a.hi, b.hi));
}
inline Interval min(Interval a, Interval b) noexcept {
  return Interval::raw(fmin2(a.lo, b.lo), fmin2(a.hi, b.hi));
}

}  // namespace unchecked

// ---- checked kernels: empty in ⇒ empty out ---------------------------------------------------

inline Interval add(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::add(a, b);
}
inline Interval sub(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::sub(a, b);
}
inline Interval add(Interval a, double b) noexcept { return upward::add(a, Interval::raw(b, b)); }
inline Interval sub(Interval a, double b) noexcept { return upward::sub(a, Interval::raw(b, b)); }
inline Interval neg(Interval a) noexcept { return -a; }
inline Interval mul(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::mul(a, b);
}
inline Interval div(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::div(a, b);
}
inline Interval div(Interval a, double b) noexcept { return upward::div(a, Interval(b)); }
inline Interval sqr(Interval a) noexcept {
  return a.is_empty() ? Interval::empty() : unchecked::sqr(a);
}
inline Interval sqrt(Interval a) noexcept {
  return a.is_empty() || a.hi < 0.0 ? Interval::empty() : unchecked::sqrt(a);
}
/// seed Alg 1.
inline Interval abs(Interval a) noexcept {
  return a.is_empty() ? Interval::empty() : unchecked::abs(a);
}
/// seed Alg 2.
inline Interval max(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::max(a, b);
}
/// seed Alg 3.
inline Interval min(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::min(a, b);
}
/// max(a, 0) and min(a, 0), the clamps of seed Alg 6.
inline Interval max0(Interval a) noexcept { return upward::max(a, Interval::raw(0.0, 0.0)); }
inline Interval min0(Interval a) noexcept { return upward::min(a, Interval::raw(0.0, 0.0)); }

/// seed Alg 4: sqrt(Σ sqr(p_i − q_i)) over n coordinates.
template <class P, class Q>
inline Interval distance(const P& p, const Q& q, int n) noexcept {
  Interval s = upward::sqr(upward::sub(p[0], q[0]));
  for (int i = 1; i < n; ++i) s = upward::add(s, upward::sqr(upward::sub(p[i], q[i])));
  return upward::sqrt(s);
}
/// The Euclidean norm sqrt(Σ sqr(v_i)).
template <class V>
inline Interval norm(const V& v, int n) noexcept {
  Interval s = upward::sqr(v[0]);
  for (int i = 1; i < n; ++i) s = upward::add(s, upward::sqr(v[i]));
  return upward::sqrt(s);
}

}  // namespace cedar::upward
