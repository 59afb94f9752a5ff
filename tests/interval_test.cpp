// SPEC §1 (seed §2.5–§2.6, eq 2.36, Alg 1–4): the interval-arithmetic test suite.
//
// What is proved here, case by case, against an independent oracle (MPFI / MPFR at 200 bits):
//
// * Containment: for every operation, our [lo, hi] contains MPFI-200's enclosure of the exact
//   result, compared exactly (mpfr_cmp_d). Public operations (interval.hpp) and the inline
//   kernels of detail/interval_upward.hpp (called inside a RoundingScope(upward)).
// * The documented extras: exact operations are exact, + − × ÷ sqr are the tightest directed
//   roundings, empty in ⇒ empty out, mid is a member close to the centre, width ≥ exact width,
//   the predicates answer exactly.
// * Information monotonicity (eq 2.36): x' ⊆ x, y' ⊆ y ⇒ f(x', y') ⊆ f(x, y).
// * Rounding-mode independence: the containment passes again with the caller in FE_DOWNWARD,
//   FE_UPWARD, FE_TOWARDZERO and with flush-to-zero + denormals-are-zero, and every call must
//   give the caller's floating-point state back bit for bit (fegetround and MXCSR).
// * Hand-written unit tests of the special cases documented in interval.hpp.
//
// Case counts: cedar::test::cases(10⁵, 10⁶) per operation (10⁶ under CEDAR_TEST_FULL=1);
// CEDAR_INTERVAL_TEST_CASES=<n> overrides both (the sabotage run in tests/CMakeLists.txt uses it).
// Every failure names the operation, the inputs (%.17g and hex), our result, the reference and
// the seed; after the first few detailed reports only a per-kind count is printed.
//
// The same file is also built against the mutant library (interval_test_mutant; docs/testing.md):
// under CEDAR_SABOTAGE=rounding_nearest (RoundingScope keeps round-to-nearest) or rounding_down
// the containment tests must report "containment violated", which shows that the oracle bites.

#include <gtest/gtest.h>
#include <mpfi.h>
#include <mpfr.h>

#include <array>
#include <bit>
#include <cfenv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "cedar/detail/interval_upward.hpp"
#include "cedar/interval.hpp"
#include "support/test_support.hpp"

namespace {

using cedar::Interval;
namespace upward = cedar::upward;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMax = std::numeric_limits<double>::max();
constexpr double kMinNormal = std::numeric_limits<double>::min();
constexpr double kDenormMin = std::numeric_limits<double>::denorm_min();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The oracle's working precision.
constexpr mpfr_prec_t kPrec = 200;
/// Enough bits to hold the exact sum or difference of any two doubles (2⁻¹⁰⁷⁴ … 2¹⁰²⁴).
constexpr mpfr_prec_t kExactPrec = 2200;
/// The divisor pieces used for division by an interval containing 0 (see ref_div).
constexpr long kEpsExp = -1100;

/// The number of random cases per operation.
std::size_t n_cases() {
  if (const char* s = std::getenv("CEDAR_INTERVAL_TEST_CASES")) {
    return static_cast<std::size_t>(std::strtoull(s, nullptr, 10));
  }
  return cedar::test::cases(100000, 1000000);
}

constexpr std::uint64_t salt_of(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

// ---- MPFR / MPFI plumbing -------------------------------------------------------------------

/// The MPFR exponent range is widened to its maximum once (ε = 2⁻¹¹⁰⁰, DBL_MAX², subnormal²
/// must all be ordinary MPFR numbers), and MPFR's constant caches are freed at the end.
class MpfrEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    mpfr_set_emin(mpfr_get_emin_min());
    mpfr_set_emax(mpfr_get_emax_max());
  }
  void TearDown() override { mpfr_free_cache(); }
};
[[maybe_unused]] ::testing::Environment* const kMpfrEnvironment =
    ::testing::AddGlobalTestEnvironment(new MpfrEnvironment);

class Mpfr {
 public:
  explicit Mpfr(mpfr_prec_t p = kPrec) { mpfr_init2(v_, p); }
  ~Mpfr() { mpfr_clear(v_); }
  Mpfr(const Mpfr&) = delete;
  Mpfr& operator=(const Mpfr&) = delete;
  mpfr_ptr get() { return v_; }
  mpfr_srcptr get() const { return v_; }

 private:
  mpfr_t v_;
};

class Mpfi {
 public:
  explicit Mpfi(mpfr_prec_t p = kPrec) { mpfi_init2(v_, p); }
  ~Mpfi() { mpfi_clear(v_); }
  Mpfi(const Mpfi&) = delete;
  Mpfi& operator=(const Mpfi&) = delete;
  mpfi_ptr get() { return v_; }
  mpfi_srcptr get() const { return v_; }
  mpfr_ptr left() { return &v_->left; }
  mpfr_ptr right() { return &v_->right; }
  mpfr_srcptr left() const { return &v_->left; }
  mpfr_srcptr right() const { return &v_->right; }

 private:
  mpfi_t v_;
};

/// A reference result: MPFI's enclosure of the exact set, or "the exact set is empty".
///
/// Empty sets never reach MPFI. Our empty interval is lo > hi (canonically [+∞, −∞]); MPFI has
/// its own conventions (an "empty" interval is left > right, and many functions return NaN
/// endpoints for invalid input), and handing it our [+∞, −∞] would be read as an interval with
/// infinite endpoints. So the reference decides emptiness itself, exactly (empty operand, sqrt of
/// an interval below 0, division by {0}, disjoint intersection), and the check then demands an
/// empty result: empty in ⇒ empty out.
struct Ref {
  bool empty = false;
  Mpfi iv;
};

/// The emptiness test of the reference side (independent of the library's is_empty): the
/// inputs come from the normalising constructor, so they are never NaN.
bool empty_set(const Interval& a) {
  return !(a.lo <= a.hi);
}

void to_mpfi(Mpfi& m, const Interval& a) {
  mpfi_interv_d(m.get(), a.lo, a.hi);
}

/// Scratch variables of the reference computations (allocated once).
struct Scratch {
  Mpfi a, b, c, t, u;
  Mpfi pi, deg, rad, p0, p1;
  Mpfr x{kExactPrec}, y{kExactPrec}, q{kExactPrec}, w{kExactPrec}, c360{kExactPrec};
  Scratch() {
    mpfr_const_pi(pi.left(), MPFR_RNDD);  // π ∈ [RD(π), RU(π)] at 200 bits
    mpfr_const_pi(pi.right(), MPFR_RNDU);
    mpfr_set_ui(c360.get(), 360, MPFR_RNDN);
  }
};
Scratch& scratch() {
  static Scratch s;
  return s;
}

// ---- formatting -----------------------------------------------------------------------------

std::string fmt(double x) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.17g (%a)", x, x);
  return buf;
}
std::string fmt(const Interval& a) {
  return "[" + fmt(a.lo) + ", " + fmt(a.hi) + "]" + (empty_set(a) ? " (empty)" : "");
}
std::string fmt(mpfr_srcptr x) {
  char buf[256];
  mpfr_snprintf(buf, sizeof buf, "%.25Rg (%Ra)", x, x);
  return buf;
}
std::string fmt(const Ref& r) {
  if (r.empty) return "the empty set";
  return "[" + fmt(r.iv.left()) + ", " + fmt(r.iv.right()) + "] (MPFI, 200 bits)";
}

// ---- floating-point state (rounding-mode independence) --------------------------------------

#if defined(__x86_64__) || defined(__i386__)
constexpr bool kHaveMxcsr = true;
std::uint32_t read_csr() {
  std::uint32_t c;
  asm volatile("stmxcsr %0" : "=m"(c) : : "memory");
  return c;
}
void write_csr(std::uint32_t c) {
  asm volatile("ldmxcsr %0" : : "m"(c) : "memory");
}
#else
constexpr bool kHaveMxcsr = false;
std::uint32_t read_csr() {
  return 0;
}
void write_csr(std::uint32_t) {}
#endif
constexpr std::uint32_t kFtz = 0x8000u;  // MXCSR bit 15: flush to zero
constexpr std::uint32_t kDaz = 0x0040u;  // MXCSR bit 6: denormals are zero
// Sticky flags set before every call in the mode passes (precision and underflow): the library
// must give them back unchanged, neither cleared nor with new flags added.
constexpr std::uint32_t kSticky = 0x0030u;

/// The caller's floating-point environment of a mode pass.
struct FpMode {
  const char* name;
  int round;
  bool ftz_daz;
};
const FpMode* g_mode = nullptr;  // null: the default environment

struct StateLog {
  std::size_t calls = 0, bad = 0;
  std::string first;
};
StateLog g_state;

template <class F>
[[gnu::noinline]] auto call_noinline(F& f) {
  return f();  // not inlined: nothing of f can be computed before the caller's mode is set
}

/// Every call of the library under test goes through lib(). In a mode pass it sets the caller
/// environment of g_mode, calls f, records whether f gave the state back exactly, and restores
/// the default environment before anything else (the oracle, gtest) runs.
template <class F>
auto lib(F f) {
  if (g_mode == nullptr) return f();
  const std::uint32_t saved = read_csr();
  std::fesetround(g_mode->round);
  write_csr(read_csr() | kSticky | (g_mode->ftz_daz ? kFtz | kDaz : 0u));
  const int round_before = std::fegetround();
  const std::uint32_t csr_before = read_csr();
  auto r = call_noinline(f);
  const std::uint32_t csr_after = read_csr();
  const int round_after = std::fegetround();
  write_csr(saved);
  std::fesetround(FE_TONEAREST);
  ++g_state.calls;
  if (round_after != round_before || csr_after != csr_before) {
    if (g_state.bad++ == 0) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "fegetround %d -> %d, MXCSR 0x%08x -> 0x%08x", round_before,
                    round_after, static_cast<unsigned>(csr_before),
                    static_cast<unsigned>(csr_after));
      g_state.first = buf;
    }
  }
  return r;
}

// ---- the inline kernels: the usage pattern of the shape interpreter --------------------------

