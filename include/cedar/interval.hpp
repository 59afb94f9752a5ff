#pragma once
// SPEC §1, seed §2.5–§2.6 and Alg 1–4: closed intervals of doubles with outward rounding.
//
// An Interval [lo, hi] with lo, hi ∈ doubles ∪ {±∞} (never NaN) denotes the set of reals
// {x : lo ≤ x ≤ hi}; lo > hi is the empty interval. Every operation below satisfies the
// containment contract: for all reals x ∈ a, y ∈ b the exact x ⊛ y lies in a ⊛ b. Bounds are
// rounded outward by directed rounding (docs/decisions.md, "Rounding technique").
//
// The free functions declared here are safe to call from any code: they set the rounding mode
// they need, clear flush-to-zero / denormals-are-zero, and restore the caller's floating-point
// state before returning, so their results do not depend on the caller's rounding mode or on
// -ffast-math elsewhere in the program. Kernels that evaluate many operations in a row (the shape
// interpreter) use the faster inline forms of detail/interval_upward.hpp inside one
// RoundingScope instead.

#include <bit>
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <span>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#define CEDAR_X86_MXCSR 1
#else
#include <cfenv>
#endif

namespace cedar {

namespace detail {
/// A signed integer that orders doubles as the reals they denote (−0 and +0 get the same key;
/// ±∞ are the extremes). Comparing keys instead of doubles keeps the inline exact operations
/// right when the caller runs with denormals-are-zero (set by code linked with -ffast-math),
/// under which the processor's own comparisons read subnormal bounds as 0.
constexpr std::int64_t order_key(double x) noexcept {
  const auto b = std::bit_cast<std::int64_t>(x);
  return b >= 0 ? b : -(b & INT64_MAX);
}
constexpr bool less(double a, double b) noexcept {
  return order_key(a) < order_key(b);
}
constexpr bool less_equal(double a, double b) noexcept {
  return order_key(a) <= order_key(b);
}
constexpr bool is_nan(double x) noexcept {
  return (std::bit_cast<std::uint64_t>(x) & ~(std::uint64_t{1} << 63)) > 0x7FF0000000000000u;
}
}  // namespace detail

/// A closed interval of reals with double bounds. See the file comment for the contract.
struct Interval {
  double lo;
  double hi;

  /// The point interval [0, 0].
  constexpr Interval() noexcept : lo(0.0), hi(0.0) {}

  /// The point interval [x, x]. A NaN becomes the whole line (nothing is known about it);
  /// ±∞ is not a real number, so Interval(±∞) is empty.
  constexpr Interval(double x) noexcept : lo(x), hi(x) {  // NOLINT: implicit by design
    normalise();
  }

  /// The interval [lo, hi]. A NaN bound is widened to ±∞; lo = +∞, hi = −∞ or lo > hi give the
  /// (canonical) empty interval.
  constexpr Interval(double lo_, double hi_) noexcept : lo(lo_), hi(hi_) { normalise(); }

  /// The empty interval, stored as [+∞, −∞].
  static constexpr Interval empty() noexcept { return raw(kInf, -kInf); }
  /// The whole real line [−∞, +∞].
  static constexpr Interval whole() noexcept { return raw(-kInf, kInf); }
  /// Builds [lo, hi] without normalising. Precondition: no NaN, and either lo ≤ hi with
  /// lo < +∞ and hi > −∞, or the canonical empty [+∞, −∞]. Used by the kernels.
  static constexpr Interval raw(double lo_, double hi_) noexcept {
    Interval r;
    r.lo = lo_;
    r.hi = hi_;
    return r;
  }

  constexpr bool is_empty() const noexcept { return !detail::less_equal(lo, hi); }
  /// Bound-wise equality of the reals (so −0 == +0); all empty intervals built here are canonical.
  constexpr bool operator==(const Interval& b) const noexcept {
    return detail::order_key(lo) == detail::order_key(b.lo) &&
           detail::order_key(hi) == detail::order_key(b.hi);
  }
  /// True when the interval is a single real number.
  constexpr bool is_point() const noexcept {
    return detail::order_key(lo) == detail::order_key(hi);
  }

