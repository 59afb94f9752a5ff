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

/// Kernels are small and called in the innermost loops: force inlining (g++ -O2 otherwise keeps
/// the larger ones, such as the sign-case multiplication, out of line).
#define CEDAR_KERNEL __attribute__((always_inline)) inline

namespace cedar::upward {

/// Returns x, but the compiler may not assume anything about the value, so it cannot cancel
/// the two negations of −((−a) ⊛ b). Not volatile: it may still be scheduled freely, which is
/// safe because kernels run in non-inlined functions called inside the rounding scope.
CEDAR_KERNEL double opaque(double x) noexcept {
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
CEDAR_KERNEL double fence(double x) noexcept {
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

// max / min as single maxsd / minsd instructions: a > b ? a : b and a < b ? a : b exactly (no NaN
// is ever involved). Written in asm because g++ -O2 turns the conditional into unpredictable
// branches in these kernels (2–3x slower, anchors/interval/RESULTS.md), and the SSE intrinsics
// add moves that clear the upper lane.
CEDAR_KERNEL double fmax2(double a, double b) noexcept {
#if defined(__SSE2__)
  asm("maxsd %1, %0" : "+x"(a) : "x"(b));
  return a;
#else
  return a > b ? a : b;
#endif
}
CEDAR_KERNEL double fmin2(double a, double b) noexcept {
#if defined(__SSE2__)
  asm("minsd %1, %0" : "+x"(a) : "x"(b));
  return a;
#else
  return a < b ? a : b;
#endif
}
/// 0·∞ is NaN in IEEE arithmetic but 0 in interval arithmetic (the bound ∞ is never attained).
CEDAR_KERNEL double nan_to_zero(double r) noexcept {
#if defined(__SSE2__)
  double ordered = r;
  asm("cmpordsd %0, %0" : "+x"(ordered));  // all ones unless r is NaN
  asm("andpd %1, %0" : "+x"(r) : "x"(ordered));
  return r;
#else
  return r == r ? r : 0.0;
#endif
}
/// sqrt rounded in the current mode (sqrtsd; the build uses -fno-math-errno, so no errno path).
CEDAR_KERNEL double sqrt_up(double x) noexcept {
  return __builtin_sqrt(x);
}
/// The largest double below a positive double or +∞.
CEDAR_KERNEL double pred_positive(double x) noexcept {
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(x) - 1);
}
/// sqrt rounded downward, for x ≥ 0: RU(√x) if its square does not exceed x, else one step
/// below it (RD(√x) ≥ pred(RU(√x))). Exact squares such as 0, 1, 4 stay exact.
CEDAR_KERNEL double sqrt_down(double x) noexcept {
  const double s = sqrt_up(x);
  const double squared = opaque(s) * s;  // rounded up: squared ≥ s², so squared ≤ x proves s ≤ √x
  return squared <= x ? s : pred_positive(s);
}
/// a·b rounded down, a·b rounded up.
CEDAR_KERNEL double mul_down(double a, double b) noexcept {
  return -nan_to_zero(opaque(-a) * b);
}
CEDAR_KERNEL double mul_up(double a, double b) noexcept {
  return nan_to_zero(a * b);
}
/// a + b rounded up, a + b and a − b rounded down (inside RoundingScope(upward)).
CEDAR_KERNEL double add_up(double a, double b) noexcept {
  return a + b;
}
CEDAR_KERNEL double add_down(double a, double b) noexcept {
  return -(opaque(-a) - b);
}
CEDAR_KERNEL double sub_down(double a, double b) noexcept {
  return -(opaque(-a) + b);
}
/// a/b rounded down (no 0/0 or ∞/∞ in the callers).
CEDAR_KERNEL double div_down(double a, double b) noexcept {
  return -(opaque(-a) / b);
}

// ---- unchecked kernels: PRECONDITION also that no operand is empty -------------------------
// The shape interpreter uses these: a non-empty box never yields an empty intermediate there
// (sqrt only sees sums of squares; divisors are validated never to be {0}).
namespace unchecked {

CEDAR_KERNEL Interval add(Interval a, Interval b) noexcept {
  return Interval::raw(-(opaque(-a.lo) - b.lo), a.hi + b.hi);
}
CEDAR_KERNEL Interval sub(Interval a, Interval b) noexcept {
  return Interval::raw(-(opaque(-a.lo) + b.hi), a.hi - b.lo);
}
/// Moore's sign cases: two products in eight of the nine cases, four when both straddle 0.
CEDAR_KERNEL Interval mul(Interval a, Interval b) noexcept {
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
CEDAR_KERNEL Interval div(Interval a, Interval b) noexcept {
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
CEDAR_KERNEL Interval sqr(Interval a) noexcept {
  const double mig = fmax2(fmax2(a.lo, -a.hi), 0.0);
  const double mag = fmax2(-a.lo, a.hi);
  return Interval::raw(-(opaque(-mig) * mig), mag * mag);
}
/// sqr for a ≥ 0 (e.g. the result of max(·, 0)).
CEDAR_KERNEL Interval sqr_nonnegative(Interval a) noexcept {
  return Interval::raw(-(opaque(-a.lo) * a.lo), a.hi * a.hi);
}
CEDAR_KERNEL Interval sqrt(Interval a) noexcept {
  return Interval::raw(sqrt_down(fmax2(a.lo, 0.0)), sqrt_up(a.hi));
}
CEDAR_KERNEL Interval abs(Interval a) noexcept {
  return Interval::raw(fmax2(fmax2(a.lo, -a.hi), 0.0), fmax2(-a.lo, a.hi));
}
CEDAR_KERNEL Interval max(Interval a, Interval b) noexcept {
  return Interval::raw(fmax2(a.lo, b.lo), fmax2(a.hi, b.hi));
}
CEDAR_KERNEL Interval min(Interval a, Interval b) noexcept {
  return Interval::raw(fmin2(a.lo, b.lo), fmin2(a.hi, b.hi));
}

}  // namespace unchecked

// ---- checked kernels: empty in ⇒ empty out ---------------------------------------------------

CEDAR_KERNEL Interval add(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::add(a, b);
}
CEDAR_KERNEL Interval sub(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::sub(a, b);
}
CEDAR_KERNEL Interval add(Interval a, double b) noexcept {
  return upward::add(a, Interval::raw(b, b));
}
CEDAR_KERNEL Interval sub(Interval a, double b) noexcept {
  return upward::sub(a, Interval::raw(b, b));
}
CEDAR_KERNEL Interval neg(Interval a) noexcept {
  return -a;
}
CEDAR_KERNEL Interval mul(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::mul(a, b);
}
CEDAR_KERNEL Interval div(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::div(a, b);
}
CEDAR_KERNEL Interval div(Interval a, double b) noexcept {
  return upward::div(a, Interval(b));
}
CEDAR_KERNEL Interval sqr(Interval a) noexcept {
  return a.is_empty() ? Interval::empty() : unchecked::sqr(a);
}
CEDAR_KERNEL Interval sqrt(Interval a) noexcept {
  return a.is_empty() || a.hi < 0.0 ? Interval::empty() : unchecked::sqrt(a);
}
/// seed Alg 1.
CEDAR_KERNEL Interval abs(Interval a) noexcept {
  return a.is_empty() ? Interval::empty() : unchecked::abs(a);
}
/// seed Alg 2.
CEDAR_KERNEL Interval max(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::max(a, b);
}
/// seed Alg 3.
CEDAR_KERNEL Interval min(Interval a, Interval b) noexcept {
  return a.is_empty() || b.is_empty() ? Interval::empty() : unchecked::min(a, b);
}
/// max(a, 0) and min(a, 0), the clamps of seed Alg 6.
CEDAR_KERNEL Interval max0(Interval a) noexcept {
  return upward::max(a, Interval::raw(0.0, 0.0));
}
CEDAR_KERNEL Interval min0(Interval a) noexcept {
  return upward::min(a, Interval::raw(0.0, 0.0));
}

/// seed Alg 4: sqrt(Σ sqr(p_i − q_i)) over n coordinates.
template <class P, class Q>
CEDAR_KERNEL Interval distance(const P& p, const Q& q, int n) noexcept {
  Interval s = upward::sqr(upward::sub(p[0], q[0]));
  for (int i = 1; i < n; ++i) s = upward::add(s, upward::sqr(upward::sub(p[i], q[i])));
  return upward::sqrt(s);
}
/// The Euclidean norm sqrt(Σ sqr(v_i)).
template <class V>
CEDAR_KERNEL Interval norm(const V& v, int n) noexcept {
  Interval s = upward::sqr(v[0]);
  for (int i = 1; i < n; ++i) s = upward::add(s, upward::sqr(v[i]));
  return upward::sqrt(s);
}

}  // namespace cedar::upward