/// A value barrier that is also ordered with respect to the rounding-mode switches (a volatile
/// asm is never reordered across another volatile asm, such as RoundingScope's ldmxcsr).
double fence(double x) {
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

/// Passes the bounds through value barriers, so that nothing is computed with them before the
/// rounding mode changes (inputs) or after it is restored (results).
Interval pin(Interval a) {
  return Interval::raw(fence(a.lo), fence(a.hi));
}

/// Runs f (which must pin its inputs) inside a RoundingScope(upward) and pins its result.
template <class F>
Interval in_upward(F f) {
  const cedar::RoundingScope scope(cedar::RoundingScope::Mode::upward);
  return pin(f());
}

// ---- input generation -----------------------------------------------------------------------

const std::vector<double>& special_values() {
  static const std::vector<double> v = [] {
    std::vector<double> s = {0.0,
                             kInf,
                             kDenormMin,
                             2 * kDenormMin,
                             3 * kDenormMin,
                             kMinNormal,
                             kMinNormal / 3,
                             kMinNormal - kDenormMin,  // the largest subnormal
                             kMinNormal + kDenormMin,
                             kMax,
                             std::nextafter(kMax, 0.0),
                             1.0,
                             std::nextafter(1.0, 2.0),
                             std::nextafter(1.0, 0.0),
                             2.0,
                             0.5,
                             3.0,
                             1.5,
                             0.1,
                             0.2,
                             0.3,
                             1.0 / 3,
                             2.0 / 3,
                             0x1p-53,
                             0x1p-52,
                             0x1p-54,
                             0x1.8p-53,
                             0x1.0000001p0 /* 1 + 2^-28 */,
                             0x1.0000004p0,
                             1 + 0x1p-26,
                             0x1p511,
                             0x1p512,
                             0x1p-511,
                             0x1p-537,
                             0x1p-538,
                             0x1p-1022,
                             0x1p-1023,
                             0x1p1023,
                             0x1p-1074,
                             1.3407807929942596e154 /* sqrt(DBL_MAX) */,
                             1.4916681462400413e-154 /* sqrt(DBL_MIN) */,
                             4.0,
                             9.0,
                             2.25,
                             6.25,
                             1e300,
                             1e-300,
                             1e308,
                             1e-320,
                             1e15,
                             1e16,
                             0x1p53,
                             0x1p52,
                             90.0,
                             180.0,
                             270.0,
                             360.0,
                             45.0,
                             30.0,
                             60.0,
                             3.141592653589793,
                             1e-5,
                             7.0,
                             10.0};
    const std::size_t n = s.size();
    for (std::size_t i = 0; i < n; ++i) s.push_back(-s[i]);
    return s;
  }();
  return v;
}

class Gen {
 public:
  explicit Gen(std::uint64_t salt) : rng_(cedar::test::rng_for(salt)) {}

  /// Picks the shared base exponent of the next case: operands of one case are correlated so
  /// that exact results and exact ties (e.g. 1 + 2⁻⁵³) come up often.
  void next_case() {
    const int k = int_in(0, 99);
    if (k < 40) {
      base_ = 0;
    } else if (k < 55) {
      base_ = int_in(-1100, -990);  // underflow, subnormals
    } else if (k < 70) {
      base_ = int_in(960, 1030);  // overflow
    } else {
      base_ = int_in(-1074, 1023);
    }
  }

  std::uint64_t u64() { return rng_(); }
  int int_in(int lo, int hi) {
    return lo + static_cast<int>(rng_() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool chance(int percent) { return int_in(0, 99) < percent; }
  double unit() { return static_cast<double>(rng_() >> 11) * 0x1p-53; }  // [0, 1)
  double sign(double x) { return chance(50) ? -x : x; }

  /// A double (never NaN; ±∞ sometimes), a mix of every kind of adversarial value.
  double value() {
    const int k = int_in(0, 99);
    if (k < 20) {  // any bit pattern: uniform over all exponents, subnormals included
      for (;;) {
        const double x = std::bit_cast<double>(u64());
        if (x == x) return x;
      }
    }
    if (k < 40) {
      const auto& s = special_values();
      return s[rng_() % s.size()];
    }
    if (k < 70) {  // small mantissa m·2^e: exact products, sums and quotients, exact ties
      const int bits = int_in(1, 12);
      const std::uint64_t m = (u64() & ((1ull << bits) - 1)) | (1ull << (bits - 1)) | 1ull;
      return sign(std::ldexp(static_cast<double>(m), base_ + int_in(-60, 60) - bits));
    }
    if (k < 85) {  // 2^e·(1 ± k·2⁻⁵²), 2^e·(1 + k·2⁻²⁶): neighbours of powers of two
      const double kk = static_cast<double>(int_in(0, 8));
      const int form = int_in(0, 2);
      const double m =
          form == 0 ? 1.0 + kk * 0x1p-52 : (form == 1 ? 1.0 - kk * 0x1p-53 : 1.0 + kk * 0x1p-26);
      return sign(std::ldexp(m, base_ + int_in(-3, 3)));
    }
    if (k < 93) return unit() * 20.0 - 10.0;  // ordinary values
    return static_cast<double>(int_in(-20, 20));
  }

  /// An interval of every shape: points, general, straddling 0, half-lines, the whole line,
  /// empty, a few ulps wide, with a (signed) zero bound, from special values.
  Interval interval() {
    const int k = int_in(0, 99);
    if (k < 10) {
      const double x = value();
      return Interval(x, x);
    }
    if (k < 40) return sorted(value(), value());
    if (k < 50) return Interval(-std::fabs(value()), std::fabs(value()));
    if (k < 55) return Interval(-kInf, value());
    if (k < 60) return Interval(value(), kInf);
    if (k < 62) return Interval::whole();
    if (k < 65) return chance(50) ? Interval::empty() : Interval(2.0, 1.0);
    if (k < 75) {
      double lo = value();
      double hi = lo;
      for (int i = int_in(1, 3); i > 0; --i) hi = std::nextafter(hi, kInf);
      return Interval(lo, hi);
    }
    if (k < 85) {
      const double z = chance(50) ? 0.0 : -0.0;
      const double x = std::fabs(value());
      return chance(50) ? Interval(z, x) : Interval(-x, z);
    }
    const auto& s = special_values();
    return sorted(s[rng_() % s.size()], s[rng_() % s.size()]);
  }

  /// A divisor: often containing 0 in every way it can.
  Interval divisor() {
    if (!chance(40)) return interval();
    const double x = std::fabs(value()), y = std::fabs(value());
    switch (int_in(0, 6)) {
      case 0:
        return Interval(0.0, x);
      case 1:
        return Interval(-x, 0.0);
      case 2:
        return Interval(-0.0, x);
      case 3:
        return Interval(-x, -0.0);
      case 4:
        return Interval(0.0, 0.0);
      case 5:
        return Interval(-0.0, chance(50) ? 0.0 : -0.0);
      default:
        return Interval(-x, y);
    }
  }

  /// An angle in degrees: multiples of 90°, 45°, 30°, …, huge, tiny, near multiples of 90°.
  double angle() {
    const int k = int_in(0, 99);
    if (k < 30) {
      static constexpr double kSteps[] = {90.0, 45.0, 30.0, 15.0, 60.0, 180.0, 360.0, 120.0};
      return kSteps[rng_() % 8] * static_cast<double>(int_in(-2000, 2000));
    }
    if (k < 40) {
      switch (int_in(0, 3)) {
        case 0:
          return sign(1e300);
        case 1:
          return sign(kMax);
        case 2:
          return sign(std::ldexp(1.0 + unit(), int_in(53, 1023)));
        default:
          return sign(90.0 * std::ldexp(1.0, int_in(0, 1015)));
      }
    }
    if (k < 50) {
      static constexpr double kTiny[] = {kDenormMin, kMinNormal, kMinNormal / 3, 0x1p-60, 1e-300};
      return sign(kTiny[rng_() % 5]);
    }
    if (k < 75) return unit() * 1440.0 - 720.0;
    if (k < 85) {
      double a = 90.0 * static_cast<double>(int_in(-40, 40));
      for (int i = int_in(1, 3); i > 0; --i) a = std::nextafter(a, chance(50) ? kInf : -kInf);
      return a;
    }
    return value();
  }

  Interval angle_interval() {
    const int k = int_in(0, 99);
    if (k < 40) {
      const double a = angle();
      return Interval(a, a);
    }
    if (k < 65) {
      static constexpr double kWidths[] = {1e-12, 1e-3, 1.0, 45.0, 90.0, 200.0, 359.0, 361.0};
      const double a = chance(50) ? angle() : unit() * 1440.0 - 720.0;
      return sorted(a, a + unit() * kWidths[rng_() % 8]);
    }
    if (k < 80) {
      const double a = 90.0 * static_cast<double>(int_in(-12, 12));
      return sorted(a, 90.0 * static_cast<double>(int_in(-12, 12)));
    }
    if (k < 85) return chance(50) ? Interval(angle(), kInf) : Interval(-kInf, angle());
    if (k < 88) return Interval::whole();
    if (k < 91) return Interval::empty();
    const double a = angle();
    return Interval(a, std::nextafter(a, kInf));
  }

  /// A random member (or infinite bound) of a non-empty x.
  double member(const Interval& x) {
    const int k = int_in(0, 99);
    if (k < 15) return x.lo;
    if (k < 30) return x.hi;
    double v;
    if (k < 65 && std::isfinite(x.lo) && std::isfinite(x.hi)) {
      v = x.lo + unit() * (x.hi - x.lo);
      if (!std::isfinite(v)) v = 0.5 * x.lo + 0.5 * x.hi;
    } else {
      v = value();
    }
    return v < x.lo ? x.lo : (v > x.hi ? x.hi : v);
  }

  /// A random x' ⊆ x (sometimes x itself, a point, or empty).
  Interval subset(const Interval& x) {
    if (empty_set(x) || chance(8)) return Interval::empty();
    if (chance(12)) return x;
    if (chance(15)) {
      const double m = member(x);
      return Interval(m, m);
    }
    return sorted(member(x), member(x));
  }

 private:
  static Interval sorted(double a, double b) { return a <= b ? Interval(a, b) : Interval(b, a); }

  std::mt19937_64 rng_;
  int base_ = 0;
};

// ---- the checker --------------------------------------------------------------------------

enum class Want { contain, tight, exact };

class Checker {
 public:
  explicit Checker(std::string op) : op_(std::move(op)) {
    if (g_mode != nullptr) op_ += std::string(" [caller mode ") + g_mode->name + "]";
  }
  void count_case() { ++cases_; }

  void fail(const std::string& kind, const std::string& detail) {
    ++kinds_[kind];
    if (reported_ < kMaxReports) {
      ++reported_;
      ADD_FAILURE() << kind << ": " << op_ << "\n" << detail << "\n  " << cedar::test::seed_note();
    }
  }

  /// Our interval result against the reference enclosure of the exact set.
  template <class D>
  void interval(const Interval& ours, const Ref& ref, D&& describe, Want want = Want::contain) {
    auto detail = [&] { return describe() + "\n  ours = " + fmt(ours) + "\n  ref  = " + fmt(ref); };
    if (std::isnan(ours.lo) || std::isnan(ours.hi)) {
      return fail("containment violated", "(NaN bound)\n" + detail());
    }
    const bool ours_empty = !(ours.lo <= ours.hi);
    if (!ours_empty && (ours.lo == kInf || ours.hi == -kInf)) {
      return fail("containment violated", "(infinite bound on the wrong side)\n" + detail());
    }
    if (ref.empty) {
      if (!ours_empty) fail("expected the empty interval", detail());
      return;
    }
    if (ours_empty || mpfr_cmp_d(ref.iv.left(), ours.lo) < 0 ||
        mpfr_cmp_d(ref.iv.right(), ours.hi) > 0) {
      return fail("containment violated", detail());
    }
    if (want == Want::exact &&
        (mpfr_cmp_d(ref.iv.left(), ours.lo) != 0 || mpfr_cmp_d(ref.iv.right(), ours.hi) != 0)) {
      fail("not exact", detail());
    }
    // RD₅₃(RD₂₀₀(x)) = RD₅₃(x): a double ≤ x is representable at 200 bits, so it is ≤ RD₂₀₀(x).
    if (want == Want::tight && (ours.lo != mpfr_get_d(ref.iv.left(), MPFR_RNDD) ||
                                ours.hi != mpfr_get_d(ref.iv.right(), MPFR_RNDU))) {
      fail("not tightly rounded", detail());
    }
  }

  void finish() {
    for (const auto& [kind, n] : kinds_) {
      ADD_FAILURE() << kind << ": " << op_ << ": " << n << " of " << cases_ << " cases ("
                    << cedar::test::seed_note() << ")";
    }
  }

 private:
  static constexpr int kMaxReports = 5;
  std::string op_;
  std::size_t cases_ = 0;
  int reported_ = 0;
  std::map<std::string, std::size_t> kinds_;
};

using CheckFn = void (*)(Gen&, Checker&);

void run_check(const char* op, CheckFn fn, std::size_t n, std::uint64_t extra_salt = 0) {
  SCOPED_TRACE(cedar::test::seed_note());
  Gen g(salt_of(op) ^ extra_salt);
  Checker chk(op);
  for (std::size_t i = 0; i < n; ++i) {
    g.next_case();
    chk.count_case();
    fn(g, chk);
  }
  chk.finish();
}

std::string describe1(const Interval& a) {
  return "  a    = " + fmt(a);
}
std::string describe2(const Interval& a, const Interval& b) {
  return "  a    = " + fmt(a) + "\n  b    = " + fmt(b);
}

// ---- reference computations -----------------------------------------------------------------

template <class MpfiOp>
void ref_binary(Ref& r, const Interval& a, const Interval& b, MpfiOp op) {
  r.empty = empty_set(a) || empty_set(b);
  if (r.empty) return;
  auto& s = scratch();
  to_mpfi(s.a, a);
  to_mpfi(s.b, b);
  op(r.iv.get(), s.a.get(), s.b.get());
}
template <class MpfiOp>
void ref_unary(Ref& r, const Interval& a, MpfiOp op) {
  r.empty = empty_set(a);
  if (r.empty) return;
  auto& s = scratch();
  to_mpfi(s.a, a);
  op(r.iv.get(), s.a.get());
}

/// Division. MPFI is not asked about divisors containing 0: for a divisor with 0 inside it
/// returns the whole line, which is no reference for our documented, tighter results (the tight
/// half-line or the whole line, the empty set for b = {0} since no real quotient exists, and {0}
/// for a = {0}: MPFI's [−∞, ∞] for 0 / [−1, 1] would flag our exact {0} as a violation).
///
/// For 0 ∈ b = [c, d], b ≠ {0}, the reference is the hull of MPFI on the pieces [c, −ε] (if
/// c < 0) and [ε, d] (if d > 0), ε = 2⁻¹¹⁰⁰, widened to ±∞ on each side where the exact
/// quotient set Q = {x/y : x ∈ a, y ∈ b, y ≠ 0} is unbounded. Soundness: the pieces are subsets
/// of b \ {0}, so MPFI's enclosures of a/piece are enclosures of subsets Q_ε ⊆ Q; a result that
/// misses the reference misses a point of Q_ε ⊆ Q (up to MPFI's 2⁻²⁰⁰-relative outward
/// rounding, far below a double's ulp), i.e. violates containment. Conversely it tests almost
/// all of Q: every finite bound of Q is attained at an endpoint c or d and so is a bound of Q_ε
/// as well; the divisors left out, 0 < |y| < ε, only push quotients towards ±∞ (|x/y| > |x|·2¹¹⁰⁰,
/// beyond DBL_MAX unless |x| < 2⁻⁷⁶), and where Q is unbounded the reference is set to ±∞ by the
/// exact sign rule: sup Q = +∞ iff (a has a positive member and d > 0) or (a has a negative
/// member and c < 0); inf Q = −∞ iff (positive member and c < 0) or (negative member and d > 0).
/// The unboundedness rule matters only for numerators below 2⁻⁷⁶; above, the pieces already
/// force an infinite bound.
void ref_div(Ref& r, const Interval& a, const Interval& b) {
  r.empty = empty_set(a) || empty_set(b);
  if (r.empty) return;
  if (!(b.lo <= 0.0 && 0.0 <= b.hi)) return ref_binary(r, a, b, mpfi_div);
  if (b.lo == 0.0 && b.hi == 0.0) {
    r.empty = true;  // b = {0}: no real quotient
    return;
  }
  auto& s = scratch();
  to_mpfi(s.a, a);
  bool any = false;
  if (b.lo < 0.0) {
    mpfr_set_d(s.b.left(), b.lo, MPFR_RNDD);
    mpfr_set_si_2exp(s.b.right(), -1, kEpsExp, MPFR_RNDU);
    mpfi_div(r.iv.get(), s.a.get(), s.b.get());
    any = true;
  }
  if (b.hi > 0.0) {
    mpfr_set_si_2exp(s.b.left(), 1, kEpsExp, MPFR_RNDD);
    mpfr_set_d(s.b.right(), b.hi, MPFR_RNDU);
    if (any) {
      mpfi_div(s.t.get(), s.a.get(), s.b.get());
      mpfi_union(r.iv.get(), r.iv.get(), s.t.get());
    } else {
      mpfi_div(r.iv.get(), s.a.get(), s.b.get());
    }
  }
  const bool pos = a.hi > 0.0, neg = a.lo < 0.0;
  if ((pos && b.hi > 0.0) || (neg && b.lo < 0.0)) mpfr_set_inf(r.iv.right(), 1);
  if ((pos && b.lo < 0.0) || (neg && b.hi > 0.0)) mpfr_set_inf(r.iv.left(), -1);
}

/// sqrt is of the non-negative part: MPFI (like IEEE) gives NaN for negative members, so the
/// argument is intersected with [0, ∞] first; an entirely negative argument gives the empty set.
void ref_sqrt(Ref& r, const Interval& a) {
  r.empty = empty_set(a) || a.hi < 0.0;
  if (r.empty) return;
  auto& s = scratch();
  mpfi_interv_d(s.a.get(), a.lo > 0.0 ? a.lo : 0.0, a.hi);
  mpfi_sqrt(r.iv.get(), s.a.get());
}

/// max / min are monotone in each argument, so the exact range is bound by bound.
void ref_maxmin(Ref& r, const Interval& a, const Interval& b, bool is_max) {
  r.empty = empty_set(a) || empty_set(b);
  if (r.empty) return;
  auto& s = scratch();
  to_mpfi(s.a, a);
  to_mpfi(s.b, b);
  auto f = is_max ? mpfr_max : mpfr_min;
  f(r.iv.left(), s.a.left(), s.b.left(), MPFR_RNDD);
  f(r.iv.right(), s.a.right(), s.b.right(), MPFR_RNDU);
}

/// sqrt(Σ sqr(p_i − q_i)): every variable occurs once, so MPFI's evaluation is the exact range
/// (outward rounded at 200 bits). q == nullptr gives the norm of p.
void ref_distance(Ref& r, const Interval* p, const Interval* q, int n) {
  auto& s = scratch();
  r.empty = false;
  for (int i = 0; i < n; ++i) r.empty = r.empty || empty_set(p[i]) || (q && empty_set(q[i]));
  if (r.empty) return;
  mpfi_set_si(s.c.get(), 0);
  for (int i = 0; i < n; ++i) {
    to_mpfi(s.a, p[i]);
    if (q != nullptr) {
      to_mpfi(s.b, q[i]);
      mpfi_sub(s.t.get(), s.a.get(), s.b.get());
    } else {
      mpfi_set(s.t.get(), s.a.get());
    }
    mpfi_sqr(s.t.get(), s.t.get());
    mpfi_add(s.c.get(), s.c.get(), s.t.get());
  }
  mpfi_sqrt(r.iv.get(), s.c.get());
}

enum class Trig { cos, sin };

/// cos / sin of the exact angle t degrees. The reduction t mod 360 is exact (MPFR's fmod); at an
/// exact multiple of 90° the value is the exact 0 or ±1 (MPFI with an enclosure of π would give
/// an interval around it that the exactly-right [0, 0] does not contain); otherwise MPFI
/// evaluates cos(r·[π]/180) with [π] = [RD(π), RU(π)] from mpfr_const_pi.
void ref_trig_point(mpfi_ptr out, double t, Trig which) {
  auto& s = scratch();
  mpfr_set_d(s.x.get(), t, MPFR_RNDN);
  mpfr_fmod(s.y.get(), s.x.get(), s.c360.get(), MPFR_RNDN);  // exact, |r| < 360
  mpfr_div_ui(s.q.get(), s.y.get(), 90, MPFR_RNDN);
  if (mpfr_integer_p(s.q.get())) {
    const long k = ((mpfr_get_si(s.q.get(), MPFR_RNDN) % 4) + 4) % 4;
    static constexpr long kCos[] = {1, 0, -1, 0}, kSin[] = {0, 1, 0, -1};
    mpfi_set_si(out, which == Trig::cos ? kCos[k] : kSin[k]);
    return;
  }
  mpfi_set_fr(s.deg.get(), s.y.get());  // exact: t mod 360 has at most 53 significant bits
  mpfi_mul(s.rad.get(), s.deg.get(), s.pi.get());
  mpfi_div_ui(s.rad.get(), s.rad.get(), 180);
  if (which == Trig::cos) {
    mpfi_cos(out, s.rad.get());
  } else {
    mpfi_sin(out, s.rad.get());
  }
}

/// Is φ + 360k ∈ [a, b] for some integer k? Exact: a − φ and φ + 360k are computed at 2200 bits
/// without rounding, and (a − φ)/360 rounded to 2200 bits cannot cross an integer (a non-integer
/// quotient is ≥ 2⁻¹⁰⁷⁴/360 from one, relative distance ≥ 2⁻²¹⁰⁰).
bool attains(double a, double b, long phi) {
  auto& s = scratch();
  mpfr_set_d(s.x.get(), a, MPFR_RNDN);
  mpfr_sub_si(s.x.get(), s.x.get(), phi, MPFR_RNDN);
  mpfr_div_ui(s.q.get(), s.x.get(), 360, MPFR_RNDN);
  mpfr_ceil(s.q.get(), s.q.get());
  mpfr_mul_ui(s.q.get(), s.q.get(), 360, MPFR_RNDN);
  mpfr_add_si(s.q.get(), s.q.get(), phi, MPFR_RNDN);
  return mpfr_cmp_d(s.q.get(), b) <= 0;
}

/// The range of cos / sin over an angle interval [a, b] (degrees). Width ≥ 360° or an infinite
/// bound: [−1, 1] (every value is attained). Otherwise the hull of the values at a and b, with
/// the maximum 1 (cos: 0°, sin: 90°, mod 360) and the minimum −1 (cos: 180°, sin: 270°) added
/// when such an angle lies in [a, b]: between consecutive extrema the function is monotone, so
/// this is the exact range, enclosed by the point references.
void ref_trig(Ref& r, const Interval& deg, Trig which) {
  r.empty = empty_set(deg);
  if (r.empty) return;
  auto& s = scratch();
  bool full = !std::isfinite(deg.lo) || !std::isfinite(deg.hi);
  if (!full) {
    mpfr_set_d(s.x.get(), deg.hi, MPFR_RNDN);
    mpfr_sub_d(s.w.get(), s.x.get(), deg.lo, MPFR_RNDN);  // exact
    full = mpfr_cmp_ui(s.w.get(), 360) >= 0;
  }
  if (full) {
    mpfi_interv_si(r.iv.get(), -1, 1);
    return;
  }
  ref_trig_point(s.p0.get(), deg.lo, which);
  ref_trig_point(s.p1.get(), deg.hi, which);
  mpfi_union(r.iv.get(), s.p0.get(), s.p1.get());
  if (deg.lo == deg.hi) return;
  if (attains(deg.lo, deg.hi, which == Trig::cos ? 0 : 90)) mpfr_set_si(r.iv.right(), 1, MPFR_RNDU);
  if (attains(deg.lo, deg.hi, which == Trig::cos ? 180 : 270)) {
    mpfr_set_si(r.iv.left(), -1, MPFR_RNDD);
  }
}

// ---- the containment checks of the public operations -----------------------------------------

Ref& ref_scratch() {
  static Ref r;
  return r;
}

void check_add(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.interval();
  const bool compound = g.chance(10);
  const Interval r = lib([&] {
    if (!compound) return a + b;
    Interval x = a;
    return x += b;
  });
  ref_binary(ref_scratch(), a, b, mpfi_add);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::tight);
}
void check_sub(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.interval();
  const bool compound = g.chance(10);
  const Interval r = lib([&] {
    if (!compound) return a - b;
    Interval x = a;
    return x -= b;
  });
  ref_binary(ref_scratch(), a, b, mpfi_sub);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::tight);
}
void check_mul(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.interval();
  const bool compound = g.chance(10);
  const Interval r = lib([&] {
    if (!compound) return a * b;
    Interval x = a;
    return x *= b;
  });
  ref_binary(ref_scratch(), a, b, mpfi_mul);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::tight);
}
/// The documented special results of division, checked exactly on top of containment.
void check_div_special(Checker& c, const Interval& a, const Interval& b, const Interval& r) {
  if (empty_set(a) || empty_set(b) || !(b.lo <= 0.0 && 0.0 <= b.hi)) return;
  const bool b_zero = b.lo == 0.0 && b.hi == 0.0;
  const bool a_zero = a.lo == 0.0 && a.hi == 0.0;
  if (!b_zero && a_zero && !(r.lo == 0.0 && r.hi == 0.0)) {
    c.fail("0 / b must be {0}", describe2(a, b) + "\n  ours = " + fmt(r));
  }
}
void check_div(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.divisor();
  const bool compound = g.chance(10);
  const Interval r = lib([&] {
    if (!compound) return a / b;
    Interval x = a;
    return x /= b;
  });
  ref_div(ref_scratch(), a, b);
  const bool zero_in_b = b.lo <= 0.0 && 0.0 <= b.hi;
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, zero_in_b ? Want::contain : Want::tight);
  check_div_special(c, a, b, r);
}
void check_neg(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const Interval r = lib([&] { return -a; });
  ref_unary(ref_scratch(), a, mpfi_neg);
  c.interval(
      r, ref_scratch(), [&] { return describe1(a); }, Want::exact);
  const Interval p = lib([&] { return +a; });
  if (!cedar::same_set(p, a)) c.fail("unary + changed the interval", describe1(a));
}
void check_sqr(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const Interval r = lib([&] { return cedar::sqr(a); });
  ref_unary(ref_scratch(), a, mpfi_sqr);
  c.interval(
      r, ref_scratch(), [&] { return describe1(a); }, Want::tight);
}
void check_sqrt(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const Interval r = lib([&] { return cedar::sqrt(a); });
  ref_sqrt(ref_scratch(), a);
  c.interval(r, ref_scratch(), [&] { return describe1(a); });
}
void check_abs(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const Interval r = lib([&] { return cedar::abs(a); });
  ref_unary(ref_scratch(), a, mpfi_abs);
  c.interval(
      r, ref_scratch(), [&] { return describe1(a); }, Want::exact);
}
void check_max(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.interval();
  const Interval r = lib([&] { return cedar::max(a, b); });
  ref_maxmin(ref_scratch(), a, b, true);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::exact);
}
void check_min(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.interval();
  const Interval r = lib([&] { return cedar::min(a, b); });
  ref_maxmin(ref_scratch(), a, b, false);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::exact);
}
void gen_points(Gen& g, std::array<Interval, 3>& p, std::array<Interval, 3>& q, int n) {
  for (int i = 0; i < n; ++i) {
    p[static_cast<std::size_t>(i)] = g.chance(2) ? Interval::empty() : g.interval();
    q[static_cast<std::size_t>(i)] = g.chance(30) ? p[static_cast<std::size_t>(i)] : g.interval();
  }
  // Mostly non-empty coordinates, or the result would almost always be empty.
  for (int i = 0; i < n; ++i) {
    auto& x = p[static_cast<std::size_t>(i)];
    if (empty_set(x) && g.chance(80)) x = Interval(g.value());
    auto& y = q[static_cast<std::size_t>(i)];
    if (empty_set(y) && g.chance(80)) y = Interval(g.value());
  }
}
std::string describe_points(const std::array<Interval, 3>& p, const std::array<Interval, 3>* q,
                            int n) {
  std::string s;
  for (int i = 0; i < n; ++i) {
    s += "  p[" + std::to_string(i) + "] = " + fmt(p[static_cast<std::size_t>(i)]) + "\n";
    if (q) s += "  q[" + std::to_string(i) + "] = " + fmt((*q)[static_cast<std::size_t>(i)]) + "\n";
  }
  if (!s.empty()) s.pop_back();
  return s;
}
void check_distance(Gen& g, Checker& c) {
  const int n = g.chance(50) ? 2 : 3;
  std::array<Interval, 3> p, q;
  gen_points(g, p, q, n);
  const auto sn = static_cast<std::size_t>(n);
  const Interval r = lib([&] {
    return cedar::distance(std::span<const Interval>(p.data(), sn),
                           std::span<const Interval>(q.data(), sn));
  });
  ref_distance(ref_scratch(), p.data(), q.data(), n);
  c.interval(r, ref_scratch(), [&] { return describe_points(p, &q, n); });
}
void check_hull(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.chance(20) ? g.subset(a) : g.interval();
  const Interval r = lib([&] { return cedar::hull(a, b); });
  Ref& ref = ref_scratch();
  ref.empty = empty_set(a) && empty_set(b);
  if (!ref.empty) {
    auto& s = scratch();
    if (empty_set(a) || empty_set(b)) {
      to_mpfi(ref.iv, empty_set(a) ? b : a);
    } else {
      to_mpfi(s.a, a);
      to_mpfi(s.b, b);
      mpfi_union(ref.iv.get(), s.a.get(), s.b.get());
    }
  }
  c.interval(
      r, ref, [&] { return describe2(a, b); }, Want::exact);
}
void check_intersect(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.chance(20) ? g.subset(a) : g.interval();
  const Interval r = lib([&] { return cedar::intersect(a, b); });
  Ref& ref = ref_scratch();
  ref.empty = empty_set(a) || empty_set(b);
  if (!ref.empty) {
    auto& s = scratch();
    to_mpfi(s.a, a);
    to_mpfi(s.b, b);
    mpfi_intersect(ref.iv.get(), s.a.get(), s.b.get());
    ref.empty = mpfi_is_empty(ref.iv.get());
  }
  c.interval(
      r, ref, [&] { return describe2(a, b); }, Want::exact);
}
void check_mid(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const double m = lib([&] { return cedar::mid(a); });
  const auto detail = [&] { return describe1(a) + "\n  mid  = " + fmt(m); };
  if (empty_set(a)) {
    if (!std::isnan(m)) c.fail("mid of the empty interval must be NaN", detail());
    return;
  }
  if (!(a.lo <= m && m <= a.hi) || !std::isfinite(m)) {
    return c.fail("mid is not a member", detail());
  }
  if (a.lo == -kInf || a.hi == kInf) {
    const double want = a.lo == -kInf ? (a.hi == kInf ? 0.0 : -kMax) : kMax;
    if (m != want) c.fail("mid of a half-infinite interval not as documented", detail());
    return;
  }
  // |m − (lo + hi)/2| ≤ 2⁻⁵²·max(|lo|, |hi|) + 2⁻¹⁰⁷⁴ (round-to-nearest steps), exactly.
  auto& s = scratch();
  mpfr_set_d(s.x.get(), a.lo, MPFR_RNDN);
  mpfr_add_d(s.x.get(), s.x.get(), a.hi, MPFR_RNDN);  // exact at 2200 bits
  mpfr_div_2ui(s.x.get(), s.x.get(), 1, MPFR_RNDN);
  mpfr_sub_d(s.x.get(), s.x.get(), m, MPFR_RNDN);
  mpfr_abs(s.x.get(), s.x.get(), MPFR_RNDN);
  const double big = std::fmax(std::fabs(a.lo), std::fabs(a.hi));
  mpfr_set_d(s.w.get(), big, MPFR_RNDN);
  mpfr_mul_2si(s.w.get(), s.w.get(), -52, MPFR_RNDN);
  mpfr_add_d(s.w.get(), s.w.get(), kDenormMin, MPFR_RNDN);
  if (mpfr_cmp(s.x.get(), s.w.get()) > 0) c.fail("mid is not close to the centre", detail());
}
void check_width(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const double w = lib([&] { return cedar::width(a); });
  const auto detail = [&] { return describe1(a) + "\n  width = " + fmt(w); };
  if (empty_set(a)) {
    if (w != 0.0) c.fail("width of the empty interval must be 0", detail());
    return;
  }
  auto& s = scratch();
  Mpfr& exact = s.w;  // hi − lo, exact at 2200 bits (∞ for an infinite bound)
  mpfr_set_d(exact.get(), a.hi, MPFR_RNDN);
  mpfr_sub_d(exact.get(), exact.get(), a.lo, MPFR_RNDN);
  if (std::isnan(w) || mpfr_cmp_d(exact.get(), w) > 0) {
    c.fail("containment violated",
           "(width below the exact width " + fmt(exact.get()) + ")\n" + detail());
  }
}
/// contains (point and interval), overlaps, certainly_positive / _negative, same_set, against
/// exact MPFR comparisons.
void check_predicates(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const int k = g.int_in(0, 9);
  const Interval b = k < 3 ? g.subset(a) : (k < 4 ? a : g.interval());
  double v = g.chance(50) && !empty_set(a) ? g.member(a) : g.value();
  if (!std::isfinite(v)) v = 0.0;  // contains(a, x) is about reals
  auto& s = scratch();
  const bool ae = empty_set(a), be = empty_set(b);
  if (!ae) to_mpfi(s.a, a);
  if (!be) to_mpfi(s.b, b);
  mpfr_set_d(s.x.get(), v, MPFR_RNDN);
  bool want_overlap = false;
  if (!ae && !be) {
    mpfi_intersect(s.t.get(), s.a.get(), s.b.get());
    want_overlap = !mpfi_is_empty(s.t.get());
  }
  struct Row {
    const char* name;
    bool ours, want;
  };
  const Row rows[] = {
      {"contains(a, v)", lib([&] { return cedar::contains(a, v); }),
       !ae && mpfr_cmp_d(s.x.get(), a.lo) >= 0 && mpfr_cmp_d(s.x.get(), a.hi) <= 0},
      {"contains(a, b)", lib([&] { return cedar::contains(a, b); }),
       be || (!ae && mpfi_is_inside(s.b.get(), s.a.get()) > 0)},
      {"overlaps(a, b)", lib([&] { return cedar::overlaps(a, b); }), want_overlap},
      // Vacuously true for the empty interval (no member violates it).
      {"certainly_positive(a)", lib([&] { return cedar::certainly_positive(a); }),
       ae || mpfr_sgn(s.a.left()) > 0},
      {"certainly_negative(a)", lib([&] { return cedar::certainly_negative(a); }),
       ae || mpfr_sgn(s.a.right()) < 0},
      {"same_set(a, b)", lib([&] { return cedar::same_set(a, b); }),
       (ae && be) || (!ae && !be && mpfr_equal_p(s.a.left(), s.b.left()) &&
                      mpfr_equal_p(s.a.right(), s.b.right()))},
  };
  for (const Row& row : rows) {
    if (row.ours != row.want) {
      c.fail(
          std::string("wrong predicate ") + row.name,
          describe2(a, b) + "\n  v    = " + fmt(v) + "\n  ours = " + (row.ours ? "true" : "false"));
    }
  }
}
template <Trig which>
void check_trig(Gen& g, Checker& c) {
  const Interval a = g.angle_interval();
  const Interval r =
      lib([&] { return which == Trig::cos ? cedar::cos_degrees(a) : cedar::sin_degrees(a); });
  ref_trig(ref_scratch(), a, which);
  c.interval(r, ref_scratch(), [&] { return "  degrees = " + fmt(a); });
  if (!empty_set(r) && (r.lo < -1.0 || r.hi > 1.0)) {
    c.fail("cos/sin bound outside [-1, 1]", "  degrees = " + fmt(a) + "\n  ours = " + fmt(r));
  }
}