  Interval& operator+=(const Interval& b) noexcept;
  Interval& operator-=(const Interval& b) noexcept;
  Interval& operator*=(const Interval& b) noexcept;
  Interval& operator/=(const Interval& b) noexcept;

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr void normalise() noexcept {
    if (detail::is_nan(lo)) lo = -kInf;  // NaN: unknown lower bound
    if (detail::is_nan(hi)) hi = kInf;
    if (!detail::less_equal(lo, hi) || lo == kInf || hi == -kInf) {
      lo = kInf;
      hi = -kInf;
    }
  }
};

// ---- Exact operations (no rounding involved; integer comparisons, see detail::order_key) -------

/// Negation, exact: −[lo, hi] = [−hi, −lo].
constexpr Interval operator-(const Interval& a) noexcept {
  return a.is_empty() ? Interval::empty() : Interval::raw(-a.hi, -a.lo);
}
constexpr Interval operator+(const Interval& a) noexcept {
  return a;
}

/// The smallest interval containing both (an empty operand is ignored).
constexpr Interval hull(const Interval& a, const Interval& b) noexcept {
  if (a.is_empty()) return b;
  if (b.is_empty()) return a;
  return Interval::raw(detail::less(a.lo, b.lo) ? a.lo : b.lo,
                       detail::less(b.hi, a.hi) ? a.hi : b.hi);
}
/// The intersection as a set (empty if they do not meet).
constexpr Interval intersect(const Interval& a, const Interval& b) noexcept {
  if (a.is_empty() || b.is_empty()) return Interval::empty();
  const double lo = detail::less(b.lo, a.lo) ? a.lo : b.lo;
  const double hi = detail::less(a.hi, b.hi) ? a.hi : b.hi;
  return detail::less_equal(lo, hi) ? Interval::raw(lo, hi) : Interval::empty();
}

/// True when the real x lies in a.
constexpr bool contains(const Interval& a, double x) noexcept {
  return !detail::is_nan(x) && detail::less_equal(a.lo, x) && detail::less_equal(x, a.hi);
}
/// True when inner ⊆ outer (the empty set is contained in everything).
constexpr bool contains(const Interval& outer, const Interval& inner) noexcept {
  return inner.is_empty() ||
         (detail::less_equal(outer.lo, inner.lo) && detail::less_equal(inner.hi, outer.hi));
}
/// True when the two intervals share at least one real number.
constexpr bool overlaps(const Interval& a, const Interval& b) noexcept {
  return !a.is_empty() && !b.is_empty() && detail::less_equal(a.lo, b.hi) &&
         detail::less_equal(b.lo, a.hi);
}
/// Every member is > 0.
constexpr bool certainly_positive(const Interval& a) noexcept {
  return detail::less(0.0, a.lo);
}
/// Every member is < 0.
constexpr bool certainly_negative(const Interval& a) noexcept {
  return detail::less(a.hi, 0.0);
}
/// Same bounds, bit for bit apart from the sign of zero (equality of the represented sets).
constexpr bool same_set(const Interval& a, const Interval& b) noexcept {
  return (a.is_empty() && b.is_empty()) || a == b;
}

// ---- Rounded operations (out of line; each sets and restores the rounding mode) ---------------

Interval operator+(const Interval& a, const Interval& b) noexcept;
Interval operator-(const Interval& a, const Interval& b) noexcept;
Interval operator*(const Interval& a, const Interval& b) noexcept;
/// Division. A divisor containing 0 gives the appropriate half-line, or the whole line when the
/// quotient set is unbounded on both sides; a divisor equal to {0} gives the empty interval
/// (no real quotient exists); 0 / b = {0} for any b ≠ {0}.
Interval operator/(const Interval& a, const Interval& b) noexcept;

/// Square, [mig², mag²]: sqr([−1, 2]) = [0, 4], never a negative lower bound.
Interval sqr(const Interval& a) noexcept;
/// Square root of the non-negative part; sqrt of an interval entirely below 0 is empty.
Interval sqrt(const Interval& a) noexcept;
/// Absolute value [seed Alg 1].
Interval abs(const Interval& a) noexcept;
/// Maximum [seed Alg 2] and minimum [seed Alg 3], bound by bound (exact).
Interval max(const Interval& a, const Interval& b) noexcept;
Interval min(const Interval& a, const Interval& b) noexcept;
/// Euclidean distance between two interval points [seed Alg 4], sqrt(Σ sqr(p_i − q_i)).
/// Precondition: p.size() == q.size(). Any empty coordinate gives the empty interval.
Interval distance(std::span<const Interval> p, std::span<const Interval> q) noexcept;

/// A member of a close to its centre (round to nearest): mid([−∞, +∞]) = 0,
/// mid([−∞, x]) = −DBL_MAX, mid([x, +∞]) = DBL_MAX. NaN for the empty interval.
double mid(const Interval& a) noexcept;
/// hi − lo rounded up; 0 for the empty interval.
double width(const Interval& a) noexcept;

/// Enclosures of cos and sin of an angle given in degrees (an interval angle is a tolerance).
/// Multiples of 90° are exact; otherwise the bounds rest on libm's documented ≤ 1 ulp accuracy
/// for sin and cos, widened by 2 ulps plus the error of the degree-to-radian conversion.
Interval cos_degrees(const Interval& degrees) noexcept;
Interval sin_degrees(const Interval& degrees) noexcept;

inline Interval& Interval::operator+=(const Interval& b) noexcept {
  return *this = *this + b;
}
inline Interval& Interval::operator-=(const Interval& b) noexcept {
  return *this = *this - b;
}
inline Interval& Interval::operator*=(const Interval& b) noexcept {
  return *this = *this * b;
}
inline Interval& Interval::operator/=(const Interval& b) noexcept {
  return *this = *this / b;
}

/// "[lo, hi]" with enough digits to round-trip, or "[]" for the empty interval.
std::string to_string(const Interval& a);
std::ostream& operator<<(std::ostream& os, const Interval& a);

// ---- Rounding-mode scope ------------------------------------------------------------------------

/// Sets the floating-point state a kernel needs and restores the caller's state (rounding mode,
/// flush-to-zero, denormals-are-zero, exception masks and sticky flags) on destruction, per
/// thread. Inside an `upward` scope the inline kernels of detail/interval_upward.hpp are valid.
/// Both modes clear flush-to-zero and denormals-are-zero (set process-wide by code linked with
/// -ffast-math), without which subnormal bounds would be rounded the wrong way.
class RoundingScope {
 public:
  enum class Mode : std::uint8_t { nearest, upward };

