// SPEC §1, seed §2.5–§2.6: the out-of-line, rounding-mode-safe interval operations.
//
// Each function opens its own RoundingScope, passes its inputs through value barriers after the
// mode change and its result through one before the restore, so the compiler can move no
// arithmetic across the mode switches (anchors/interval/RESULTS.md: g++ 12 CSEs across
// fesetround even with -frounding-math).

#include <cmath>
#include <cstdio>
#include <limits>
#include <ostream>

#include "cedar/detail/interval_upward.hpp"
#include "cedar/interval.hpp"

namespace cedar {
namespace {

using upward::opaque;
constexpr double kInf = std::numeric_limits<double>::infinity();

Interval pin(Interval a) noexcept {
  return Interval::raw(upward::fence(a.lo), upward::fence(a.hi));
}

template <class F>
Interval upward_unary(const Interval& a, F f) noexcept {
  const RoundingScope scope(RoundingScope::Mode::upward);
  return pin(f(pin(a)));
}
template <class F>
Interval upward_binary(const Interval& a, const Interval& b, F f) noexcept {
  const RoundingScope scope(RoundingScope::Mode::upward);
  return pin(f(pin(a), pin(b)));
}

// Enclosures of cos and sin of t degrees for 0 ≤ t ≤ 45, t finite. Inside a nearest scope the
// libm values are computed; the widening is then done rounding upward.
void sincos_base_degrees(double t, Interval& c, Interval& s) noexcept {
  if (t == 0.0) {
    c = Interval::raw(1.0, 1.0);
    s = Interval::raw(0.0, 0.0);
    return;
  }
  double rad, cv, sv;
  {
    const RoundingScope scope(RoundingScope::Mode::nearest);
    constexpr double kDegree = 0.017453292519943295;  // RN(π/180)
    rad = upward::fence(upward::fence(t) * kDegree);
    cv = upward::fence(std::cos(rad));
    sv = upward::fence(std::sin(rad));
  }
  const RoundingScope scope(RoundingScope::Mode::upward);
  // |rad − t·π/180| ≤ t·|kDegree − π/180| + ulp(rad)/2 ≤ rad·2⁻⁵² (1 + 2⁻⁵⁰); cos and sin are
  // 1-Lipschitz. libm's error is ≤ 1 ulp; results lie in [0, 1], so 1 ulp ≤ 2⁻⁵². Budget:
  // rad·2⁻⁵¹ + 2·2⁻⁵² + the smallest normal, all rounded up.
  const double e = upward::fence(rad) * 0x1p-51 + 0x1p-51 + std::numeric_limits<double>::min();
  const double clo = -(opaque(-cv) + e), chi = cv + e;
  const double slo = -(opaque(-sv) + e), shi = sv + e;
  c = Interval::raw(upward::fmax2(clo, 0.0), upward::fmin2(chi, 1.0));
  s = Interval::raw(upward::fmax2(slo, 0.0), upward::fmin2(shi, 1.0));
  c = pin(c);
  s = pin(s);
}

// Enclosures of cos and sin of a finite point angle in degrees.
void sincos_point_degrees(double deg, Interval& c, Interval& s) noexcept {
  const bool negative = deg < 0.0;
  double a = std::fmod(std::fabs(deg), 360.0);  // exact
  int quadrant = 0;
  if (a >= 270.0) {
    quadrant = 3;
  } else if (a >= 180.0) {
    quadrant = 2;
  } else if (a >= 90.0) {
    quadrant = 1;
  }
  const double t = a - 90.0 * quadrant;  // exact (Sterbenz)
  Interval cb, sb;
  if (t > 45.0) {
    sincos_base_degrees(90.0 - t, sb, cb);  // 90 − t exact (Sterbenz); cos t = sin(90 − t)
  } else {
    sincos_base_degrees(t, cb, sb);
  }
  switch (quadrant) {
    case 0:
      c = cb, s = sb;
      break;
    case 1:
      c = -sb, s = cb;
      break;
    case 2:
      c = -cb, s = -sb;
      break;
    default:
      c = sb, s = -cb;
      break;
  }
  if (negative) s = -s;
}

// Is some angle φ + 360k inside [a, b] (degrees, b − a < 360)? Answers true when unsure.
bool may_contain_angle(double a, double b, double phi) noexcept {
  const RoundingScope scope(RoundingScope::Mode::nearest);
  const double k = std::floor((upward::fence(a) - phi) / 360.0);
  const double tol = 1e-9 * (1.0 + std::fabs(a) + std::fabs(b));
  for (double j = k - 1.0; j <= k + 2.0; j += 1.0) {
    const double x = phi + 360.0 * j;
    if (x >= a - tol && x <= b + tol) return true;
  }
  return false;
}

enum class Trig { cos, sin };
Interval trig_degrees(const Interval& degrees, Trig which) noexcept {
  // The reduction and the tests below must not run in the caller's environment: with
  // denormals-are-zero a subnormal angle compared equal to 0 and got the exact results of 0°.
  const RoundingScope scope(RoundingScope::Mode::nearest);
  const Interval deg = pin(degrees);
  if (deg.is_empty()) return Interval::empty();
  if (!std::isfinite(deg.lo) || !std::isfinite(deg.hi) || width(deg) >= 360.0) {
    return Interval::raw(-1.0, 1.0);
  }
  Interval c0, s0, c1, s1;
  sincos_point_degrees(deg.lo, c0, s0);
  sincos_point_degrees(deg.hi, c1, s1);
  Interval r = which == Trig::cos ? hull(c0, c1) : hull(s0, s1);
  if (deg.lo == deg.hi) return pin(r);
  const double at_max = which == Trig::cos ? 0.0 : 90.0;
  const double at_min = which == Trig::cos ? 180.0 : 270.0;
  if (may_contain_angle(deg.lo, deg.hi, at_max)) r.hi = 1.0;
  if (may_contain_angle(deg.lo, deg.hi, at_min)) r.lo = -1.0;
  return pin(r);
}

}  // namespace

Interval operator+(const Interval& a, const Interval& b) noexcept {
  return upward_binary(a, b, [](Interval x, Interval y) { return upward::add(x, y); });
}
Interval operator-(const Interval& a, const Interval& b) noexcept {
  return upward_binary(a, b, [](Interval x, Interval y) { return upward::sub(x, y); });
}
Interval operator*(const Interval& a, const Interval& b) noexcept {
  return upward_binary(a, b, [](Interval x, Interval y) { return upward::mul(x, y); });
}
Interval operator/(const Interval& a, const Interval& b) noexcept {
  return upward_binary(a, b, [](Interval x, Interval y) { return upward::div(x, y); });
}
Interval sqr(const Interval& a) noexcept {
  return upward_unary(a, [](Interval x) { return upward::sqr(x); });
}
Interval sqrt(const Interval& a) noexcept {
  return upward_unary(a, [](Interval x) { return upward::sqrt(x); });
}
Interval abs(const Interval& a) noexcept {
  return upward_unary(a, [](Interval x) { return upward::abs(x); });
}
Interval max(const Interval& a, const Interval& b) noexcept {
  return upward_binary(a, b, [](Interval x, Interval y) { return upward::max(x, y); });
}
Interval min(const Interval& a, const Interval& b) noexcept {
  return upward_binary(a, b, [](Interval x, Interval y) { return upward::min(x, y); });
}

Interval distance(std::span<const Interval> p, std::span<const Interval> q) noexcept {
  const RoundingScope scope(RoundingScope::Mode::upward);
  Interval s = Interval::raw(0.0, 0.0);
  const std::size_t n = p.size() < q.size() ? p.size() : q.size();
  for (std::size_t i = 0; i < n; ++i)
    s = upward::add(s, upward::sqr(upward::sub(pin(p[i]), pin(q[i]))));
  return pin(upward::sqrt(s));
}

double mid(const Interval& a) noexcept {
  if (a.is_empty()) return std::numeric_limits<double>::quiet_NaN();
  const RoundingScope scope(RoundingScope::Mode::nearest);
  const double lo = upward::fence(a.lo), hi = upward::fence(a.hi);
  if (lo == -kInf) return hi == kInf ? 0.0 : -std::numeric_limits<double>::max();
  if (hi == kInf) return std::numeric_limits<double>::max();
  if (lo == hi) return lo;
  const double d = hi - lo;
  double m = std::isfinite(d) ? lo + 0.5 * d : 0.5 * lo + 0.5 * hi;
  if (m < lo) m = lo;  // subnormal halving can step outside
  if (m > hi) m = hi;
  return upward::fence(m);
}

double width(const Interval& a) noexcept {
  if (a.is_empty()) return 0.0;
  const RoundingScope scope(RoundingScope::Mode::upward);
  return upward::fence(upward::fence(a.hi) - upward::fence(a.lo));
}

Interval cos_degrees(const Interval& degrees) noexcept {
  return trig_degrees(degrees, Trig::cos);
}
Interval sin_degrees(const Interval& degrees) noexcept {
  return trig_degrees(degrees, Trig::sin);
}

std::string to_string(const Interval& a) {
  if (a.is_empty()) return "[]";
  char buf[64];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g]", a.lo, a.hi);
  return buf;
}
std::ostream& operator<<(std::ostream& os, const Interval& a) {
  return os << to_string(a);
}

}  // namespace cedar

#if defined(CEDAR_SABOTAGE_HOOKS)  // the mutant library only (core/sabotage_interval.hpp)
#include <cfenv>

#include "core/sabotage.hpp"

std::uint32_t cedar::detail::sabotage_upward_mxcsr() noexcept {
  switch (active_mutation()) {
    case Mutation::rounding_nearest:
      return 0u;
    case Mutation::rounding_down:
      return 0x2000u;
    default:
      return 0x4000u;
  }
}
int cedar::detail::sabotage_upward_fe() noexcept {
  switch (active_mutation()) {
    case Mutation::rounding_nearest:
      return FE_TONEAREST;
    case Mutation::rounding_down:
      return FE_DOWNWARD;
    default:
      return FE_UPWARD;
  }
}
#endif