// ---- the containment checks of the inline kernels --------------------------------------------

/// A finite double for the (Interval, double) overloads (a real number, never ±∞).
double finite_value(Gen& g) {
  const double x = g.value();
  return std::isfinite(x) ? x : 1.0;
}

void check_up_add(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const bool scalar = g.chance(25);
  const double d = finite_value(g);
  const Interval b = scalar ? Interval(d) : g.interval();
  const Interval r = lib([&] {
    return in_upward(
        [&] { return scalar ? upward::add(pin(a), fence(d)) : upward::add(pin(a), pin(b)); });
  });
  ref_binary(ref_scratch(), a, b, mpfi_add);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::tight);
}
void check_up_sub(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const bool scalar = g.chance(25);
  const double d = finite_value(g);
  const Interval b = scalar ? Interval(d) : g.interval();
  const Interval r = lib([&] {
    return in_upward(
        [&] { return scalar ? upward::sub(pin(a), fence(d)) : upward::sub(pin(a), pin(b)); });
  });
  ref_binary(ref_scratch(), a, b, mpfi_sub);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::tight);
}
void check_up_mul(Gen& g, Checker& c) {
  const Interval a = g.interval(), b = g.interval();
  const Interval r = lib([&] { return in_upward([&] { return upward::mul(pin(a), pin(b)); }); });
  ref_binary(ref_scratch(), a, b, mpfi_mul);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::tight);
}
void check_up_div(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const bool scalar = g.chance(25);
  const double d = finite_value(g);
  const Interval b = scalar ? Interval(d) : g.divisor();
  const Interval r = lib([&] {
    return in_upward(
        [&] { return scalar ? upward::div(pin(a), fence(d)) : upward::div(pin(a), pin(b)); });
  });
  ref_div(ref_scratch(), a, b);
  const bool zero_in_b = b.lo <= 0.0 && 0.0 <= b.hi;
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, zero_in_b ? Want::contain : Want::tight);
  check_div_special(c, a, b, r);
}
void check_up_sqr(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const Interval r = lib([&] { return in_upward([&] { return upward::sqr(pin(a)); }); });
  ref_unary(ref_scratch(), a, mpfi_sqr);
  c.interval(
      r, ref_scratch(), [&] { return describe1(a); }, Want::tight);
}
void check_up_sqrt(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const Interval r = lib([&] { return in_upward([&] { return upward::sqrt(pin(a)); }); });
  ref_sqrt(ref_scratch(), a);
  c.interval(r, ref_scratch(), [&] { return describe1(a); });
}
void check_up_abs(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const Interval r = lib([&] { return in_upward([&] { return upward::abs(pin(a)); }); });
  ref_unary(ref_scratch(), a, mpfi_abs);
  c.interval(
      r, ref_scratch(), [&] { return describe1(a); }, Want::exact);
}
void check_up_max(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const bool zero = g.chance(20);  // max0, the clamp of Alg 6
  const Interval b = zero ? Interval(0.0) : g.interval();
  const Interval r = lib([&] {
    return in_upward([&] { return zero ? upward::max0(pin(a)) : upward::max(pin(a), pin(b)); });
  });
  ref_maxmin(ref_scratch(), a, b, true);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::exact);
}
void check_up_min(Gen& g, Checker& c) {
  const Interval a = g.interval();
  const bool zero = g.chance(20);
  const Interval b = zero ? Interval(0.0) : g.interval();
  const Interval r = lib([&] {
    return in_upward([&] { return zero ? upward::min0(pin(a)) : upward::min(pin(a), pin(b)); });
  });
  ref_maxmin(ref_scratch(), a, b, false);
  c.interval(
      r, ref_scratch(), [&] { return describe2(a, b); }, Want::exact);
}
void check_up_distance(Gen& g, Checker& c) {
  const int n = g.int_in(1, 3);
  std::array<Interval, 3> p, q;
  gen_points(g, p, q, n);
  const Interval r = lib([&] {
    return in_upward([&] {
      std::array<Interval, 3> pp, qq;
      for (std::size_t i = 0; i < 3; ++i) pp[i] = pin(p[i]), qq[i] = pin(q[i]);
      return upward::distance(pp, qq, n);
    });
  });
  ref_distance(ref_scratch(), p.data(), q.data(), n);
  c.interval(r, ref_scratch(), [&] { return describe_points(p, &q, n); });
}
void check_up_norm(Gen& g, Checker& c) {
  const int n = g.int_in(1, 3);
  std::array<Interval, 3> p, q;
  gen_points(g, p, q, n);
  const Interval r = lib([&] {
    return in_upward([&] {
      std::array<Interval, 3> pp;
      for (std::size_t i = 0; i < 3; ++i) pp[i] = pin(p[i]);
      return upward::norm(pp, n);
    });
  });
  ref_distance(ref_scratch(), p.data(), nullptr, n);
  c.interval(r, ref_scratch(), [&] { return describe_points(p, nullptr, n); });
}