  explicit RoundingScope(Mode mode) noexcept {
#if CEDAR_X86_MXCSR
    std::uint32_t csr;
    asm volatile("stmxcsr %0" : "=m"(csr) : : "memory");
    saved_ = csr;
    // Bits 13–14 rounding control, 15 flush-to-zero, 6 denormals-are-zero, 7–12 exception masks.
    csr &= ~(0x6000u | 0x8000u | 0x0040u);
    csr |= 0x1F80u;  // mask all exceptions: ±∞ are ordinary bounds here
#if !defined(CEDAR_SABOTAGE_HOOKS)
    if (mode == Mode::upward) csr |= 0x4000u;
#else  // the mutant library only: src/core/sabotage_interval.hpp (force-included there)
    if (mode == Mode::upward) csr |= detail::sabotage_upward_mxcsr();
#endif
    asm volatile("ldmxcsr %0" : : "m"(csr) : "memory");
#else
    std::fegetenv(&saved_);
#if defined(CEDAR_SABOTAGE_HOOKS)  // src/core/sabotage_interval.hpp
    std::fesetround(mode == Mode::upward ? detail::sabotage_upward_fe() : FE_TONEAREST);
#else
    std::fesetround(mode == Mode::upward ? FE_UPWARD : FE_TONEAREST);
#endif
#endif
  }
  ~RoundingScope() {
#if CEDAR_X86_MXCSR
    asm volatile("ldmxcsr %0" : : "m"(saved_) : "memory");
#else
    std::fesetenv(&saved_);
#endif
  }
  RoundingScope(const RoundingScope&) = delete;
  RoundingScope& operator=(const RoundingScope&) = delete;

 private:
#if CEDAR_X86_MXCSR
  std::uint32_t saved_;
#else
  std::fenv_t saved_;
#endif
};

}  // namespace cedar