struct NamedCheck {
  const char* name;
  CheckFn fn;
  /// A constexpr function inlined into the caller (no RoundingScope of its own).
  bool inline_exact = false;
};
const NamedCheck kChecks[] = {
    {"operator+", check_add},
    {"operator-", check_sub},
    {"operator*", check_mul},
    {"operator/", check_div},
    {"unary -", check_neg, true},
    {"sqr", check_sqr},
    {"sqrt", check_sqrt},
    {"abs", check_abs},
    {"max", check_max},
    {"min", check_min},
    {"distance", check_distance},
    {"hull", check_hull, true},
    {"intersect", check_intersect, true},
    {"mid", check_mid},
    {"width", check_width},
    {"predicates", check_predicates, true},
    {"cos_degrees", check_trig<Trig::cos>},
    {"sin_degrees", check_trig<Trig::sin>},
    {"upward::add", check_up_add},
    {"upward::sub", check_up_sub},
    {"upward::mul", check_up_mul},
    {"upward::div", check_up_div},
    {"upward::sqr", check_up_sqr},
    {"upward::sqrt", check_up_sqrt},
    {"upward::abs", check_up_abs},
    {"upward::max", check_up_max},
    {"upward::min", check_up_min},
    {"upward::distance", check_up_distance},
    {"upward::norm", check_up_norm},
};

void run_named(const char* name) {
  for (const NamedCheck& nc : kChecks) {
    if (std::string_view(nc.name) == name) return run_check(nc.name, nc.fn, n_cases());
  }
  FAIL() << "no check named " << name;
}

// ---- containment: one test per operation -----------------------------------------------------

TEST(IntervalContainment, Add) {
  run_named("operator+");
}
TEST(IntervalContainment, Sub) {
  run_named("operator-");
}
TEST(IntervalContainment, Mul) {
  run_named("operator*");
}
TEST(IntervalContainment, Div) {
  run_named("operator/");
}
TEST(IntervalContainment, Neg) {
  run_named("unary -");
}
TEST(IntervalContainment, Sqr) {
  run_named("sqr");
}
TEST(IntervalContainment, Sqrt) {
  run_named("sqrt");
}
TEST(IntervalContainment, Abs) {
  run_named("abs");
}
TEST(IntervalContainment, Max) {
  run_named("max");
}
TEST(IntervalContainment, Min) {
  run_named("min");
}
TEST(IntervalContainment, Distance) {
  run_named("distance");
}
TEST(IntervalContainment, Hull) {
  run_named("hull");
}
TEST(IntervalContainment, Intersect) {
  run_named("intersect");
}
TEST(IntervalContainment, Mid) {
  run_named("mid");
}
TEST(IntervalContainment, Width) {
  run_named("width");
}
TEST(IntervalContainment, Predicates) {
  run_named("predicates");
}
TEST(IntervalContainment, CosDegrees) {
  run_named("cos_degrees");
}
TEST(IntervalContainment, SinDegrees) {
  run_named("sin_degrees");
}
TEST(IntervalContainment, UpwardAdd) {
  run_named("upward::add");
}
TEST(IntervalContainment, UpwardSub) {
  run_named("upward::sub");
}
TEST(IntervalContainment, UpwardMul) {
  run_named("upward::mul");
}
TEST(IntervalContainment, UpwardDiv) {
  run_named("upward::div");
}
TEST(IntervalContainment, UpwardSqr) {
  run_named("upward::sqr");
}
TEST(IntervalContainment, UpwardSqrt) {
  run_named("upward::sqrt");
}
TEST(IntervalContainment, UpwardAbs) {
  run_named("upward::abs");
}
TEST(IntervalContainment, UpwardMax) {
  run_named("upward::max");
}
TEST(IntervalContainment, UpwardMin) {
  run_named("upward::min");
}
TEST(IntervalContainment, UpwardDistance) {
  run_named("upward::distance");
}
TEST(IntervalContainment, UpwardNorm) {
  run_named("upward::norm");
}

// ---- rounding-mode independence ---------------------------------------------------------------

enum class Which { all, out_of_line, inline_exact };

/// The checks again (a tenth of the cases each), with the caller in the given environment. MPFI
/// itself does not use the hardware rounding mode, but lib() restores round-to-nearest and
/// clears FTZ/DAZ before the oracle or gtest run anyway.
void run_in_mode(const FpMode& mode, Which which) {
  if (mode.ftz_daz && !kHaveMxcsr) GTEST_SKIP() << "no MXCSR on this target";
  SCOPED_TRACE(std::string("caller mode ") + mode.name);
  g_mode = &mode;
  g_state = StateLog{};
  const std::size_t n = n_cases() / 10 + 1;
  for (const NamedCheck& nc : kChecks) {
    if (which == Which::out_of_line && nc.inline_exact) continue;
    if (which == Which::inline_exact && !nc.inline_exact) continue;
    run_check(nc.name, nc.fn, n, salt_of(mode.name));
  }
  g_mode = nullptr;
  EXPECT_EQ(g_state.bad, 0u) << "floating-point state not restored in " << g_state.bad << " of "
                             << g_state.calls << " calls; first: " << g_state.first << " ("
                             << cedar::test::seed_note() << ")";
  EXPECT_GT(g_state.calls, 0u);
}

constexpr FpMode kDownward{"FE_DOWNWARD", FE_DOWNWARD, false};
constexpr FpMode kUpward{"FE_UPWARD", FE_UPWARD, false};
constexpr FpMode kTowardZero{"FE_TOWARDZERO", FE_TOWARDZERO, false};
constexpr FpMode kFtzDaz{"FE_TONEAREST+FTZ+DAZ", FE_TONEAREST, true};
constexpr FpMode kDownwardFtzDaz{"FE_DOWNWARD+FTZ+DAZ", FE_DOWNWARD, true};
constexpr FpMode kUpwardFtzDaz{"FE_UPWARD+FTZ+DAZ", FE_UPWARD, true};

TEST(IntervalRoundingModes, Downward) {
  run_in_mode(kDownward, Which::all);
}
TEST(IntervalRoundingModes, Upward) {
  run_in_mode(kUpward, Which::all);
}
TEST(IntervalRoundingModes, TowardZero) {
  run_in_mode(kTowardZero, Which::all);
}
TEST(IntervalRoundingModes, FlushToZeroDenormalsAreZero) {
  run_in_mode(kFtzDaz, Which::out_of_line);
}
TEST(IntervalRoundingModes, DownwardFlushToZero) {
  run_in_mode(kDownwardFtzDaz, Which::out_of_line);
}
TEST(IntervalRoundingModes, UpwardFlushToZero) {
  run_in_mode(kUpwardFtzDaz, Which::out_of_line);
}
/// The constexpr exact operations of interval.hpp (hull, intersect, contains, overlaps,
/// certainly_*, same_set, negation) under FTZ + DAZ. They are inlined into the caller and open no
/// RoundingScope, so with denormals-are-zero their comparisons (and minsd/maxsd) read subnormal
/// bounds as 0: hull([-1.7e-317, 5], [1.5, 5]) = [-0, 5] misses -1.7e-317. interval.hpp promises
/// that its free functions do not depend on -ffast-math elsewhere in the program; this test keeps
/// that promise checked separately from the out-of-line operations above.
TEST(IntervalRoundingModes, InlineExactOpsUnderFtzDaz) {
  for (const FpMode* m : {&kFtzDaz, &kDownwardFtzDaz, &kUpwardFtzDaz}) {
    run_in_mode(*m, Which::inline_exact);
  }
}

// ---- information monotonicity (SPEC §1, seed eq 2.36) -----------------------------------------

/// inner ⊆ outer as sets, independent of the library (NaN bounds are reported separately).
bool subset_of(const Interval& inner, const Interval& outer) {
  if (!(inner.lo <= inner.hi)) return true;
  if (!(outer.lo <= outer.hi)) return false;
  return outer.lo <= inner.lo && inner.hi <= outer.hi;
}
bool has_nan(const Interval& a) {
  return std::isnan(a.lo) || std::isnan(a.hi);
}

struct UnaryOp {
  const char* name;
  Interval (*f)(const Interval&);
  Interval (Gen::*gen)();
};
struct BinaryOp {
  const char* name;
  Interval (*f)(const Interval&, const Interval&);
  Interval (Gen::*gen_b)();
};

const UnaryOp kUnaryOps[] = {
    {"unary -", [](const Interval& a) { return -a; }, &Gen::interval},
    {"sqr", [](const Interval& a) { return cedar::sqr(a); }, &Gen::interval},
    {"sqrt", [](const Interval& a) { return cedar::sqrt(a); }, &Gen::interval},
    {"abs", [](const Interval& a) { return cedar::abs(a); }, &Gen::interval},
    {"cos_degrees", [](const Interval& a) { return cedar::cos_degrees(a); }, &Gen::angle_interval},
    {"sin_degrees", [](const Interval& a) { return cedar::sin_degrees(a); }, &Gen::angle_interval},
    {"upward::sqr",
     [](const Interval& a) { return in_upward([&] { return upward::sqr(pin(a)); }); },
     &Gen::interval},
    {"upward::sqrt",
     [](const Interval& a) { return in_upward([&] { return upward::sqrt(pin(a)); }); },
     &Gen::interval},
    {"upward::abs",
     [](const Interval& a) { return in_upward([&] { return upward::abs(pin(a)); }); },
     &Gen::interval},
};
const BinaryOp kBinaryOps[] = {
    {"operator+", [](const Interval& a, const Interval& b) { return a + b; }, &Gen::interval},
    {"operator-", [](const Interval& a, const Interval& b) { return a - b; }, &Gen::interval},
    {"operator*", [](const Interval& a, const Interval& b) { return a * b; }, &Gen::interval},
    {"operator/", [](const Interval& a, const Interval& b) { return a / b; }, &Gen::divisor},
    {"max", [](const Interval& a, const Interval& b) { return cedar::max(a, b); }, &Gen::interval},
    {"min", [](const Interval& a, const Interval& b) { return cedar::min(a, b); }, &Gen::interval},
    {"hull", [](const Interval& a, const Interval& b) { return cedar::hull(a, b); },
     &Gen::interval},
    {"intersect", [](const Interval& a, const Interval& b) { return cedar::intersect(a, b); },
     &Gen::interval},
    {"upward::add",
     [](const Interval& a, const Interval& b) {
       return in_upward([&] { return upward::add(pin(a), pin(b)); });
     },
     &Gen::interval},
    {"upward::sub",
     [](const Interval& a, const Interval& b) {
       return in_upward([&] { return upward::sub(pin(a), pin(b)); });
     },
     &Gen::interval},
    {"upward::mul",
     [](const Interval& a, const Interval& b) {
       return in_upward([&] { return upward::mul(pin(a), pin(b)); });
     },
     &Gen::interval},
    {"upward::div",
     [](const Interval& a, const Interval& b) {
       return in_upward([&] { return upward::div(pin(a), pin(b)); });
     },
     &Gen::divisor},
    {"upward::max",
     [](const Interval& a, const Interval& b) {
       return in_upward([&] { return upward::max(pin(a), pin(b)); });
     },
     &Gen::interval},
    {"upward::min",
     [](const Interval& a, const Interval& b) {
       return in_upward([&] { return upward::min(pin(a), pin(b)); });
     },
     &Gen::interval},
};

void mono_fail(Checker& c, const std::string& detail) {
  c.fail("monotonicity violated", detail);
}

TEST(IntervalMonotonicity, UnaryOps) {
  SCOPED_TRACE(cedar::test::seed_note());
  for (const UnaryOp& op : kUnaryOps) {
    Gen g(salt_of(op.name) ^ 0x6d6f6e6fu);
    Checker c(op.name);
    for (std::size_t i = 0, n = n_cases(); i < n; ++i) {
      g.next_case();
      c.count_case();
      const Interval x = (g.*op.gen)();
      const Interval xs = g.subset(x);
      const Interval f = op.f(x), fs = op.f(xs);
      if (has_nan(f) || has_nan(fs) || !subset_of(fs, f)) {
        mono_fail(c, "  x    = " + fmt(x) + "\n  x'   = " + fmt(xs) + "\n  f(x) = " + fmt(f) +
                         "\n  f(x')= " + fmt(fs));
      }
    }
    c.finish();
  }
}

TEST(IntervalMonotonicity, BinaryOps) {
  SCOPED_TRACE(cedar::test::seed_note());
  for (const BinaryOp& op : kBinaryOps) {
    Gen g(salt_of(op.name) ^ 0x6d6f6e6fu);
    Checker c(op.name);
    for (std::size_t i = 0, n = n_cases(); i < n; ++i) {
      g.next_case();
      c.count_case();
      const Interval x = g.interval(), y = (g.*op.gen_b)();
      const Interval xs = g.subset(x), ys = g.chance(80) ? g.subset(y) : y;
      const Interval f = op.f(x, y), fs = op.f(xs, ys);
      if (has_nan(f) || has_nan(fs) || !subset_of(fs, f)) {
        mono_fail(c, "  x       = " + fmt(x) + "\n  y       = " + fmt(y) +
                         "\n  x'      = " + fmt(xs) + "\n  y'      = " + fmt(ys) +
                         "\n  f(x, y) = " + fmt(f) + "\n  f(x',y')= " + fmt(fs));
      }
    }
    c.finish();
  }
}

TEST(IntervalMonotonicity, Distance) {
  SCOPED_TRACE(cedar::test::seed_note());
  for (const char* name : {"distance", "upward::distance", "upward::norm"}) {
    const std::string_view nm = name;
    Gen g(salt_of(name) ^ 0x6d6f6e6fu);
    Checker c(name);
    for (std::size_t i = 0, n = n_cases(); i < n; ++i) {
      g.next_case();
      c.count_case();
      const int dim = g.int_in(2, 3);
      std::array<Interval, 3> p, q, ps, qs;
      gen_points(g, p, q, dim);
      for (std::size_t k = 0; k < 3; ++k) {
        ps[k] = g.chance(70) ? g.subset(p[k]) : p[k];
        qs[k] = g.chance(70) ? g.subset(q[k]) : q[k];
      }
      const auto eval = [&](const std::array<Interval, 3>& u, const std::array<Interval, 3>& v) {
        const auto sn = static_cast<std::size_t>(dim);
        if (nm == "distance") {
          return cedar::distance(std::span<const Interval>(u.data(), sn),
                                 std::span<const Interval>(v.data(), sn));
        }
        return in_upward([&] {
          std::array<Interval, 3> uu, vv;
          for (std::size_t k = 0; k < 3; ++k) uu[k] = pin(u[k]), vv[k] = pin(v[k]);
          return nm == "upward::norm" ? upward::norm(uu, dim) : upward::distance(uu, vv, dim);
        });
      };
      const Interval f = eval(p, q), fs = eval(ps, qs);
      if (has_nan(f) || has_nan(fs) || !subset_of(fs, f)) {
        mono_fail(c, describe_points(p, &q, dim) + "\n  subsets:\n" +
                         describe_points(ps, &qs, dim) + "\n  f    = " + fmt(f) +
                         "\n  f'   = " + fmt(fs));
      }
    }
    c.finish();
  }
}

TEST(IntervalMonotonicity, MidWidthAndPredicates) {
  SCOPED_TRACE(cedar::test::seed_note());
  Gen g(salt_of("mid/width/predicates") ^ 0x6d6f6e6fu);
  Checker c("mid, width, contains, overlaps, certainly_*");
  for (std::size_t i = 0, n = n_cases(); i < n; ++i) {
    g.next_case();
    c.count_case();
    const Interval x = g.interval(), y = g.interval();
    const Interval xs = g.subset(x), ys = g.subset(y);
    double v = g.chance(50) && !empty_set(xs) ? g.member(xs) : g.value();
    if (!std::isfinite(v)) v = 0.0;
    const auto detail = [&] {
      return "  x  = " + fmt(x) + "\n  x' = " + fmt(xs) + "\n  y  = " + fmt(y) +
             "\n  y' = " + fmt(ys) + "\n  v  = " + fmt(v);
    };
    if (!empty_set(xs)) {
      const double m = cedar::mid(xs);
      if (!(x.lo <= m && m <= x.hi)) mono_fail(c, "mid(x') ∉ x\n" + detail());
    }
    if (!(cedar::width(xs) <= cedar::width(x))) mono_fail(c, "width(x') > width(x)\n" + detail());
    if (cedar::contains(xs, v) && !cedar::contains(x, v)) {
      mono_fail(c, "contains(x', v) but not contains(x, v)\n" + detail());
    }
    if (cedar::contains(xs, ys) && !cedar::contains(x, ys)) {
      mono_fail(c, "contains(x', y') but not contains(x, y')\n" + detail());
    }
    if (cedar::contains(y, x) && !cedar::contains(y, xs)) {
      mono_fail(c, "contains(y, x) but not contains(y, x')\n" + detail());
    }
    if (cedar::overlaps(xs, ys) && !cedar::overlaps(x, y)) {
      mono_fail(c, "overlaps(x', y') but not overlaps(x, y)\n" + detail());
    }
    if (cedar::certainly_positive(x) && !cedar::certainly_positive(xs)) {
      mono_fail(c, "certainly_positive(x) but not certainly_positive(x')\n" + detail());
    }
    if (cedar::certainly_negative(x) && !cedar::certainly_negative(xs)) {
      mono_fail(c, "certainly_negative(x) but not certainly_negative(x')\n" + detail());
    }
  }
  c.finish();
}

// ---- hand-written unit tests of the documented special cases ----------------------------------

bool bits_equal(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

#define EXPECT_SAME(actual, lo_, hi_)                                                              \
  do {                                                                                             \
    const Interval got_ = (actual);                                                                \
    EXPECT_TRUE(got_.lo == (lo_) && got_.hi == (hi_))                                              \
        << #actual << " = " << fmt(got_) << ", expected [" << fmt(lo_) << ", " << fmt(hi_) << "]"; \
  } while (0)
#define EXPECT_EMPTY(actual)                                                                \
  do {                                                                                      \
    const Interval got_ = (actual);                                                         \
    EXPECT_TRUE(got_.is_empty() && !(got_.lo <= got_.hi)) << #actual << " = " << fmt(got_); \
  } while (0)

TEST(IntervalUnit, ConstructionAndNormalisation) {
  EXPECT_SAME(Interval(), 0.0, 0.0);
  EXPECT_SAME(Interval(2.5), 2.5, 2.5);
  EXPECT_SAME(Interval(kNaN), -kInf, kInf);  // nothing is known about a NaN
  EXPECT_EMPTY(Interval(kInf));              // ±∞ is not a real number
  EXPECT_EMPTY(Interval(-kInf));
  EXPECT_SAME(Interval(kNaN, 1.0), -kInf, 1.0);
  EXPECT_SAME(Interval(1.0, kNaN), 1.0, kInf);
  EXPECT_SAME(Interval(kNaN, kNaN), -kInf, kInf);
  EXPECT_SAME(Interval(-kInf, kInf), -kInf, kInf);
  EXPECT_SAME(Interval(1.0, kInf), 1.0, kInf);
  // Empty intervals are canonical: [+∞, −∞].
  for (const Interval e : {Interval(2.0, 1.0), Interval(kInf, kInf), Interval(-kInf, -kInf),
                           Interval(kInf, 5.0), Interval(kNaN, -kInf), Interval(kInf, kNaN)}) {
    EXPECT_TRUE(e.lo == kInf && e.hi == -kInf) << fmt(e);
  }
  EXPECT_SAME(Interval::empty(), kInf, -kInf);
  EXPECT_SAME(Interval::whole(), -kInf, kInf);
  EXPECT_TRUE(Interval::empty().is_empty());
  EXPECT_FALSE(Interval::whole().is_empty());
  EXPECT_TRUE(Interval(3.0).is_point());
  EXPECT_FALSE(Interval(3.0, 4.0).is_point());
  const Interval r = Interval::raw(5.0, 1.0);  // raw does not normalise
  EXPECT_TRUE(r.lo == 5.0 && r.hi == 1.0);
  EXPECT_TRUE(r.is_empty());
  constexpr Interval c(1.0, 2.0);  // usable in constant expressions
  static_assert(c.lo == 1.0 && c.hi == 2.0);
  static_assert(Interval(2.0, 1.0).is_empty());
}

TEST(IntervalUnit, ExactOperations) {
  EXPECT_SAME(-Interval(1.0, 2.0), -2.0, -1.0);
  EXPECT_SAME(-Interval(-kInf, 3.0), -3.0, kInf);
  EXPECT_EMPTY(-Interval::empty());
  EXPECT_SAME(+Interval(1.0, 2.0), 1.0, 2.0);
  EXPECT_SAME(cedar::hull(Interval(1.0, 2.0), Interval(4.0, 5.0)), 1.0, 5.0);
  EXPECT_SAME(cedar::hull(Interval::empty(), Interval(4.0, 5.0)), 4.0, 5.0);
  EXPECT_SAME(cedar::hull(Interval(4.0, 5.0), Interval::empty()), 4.0, 5.0);
  EXPECT_EMPTY(cedar::hull(Interval::empty(), Interval::empty()));
  EXPECT_SAME(cedar::intersect(Interval(1.0, 3.0), Interval(2.0, 5.0)), 2.0, 3.0);
  EXPECT_SAME(cedar::intersect(Interval(1.0, 2.0), Interval(2.0, 5.0)), 2.0, 2.0);
  EXPECT_EMPTY(cedar::intersect(Interval(1.0, 2.0), Interval(3.0, 5.0)));
  EXPECT_EMPTY(cedar::intersect(Interval::empty(), Interval::whole()));
  EXPECT_TRUE(cedar::contains(Interval(1.0, 2.0), 1.0));
  EXPECT_TRUE(cedar::contains(Interval(1.0, 2.0), 2.0));
  EXPECT_FALSE(cedar::contains(Interval(1.0, 2.0), std::nextafter(2.0, 3.0)));
  EXPECT_FALSE(cedar::contains(Interval::empty(), 0.0));
  EXPECT_TRUE(cedar::contains(Interval::whole(), kMax));
  EXPECT_TRUE(cedar::contains(Interval(1.0, 2.0), Interval::empty()));
  EXPECT_TRUE(cedar::contains(Interval::empty(), Interval::empty()));
  EXPECT_FALSE(cedar::contains(Interval::empty(), Interval(1.0)));
  EXPECT_TRUE(cedar::contains(Interval(1.0, 4.0), Interval(2.0, 3.0)));
  EXPECT_FALSE(cedar::contains(Interval(2.0, 3.0), Interval(1.0, 4.0)));
  EXPECT_TRUE(cedar::overlaps(Interval(1.0, 2.0), Interval(2.0, 3.0)));
  EXPECT_FALSE(cedar::overlaps(Interval(1.0, 2.0), Interval(2.5, 3.0)));
  EXPECT_FALSE(cedar::overlaps(Interval::empty(), Interval::whole()));
  EXPECT_TRUE(cedar::certainly_positive(Interval(kDenormMin, 1.0)));
  EXPECT_FALSE(cedar::certainly_positive(Interval(0.0, 1.0)));
  EXPECT_TRUE(cedar::certainly_negative(Interval(-1.0, -kDenormMin)));
  EXPECT_FALSE(cedar::certainly_negative(Interval(-1.0, -0.0)));
  EXPECT_TRUE(cedar::same_set(Interval(-0.0, 1.0), Interval(0.0, 1.0)));
  EXPECT_TRUE(cedar::same_set(Interval::empty(), Interval(2.0, 1.0)));
  EXPECT_FALSE(cedar::same_set(Interval(0.0, 1.0), Interval(0.0, 2.0)));
}

TEST(IntervalUnit, AddSub) {
  EXPECT_SAME(Interval(1.0, 2.0) + Interval(3.0, 4.0), 4.0, 6.0);
  EXPECT_SAME(Interval(1.0, 2.0) - Interval(3.0, 4.0), -3.0, -1.0);
  EXPECT_SAME(Interval(1.0, 2.0) - Interval(1.0, 2.0), -1.0, 1.0);  // not [0, 0]
  // 1 + 2⁻⁵³ is a tie: round-to-nearest would give 1 for both bounds.
  EXPECT_SAME(Interval(1.0) + Interval(0x1p-53), 1.0, 1.0 + 0x1p-52);
  EXPECT_SAME(Interval(0.1) + Interval(0.2), 0.3, 0.30000000000000004);  // RD, RU of 0.3000…0166
  EXPECT_SAME(Interval(kMax) + Interval(kMax), kMax, kInf);  // overflow stays finite below
  EXPECT_SAME(Interval(-kMax) - Interval(kMax), -kInf, -kMax);
  EXPECT_SAME(Interval(-kInf, 1.0) + Interval(1.0, kInf), -kInf, kInf);
  EXPECT_SAME(Interval(1.0, kInf) - Interval(1.0, kInf), -kInf, kInf);
  EXPECT_SAME(Interval(kDenormMin) + Interval(kDenormMin), 2 * kDenormMin, 2 * kDenormMin);
  EXPECT_EMPTY(Interval::empty() + Interval(1.0));
  EXPECT_EMPTY(Interval(1.0) - Interval::empty());
  Interval x(1.0, 2.0);
  x += Interval(1.0);
  EXPECT_SAME(x, 2.0, 3.0);
  x -= Interval(2.0);
  EXPECT_SAME(x, 0.0, 1.0);
  x *= Interval(-2.0);
  EXPECT_SAME(x, -2.0, 0.0);
  x /= Interval(4.0);
  EXPECT_SAME(x, -0.5, 0.0);
}

TEST(IntervalUnit, Mul) {
  EXPECT_SAME(Interval(0.0) * Interval(1.0, kInf), 0.0, 0.0);  // 0·∞ does not occur
  EXPECT_SAME(Interval(1.0, kInf) * Interval(0.0), 0.0, 0.0);
  EXPECT_SAME(Interval(0.0, kInf) * Interval(0.0), 0.0, 0.0);
  EXPECT_SAME(Interval::whole() * Interval(0.0), 0.0, 0.0);
  EXPECT_SAME(Interval(1.0, 2.0) * Interval(3.0, 4.0), 3.0, 8.0);
  EXPECT_SAME(Interval(-1.0, 2.0) * Interval(-3.0, 4.0), -6.0, 8.0);
  EXPECT_SAME(Interval(-2.0, -1.0) * Interval(3.0, 4.0), -8.0, -3.0);
  EXPECT_SAME(Interval(0.0, kInf) * Interval(-1.0, 1.0), -kInf, kInf);
  EXPECT_SAME(Interval(1.0, kInf) * Interval(1.0, kInf), 1.0, kInf);
  EXPECT_SAME(Interval(0.0, kInf) * Interval(0.0, kInf), 0.0, kInf);
  EXPECT_SAME(Interval(kDenormMin) * Interval(0.5), 0.0, kDenormMin);  // underflow, outward
  EXPECT_SAME(Interval(kMax) * Interval(2.0), kMax, kInf);
  EXPECT_SAME(Interval(0.1) * Interval(3.0), 0.3, 0.30000000000000004);
  const Interval t = Interval(1.0 + 0x1p-52) * Interval(1.5);  // exact tie 1.5 + 1.5·2⁻⁵²
  EXPECT_SAME(t, 1.5 + 0x1p-52, 1.5 + 0x1p-51);
  EXPECT_EMPTY(Interval::empty() * Interval(0.0));
}

TEST(IntervalUnit, DivisionCases) {
  // Divisor > 0.
  EXPECT_SAME(Interval(1.0, 2.0) / Interval(2.0, 4.0), 0.25, 1.0);
  EXPECT_SAME(Interval(-2.0, -1.0) / Interval(2.0, 4.0), -1.0, -0.25);
  EXPECT_SAME(Interval(-1.0, 2.0) / Interval(2.0, 4.0), -0.5, 1.0);
  // Divisor < 0.
  EXPECT_SAME(Interval(1.0, 2.0) / Interval(-4.0, -2.0), -1.0, -0.25);
  EXPECT_SAME(Interval(-2.0, -1.0) / Interval(-4.0, -2.0), 0.25, 1.0);
  EXPECT_SAME(Interval(-1.0, 2.0) / Interval(-4.0, -2.0), -1.0, 0.5);
  // Directed rounding: 1/3 lies strictly between two adjacent doubles.
  const Interval third = Interval(1.0) / Interval(3.0);
  EXPECT_TRUE(third.lo < third.hi && std::nextafter(third.lo, 1.0) == third.hi) << fmt(third);
  // Unbounded divisors and numerators.
  EXPECT_SAME(Interval(1.0, 2.0) / Interval(1.0, kInf), 0.0, 2.0);
  EXPECT_SAME(Interval(1.0, kInf) / Interval(1.0, 2.0), 0.5, kInf);
  EXPECT_SAME(Interval(1.0, kInf) / Interval(-kInf, -1.0), -kInf, 0.0);
  // Divisor containing 0: the tight half-line, or the whole line.
  EXPECT_SAME(Interval(1.0, 2.0) / Interval(0.0, 4.0), 0.25, kInf);
  EXPECT_SAME(Interval(1.0, 2.0) / Interval(-4.0, 0.0), -kInf, -0.25);
  EXPECT_SAME(Interval(-2.0, -1.0) / Interval(0.0, 4.0), -kInf, -0.25);
  EXPECT_SAME(Interval(-2.0, -1.0) / Interval(-4.0, 0.0), 0.25, kInf);
  EXPECT_SAME(Interval(0.0, 1.0) / Interval(0.0, 1.0), 0.0, kInf);
  EXPECT_SAME(Interval(-1.0, 0.0) / Interval(0.0, 1.0), -kInf, 0.0);
  EXPECT_SAME(Interval(1.0, 2.0) / Interval(-0.0, 4.0), 0.25, kInf);  // −0 is 0
  EXPECT_SAME(Interval(1.0, 2.0) / Interval(-1.0, 1.0), -kInf, kInf);
  EXPECT_SAME(Interval(0.0, 2.0) / Interval(-1.0, 1.0), -kInf, kInf);
  EXPECT_SAME(Interval(-1.0, 1.0) / Interval(0.0, 1.0), -kInf, kInf);
  EXPECT_SAME(Interval(-1.0, 1.0) / Interval(-1.0, 1.0), -kInf, kInf);
  // Divisor {0}: no real quotient exists.
  EXPECT_EMPTY(Interval(1.0, 2.0) / Interval(0.0));
  EXPECT_EMPTY(Interval(0.0) / Interval(0.0));
  EXPECT_EMPTY(Interval::whole() / Interval(-0.0, 0.0));
  // 0 / b = {0} for b ≠ {0}.
  EXPECT_SAME(Interval(0.0) / Interval(1.0, 2.0), 0.0, 0.0);
  EXPECT_SAME(Interval(0.0) / Interval(-1.0, 1.0), 0.0, 0.0);
  EXPECT_SAME(Interval(0.0) / Interval(0.0, kInf), 0.0, 0.0);
  EXPECT_SAME(Interval(-0.0, 0.0) / Interval::whole(), 0.0, 0.0);
  EXPECT_EMPTY(Interval::empty() / Interval(1.0));
  EXPECT_EMPTY(Interval(1.0) / Interval::empty());
}

TEST(IntervalUnit, SqrSqrtAbs) {
  EXPECT_SAME(cedar::sqr(Interval(-1.0, 2.0)), 0.0, 4.0);  // never a negative lower bound
  EXPECT_SAME(cedar::sqr(Interval(-3.0, -2.0)), 4.0, 9.0);
  EXPECT_SAME(cedar::sqr(Interval(-3.0, 2.0)), 0.0, 9.0);
  EXPECT_SAME(cedar::sqr(Interval::whole()), 0.0, kInf);
  EXPECT_SAME(cedar::sqr(Interval(1.0 + 0x1p-26)), 1.0 + 0x1p-25 + 0x1p-52,
              1.0 + 0x1p-25 + 0x1p-52);  // exact square
  const Interval s = cedar::sqr(Interval(0.1));
  EXPECT_TRUE(s.lo < s.hi && std::nextafter(s.lo, 1.0) == s.hi) << fmt(s);
  EXPECT_SAME(cedar::sqr(Interval(kDenormMin)), 0.0, kDenormMin);
  EXPECT_SAME(cedar::sqr(Interval(1e200)), kMax, kInf);
  EXPECT_EMPTY(cedar::sqr(Interval::empty()));

  EXPECT_EMPTY(cedar::sqrt(Interval(-2.0, -1.0)));  // entirely below 0
  EXPECT_EMPTY(cedar::sqrt(Interval(-kInf, -kDenormMin)));
  EXPECT_SAME(cedar::sqrt(Interval(0.0, 4.0)), 0.0, 2.0);   // exactly
  EXPECT_SAME(cedar::sqrt(Interval(-1.0, 4.0)), 0.0, 2.0);  // the non-negative part
  EXPECT_SAME(cedar::sqrt(Interval(4.0, 9.0)), 2.0, 3.0);
  EXPECT_SAME(cedar::sqrt(Interval(1.0, 2.25)), 1.0, 1.5);
  EXPECT_SAME(cedar::sqrt(Interval(0.0, kInf)), 0.0, kInf);
  EXPECT_SAME(cedar::sqrt(Interval::whole()), 0.0, kInf);
  const Interval r2 = cedar::sqrt(Interval(2.0));
  EXPECT_TRUE(r2.lo < r2.hi && std::nextafter(r2.lo, 2.0) == r2.hi) << fmt(r2);
  const Interval e = cedar::sqrt(Interval(1.0 + 0x1p-25 + 0x1p-52));
  EXPECT_SAME(e, 1.0 + 0x1p-26, 1.0 + 0x1p-26);  // exact square root stays exact
  const Interval z = cedar::sqrt(Interval(-0.0));
  EXPECT_TRUE(z.lo == 0.0 && z.hi == 0.0) << fmt(z);
  EXPECT_EMPTY(cedar::sqrt(Interval::empty()));

  EXPECT_SAME(cedar::abs(Interval(-3.0, 2.0)), 0.0, 3.0);
  EXPECT_SAME(cedar::abs(Interval(-3.0, -2.0)), 2.0, 3.0);
  EXPECT_SAME(cedar::abs(Interval(2.0, 3.0)), 2.0, 3.0);
  EXPECT_SAME(cedar::abs(Interval::whole()), 0.0, kInf);
  EXPECT_SAME(cedar::abs(Interval(-kInf, -1.0)), 1.0, kInf);
  EXPECT_EMPTY(cedar::abs(Interval::empty()));
}

TEST(IntervalUnit, MaxMinDistance) {
  EXPECT_SAME(cedar::max(Interval(1.0, 5.0), Interval(2.0, 3.0)), 2.0, 5.0);
  EXPECT_SAME(cedar::min(Interval(1.0, 5.0), Interval(2.0, 3.0)), 1.0, 3.0);
  EXPECT_SAME(cedar::max(Interval(-kInf, 0.0), Interval(-1.0, kInf)), -1.0, kInf);
  EXPECT_SAME(cedar::min(Interval(-kInf, 0.0), Interval(-1.0, kInf)), -kInf, 0.0);
  EXPECT_EMPTY(cedar::max(Interval::empty(), Interval(1.0)));
  EXPECT_EMPTY(cedar::min(Interval(1.0), Interval::empty()));

  const std::array<Interval, 2> p2{Interval(0.0), Interval(0.0)}, q2{Interval(3.0), Interval(4.0)};
  EXPECT_SAME(cedar::distance(p2, q2), 5.0, 5.0);  // exact
  const std::array<Interval, 3> p3{Interval(1.0), Interval(2.0), Interval(3.0)};
  const std::array<Interval, 3> q3{Interval(3.0), Interval(5.0), Interval(9.0)};
  EXPECT_SAME(cedar::distance(p3, q3), 7.0, 7.0);  // 2² + 3² + 6² = 49
  const std::array<Interval, 2> b2{Interval(-1.0, 1.0), Interval(-1.0, 1.0)};
  EXPECT_SAME(cedar::distance(b2, p2), 0.0, 1.4142135623730951);  // RU(√2) = RN(√2)
  const std::array<Interval, 2> e2{Interval(1.0), Interval::empty()};
  EXPECT_EMPTY(cedar::distance(e2, p2));
  EXPECT_EMPTY(cedar::distance(p2, e2));
  const std::array<Interval, 2> big{Interval(kMax), Interval(kMax)};
  EXPECT_SAME(cedar::distance(big, p2), 0x1.fffffffffffffp+511, kInf);  // sqrt([DBL_MAX, ∞])
  const std::array<Interval, 2> h{Interval(1.0, kInf), Interval(0.0)};
  EXPECT_SAME(cedar::distance(h, p2), 1.0, kInf);
  EXPECT_SAME(cedar::distance(std::span<const Interval>(), std::span<const Interval>()), 0.0, 0.0);
}

TEST(IntervalUnit, MidAndWidth) {
  EXPECT_EQ(cedar::mid(Interval::whole()), 0.0);
  EXPECT_EQ(cedar::mid(Interval(-kInf, 3.0)), -kMax);
  EXPECT_EQ(cedar::mid(Interval(-kInf, -kMax)), -kMax);
  EXPECT_EQ(cedar::mid(Interval(3.0, kInf)), kMax);
  EXPECT_EQ(cedar::mid(Interval(kMax, kInf)), kMax);
  EXPECT_TRUE(std::isnan(cedar::mid(Interval::empty())));
  EXPECT_EQ(cedar::mid(Interval(1.0, 3.0)), 2.0);
  EXPECT_EQ(cedar::mid(Interval(2.5)), 2.5);
  EXPECT_EQ(cedar::mid(Interval(-kMax, kMax)), 0.0);  // hi − lo overflows
  const double md = cedar::mid(Interval(kDenormMin, 2 * kDenormMin));
  EXPECT_TRUE(md == kDenormMin || md == 2 * kDenormMin) << fmt(md);
  const double m1 = cedar::mid(Interval(1.0, std::nextafter(1.0, 2.0)));
  EXPECT_TRUE(m1 == 1.0 || m1 == std::nextafter(1.0, 2.0)) << fmt(m1);

  EXPECT_EQ(cedar::width(Interval::empty()), 0.0);
  EXPECT_EQ(cedar::width(Interval(1.0)), 0.0);
  EXPECT_EQ(cedar::width(Interval(1.0, 3.0)), 2.0);
  EXPECT_EQ(cedar::width(Interval(0.0, kInf)), kInf);
  EXPECT_EQ(cedar::width(Interval::whole()), kInf);
  EXPECT_EQ(cedar::width(Interval(-kMax, kMax)), kInf);  // rounded up
  EXPECT_EQ(cedar::width(Interval(1.0, std::nextafter(1.0, 2.0))), 0x1p-52);
  EXPECT_EQ(cedar::width(Interval(-0x1p-53, 1.0)), 1.0 + 0x1p-52);  // 1 + 2⁻⁵³ rounded up
  EXPECT_EQ(cedar::width(Interval(kDenormMin, 2 * kDenormMin)), kDenormMin);
}

TEST(IntervalUnit, TrigDegrees) {
  // Multiples of 90° are exact.
  EXPECT_SAME(cedar::cos_degrees(Interval(0.0)), 1.0, 1.0);
  EXPECT_SAME(cedar::sin_degrees(Interval(0.0)), 0.0, 0.0);
  EXPECT_SAME(cedar::cos_degrees(Interval(90.0)), 0.0, 0.0);
  EXPECT_SAME(cedar::sin_degrees(Interval(90.0)), 1.0, 1.0);
  EXPECT_SAME(cedar::cos_degrees(Interval(180.0)), -1.0, -1.0);
  EXPECT_SAME(cedar::sin_degrees(Interval(180.0)), 0.0, 0.0);
  EXPECT_SAME(cedar::cos_degrees(Interval(270.0)), 0.0, 0.0);
  EXPECT_SAME(cedar::sin_degrees(Interval(270.0)), -1.0, -1.0);
  EXPECT_SAME(cedar::cos_degrees(Interval(360.0)), 1.0, 1.0);
  EXPECT_SAME(cedar::sin_degrees(Interval(-90.0)), -1.0, -1.0);
  EXPECT_SAME(cedar::cos_degrees(Interval(-180.0)), -1.0, -1.0);
  EXPECT_SAME(cedar::sin_degrees(Interval(450.0)), 1.0, 1.0);
  EXPECT_SAME(cedar::cos_degrees(Interval(90.0 * 0x1p60)), 1.0, 1.0);
  // Other angles: narrow enclosures of the true value.
  const Interval s30 = cedar::sin_degrees(Interval(30.0));
  EXPECT_TRUE(s30.lo <= 0.5 && 0.5 <= s30.hi && s30.hi - s30.lo < 1e-14) << fmt(s30);
  const Interval c60 = cedar::cos_degrees(Interval(60.0));
  EXPECT_TRUE(c60.lo <= 0.5 && 0.5 <= c60.hi && c60.hi - c60.lo < 1e-14) << fmt(c60);
  const Interval c45 = cedar::cos_degrees(Interval(45.0));
  EXPECT_TRUE(c45.lo < c45.hi && c45.hi - c45.lo < 1e-14) << fmt(c45);
  // Interval angles.
  EXPECT_SAME(cedar::cos_degrees(Interval::whole()), -1.0, 1.0);
  EXPECT_SAME(cedar::cos_degrees(Interval(0.0, 360.0)), -1.0, 1.0);
  EXPECT_SAME(cedar::sin_degrees(Interval(5.0, kInf)), -1.0, 1.0);
  EXPECT_EMPTY(cedar::cos_degrees(Interval::empty()));
  EXPECT_EMPTY(cedar::sin_degrees(Interval::empty()));
  EXPECT_EQ(cedar::cos_degrees(Interval(-10.0, 10.0)).hi, 1.0);
  EXPECT_EQ(cedar::sin_degrees(Interval(80.0, 100.0)).hi, 1.0);
  EXPECT_EQ(cedar::cos_degrees(Interval(170.0, 190.0)).lo, -1.0);
  EXPECT_SAME(cedar::cos_degrees(Interval(90.0, 270.0)), -1.0, 0.0);
  EXPECT_SAME(cedar::sin_degrees(Interval(0.0, 180.0)), 0.0, 1.0);
  // Huge and negative angles.
  const Interval huge = cedar::sin_degrees(Interval(1e300));
  EXPECT_TRUE(huge.lo >= -1.0 && huge.hi <= 1.0 && huge.hi - huge.lo < 1e-14) << fmt(huge);
  const Interval n30 = cedar::sin_degrees(Interval(-30.0));
  EXPECT_TRUE(n30.lo <= -0.5 && -0.5 <= n30.hi) << fmt(n30);
}

/// Regression test: cos_degrees / sin_degrees did their reduction and their "t == 0" test in the
/// caller's environment, so under denormals-are-zero a subnormal angle was taken for 0° and got
/// the exact [1, 1] / [0, 0], which miss cos(2⁻¹⁰⁷⁴°) < 1 and sin(2⁻¹⁰⁷⁴°) > 0.
TEST(IntervalUnit, TrigOfSubnormalAngleUnderDaz) {
  if (!kHaveMxcsr) GTEST_SKIP() << "no MXCSR on this target";
  const std::uint32_t saved = read_csr();
  write_csr(saved | kFtz | kDaz);
  const Interval c = cedar::cos_degrees(Interval(kDenormMin));
  const Interval s = cedar::sin_degrees(Interval(kDenormMin));
  const Interval sn = cedar::sin_degrees(Interval(-kDenormMin));
  write_csr(saved);
  EXPECT_LT(c.lo, 1.0) << fmt(c);
  EXPECT_EQ(c.hi, 1.0) << fmt(c);
  EXPECT_GT(s.hi, 0.0) << fmt(s);
  EXPECT_LT(sn.lo, 0.0) << fmt(sn);
}

TEST(IntervalUnit, ToString) {
  EXPECT_EQ(cedar::to_string(Interval::empty()), "[]");
  EXPECT_EQ(cedar::to_string(Interval(1.0, 2.0)), "[1, 2]");
  EXPECT_EQ(cedar::to_string(Interval(0.1)), "[0.10000000000000001, 0.10000000000000001]");
  EXPECT_EQ(cedar::to_string(Interval::whole()), "[-inf, inf]");
  std::ostringstream os;
  os << Interval(-1.5, 3.0);
  EXPECT_EQ(os.str(), "[-1.5, 3]");
}

TEST(IntervalUnit, RoundingScopeRestoresState) {
  const int round0 = std::fegetround();
  const std::uint32_t csr0 = read_csr();
  {
    const cedar::RoundingScope up(cedar::RoundingScope::Mode::upward);
    if (kHaveMxcsr) {
      EXPECT_EQ(read_csr() & 0x6000u, 0x4000u);
    }
    {
      const cedar::RoundingScope near(cedar::RoundingScope::Mode::nearest);
      if (kHaveMxcsr) {
        EXPECT_EQ(read_csr() & 0x6000u, 0u);
      }
    }
    if (kHaveMxcsr) {
      EXPECT_EQ(read_csr() & 0x6000u, 0x4000u);
    }
  }
  EXPECT_EQ(std::fegetround(), round0);
  EXPECT_EQ(read_csr(), csr0);
  if (kHaveMxcsr) {
    // A caller with FTZ/DAZ, downward rounding and sticky flags gets all of it back, and the
    // scope clears FTZ/DAZ inside.
    const std::uint32_t caller = (csr0 & ~0x6000u) | 0x2000u | kFtz | kDaz | kSticky;
    write_csr(caller);
    {
      const cedar::RoundingScope up(cedar::RoundingScope::Mode::upward);
      EXPECT_EQ(read_csr() & (kFtz | kDaz), 0u);
      const double t = fence(kDenormMin) * fence(0.5);  // rounded up, kept
      EXPECT_EQ(t, kDenormMin);
    }
    const std::uint32_t after = read_csr();
    write_csr(csr0);
    EXPECT_EQ(after, caller);
  }
}

TEST(IntervalUnit, UpwardKernels) {
  Interval add, sub, mul, div, sq, rt, ab, mx, mn, mx0, mn0, dist, nrm, adds, divs, ng;
  {
    const cedar::RoundingScope scope(cedar::RoundingScope::Mode::upward);
    const Interval one = pin(Interval(1.0)), tiny = pin(Interval(0x1p-60));
    const Interval three = pin(Interval(3.0)), two = pin(Interval(2.0)),
                   m = pin(Interval(-1.0, 2.0));
    add = pin(upward::add(one, tiny));
    sub = pin(upward::sub(one, tiny));
    mul = pin(upward::mul(pin(Interval(0.1)), three));
    div = pin(upward::div(one, three));
    sq = pin(upward::sqr(m));
    rt = pin(upward::sqrt(two));
    ab = pin(upward::abs(m));
    mx = pin(upward::max(m, one));
    mn = pin(upward::min(m, one));
    mx0 = pin(upward::max0(pin(Interval(-3.0, -1.0))));
    mn0 = pin(upward::min0(pin(Interval(1.0, 3.0))));
    const std::array<Interval, 2> p{pin(Interval(0.0)), pin(Interval(0.0))};
    const std::array<Interval, 2> q{pin(Interval(3.0)), pin(Interval(4.0))};
    dist = pin(upward::distance(p, q, 2));
    nrm = pin(upward::norm(q, 2));
    adds = pin(upward::add(one, fence(0x1p-53)));
    divs = pin(upward::div(one, fence(0.0)));
    ng = pin(upward::neg(m));
  }
  EXPECT_SAME(add, 1.0, 1.0 + 0x1p-52);
  EXPECT_SAME(sub, 1.0 - 0x1p-53, 1.0);
  EXPECT_SAME(mul, 0.3, 0.30000000000000004);
  EXPECT_TRUE(div.lo < div.hi && std::nextafter(div.lo, 1.0) == div.hi) << fmt(div);
  EXPECT_SAME(sq, 0.0, 4.0);
  EXPECT_TRUE(rt.lo < rt.hi && std::nextafter(rt.lo, 2.0) == rt.hi) << fmt(rt);
  EXPECT_SAME(ab, 0.0, 2.0);
  EXPECT_SAME(mx, 1.0, 2.0);
  EXPECT_SAME(mn, -1.0, 1.0);
  EXPECT_SAME(mx0, 0.0, 0.0);
  EXPECT_SAME(mn0, 0.0, 0.0);
  EXPECT_SAME(dist, 5.0, 5.0);
  EXPECT_SAME(nrm, 5.0, 5.0);
  EXPECT_SAME(adds, 1.0, 1.0 + 0x1p-52);
  EXPECT_EMPTY(divs);
  EXPECT_SAME(ng, -2.0, 1.0);
}

/// The reference itself: a few known answers, so that a broken oracle cannot pass silently.
TEST(IntervalOracle, KnownAnswers) {
  Ref r;
  ref_div(r, Interval(1.0, 2.0), Interval(0.0, 4.0));
  EXPECT_FALSE(r.empty);
  EXPECT_EQ(mpfr_cmp_d(r.iv.left(), 0.25), 0);
  EXPECT_TRUE(mpfr_inf_p(r.iv.right()) && mpfr_sgn(r.iv.right()) > 0);
  ref_div(r, Interval(0x1p-1074), Interval(-1.0, 0.0));  // tiny numerator: the sign rule
  EXPECT_TRUE(mpfr_inf_p(r.iv.left()) && mpfr_sgn(r.iv.left()) < 0);
  EXPECT_EQ(mpfr_cmp_d(r.iv.right(), -0x1p-1074), 0);
  ref_div(r, Interval(1.0), Interval(0.0));
  EXPECT_TRUE(r.empty);
  ref_div(r, Interval(0.0), Interval(-1.0, 1.0));
  EXPECT_TRUE(mpfr_zero_p(r.iv.left()) && mpfr_zero_p(r.iv.right()));
  ref_sqrt(r, Interval(-1.0, 4.0));
  EXPECT_EQ(mpfr_cmp_d(r.iv.left(), 0.0), 0);
  EXPECT_EQ(mpfr_cmp_d(r.iv.right(), 2.0), 0);
  ref_trig(r, Interval(90.0), Trig::cos);
  EXPECT_TRUE(mpfr_zero_p(r.iv.left()) && mpfr_zero_p(r.iv.right()));
  ref_trig(r, Interval(-1e300), Trig::sin);  // reduced exactly, not garbage
  EXPECT_LT(mpfr_get_d(r.iv.right(), MPFR_RNDU) - mpfr_get_d(r.iv.left(), MPFR_RNDD), 1e-15);
  ref_trig(r, Interval(30.0), Trig::sin);
  EXPECT_LT(mpfr_cmp_d(r.iv.left(), 0.5), 0);
  EXPECT_GT(mpfr_cmp_d(r.iv.right(), 0.5), 0);
  ref_trig(r, Interval(80.0, 100.0), Trig::sin);
  EXPECT_EQ(mpfr_cmp_d(r.iv.right(), 1.0), 0);
  ref_trig(r, Interval(-100.0, -80.0), Trig::sin);
  EXPECT_EQ(mpfr_cmp_d(r.iv.left(), -1.0), 0);
  EXPECT_TRUE(attains(-1e300, -1e300, 0) == (std::fmod(-1e300, 360.0) == 0.0));
  EXPECT_TRUE(attains(359.0, 361.0, 0));
  EXPECT_FALSE(attains(1.0, 359.0, 0));
  EXPECT_TRUE(bits_equal(mpfr_get_d(scratch().pi.left(), MPFR_RNDN), 3.141592653589793));
}

}  // namespace
