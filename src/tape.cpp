// DESIGN "Core types", SPEC §2: the tape interpreter (one template for double and Interval) and
// tape pruning. Primitive formulas: ball [seed Alg 5], box [Alg 6, eq 2.25–2.28], rounded box
// [Alg 7, Theorem 1]; half-space, capsule, capped cylinder and torus are the usual exact
// distance formulas written with interval operations, which enclose them (every real input in
// the box yields a real result inside the interval).

#include <cmath>
#include <cstddef>
#include <utility>

#include "cedar/detail/interval_upward.hpp"
#include "cedar/tape.hpp"

namespace cedar {
namespace {

// Point arithmetic, round to nearest.
struct PointArith {
  using T = double;
  static double add(double a, double b) noexcept { return a + b; }
  static double sub(double a, double b) noexcept { return a - b; }
  static double mul(double a, double b) noexcept { return a * b; }
  static double div(double a, double b) noexcept { return a / b; }
  static double neg(double a) noexcept { return -a; }
  static double sqr(double a) noexcept { return a * a; }
  static double sqrt(double a) noexcept { return upward::sqrt_up(a); }  // sqrtsd, current mode
  static double abs(double a) noexcept { return std::fabs(a); }
  static double max(double a, double b) noexcept { return upward::fmax2(a, b); }
  static double min(double a, double b) noexcept { return upward::fmin2(a, b); }
  static double max0(double a) noexcept { return upward::fmax2(a, 0.0); }
  static double min0(double a) noexcept { return upward::fmin2(a, 0.0); }
};

// Interval arithmetic; valid inside RoundingScope(upward).
struct IntervalArith {
  using T = Interval;
  static Interval add(Interval a, Interval b) noexcept { return upward::add(a, b); }
  static Interval sub(Interval a, Interval b) noexcept { return upward::sub(a, b); }
  static Interval mul(Interval a, Interval b) noexcept { return upward::mul(a, b); }
  static Interval div(Interval a, Interval b) noexcept { return upward::div(a, b); }
  static Interval neg(Interval a) noexcept { return -a; }
  static Interval sqr(Interval a) noexcept { return upward::sqr(a); }
  static Interval sqrt(Interval a) noexcept { return upward::sqrt(a); }
  static Interval abs(Interval a) noexcept { return upward::abs(a); }
  static Interval max(Interval a, Interval b) noexcept { return upward::max(a, b); }
  static Interval min(Interval a, Interval b) noexcept { return upward::min(a, b); }
  static Interval max0(Interval a) noexcept { return upward::max0(a); }
  static Interval min0(Interval a) noexcept { return upward::min0(a); }
};

template <class A, class T = typename A::T>
T dot(const T* u, const T* v, int n) noexcept {
  T s = A::mul(u[0], v[0]);
  for (int i = 1; i < n; ++i) s = A::add(s, A::mul(u[i], v[i]));
  return s;
}
template <class A, class T = typename A::T>
T norm(const T* v, int n) noexcept {
  T s = A::sqr(v[0]);
  for (int i = 1; i < n; ++i) s = A::add(s, A::sqr(v[i]));
  return A::sqrt(s);
}

// seed Alg 6: ‖max(a, 0)‖ + min(maxᵢ aᵢ, 0), aᵢ = |pᵢ − cᵢ| − hᵢ.
template <class A, int n, class T = typename A::T>
T box_distance(const Vec<n, T>& p, const T* c, const T* h) noexcept {
  T a = A::sub(A::abs(A::sub(p[0], c[0])), h[0]);
  T largest = a;
  T t2 = A::sqr(A::max0(a));
  for (int i = 1; i < n; ++i) {
    a = A::sub(A::abs(A::sub(p[i], c[i])), h[i]);
    largest = A::max(largest, a);
    t2 = A::add(t2, A::sqr(A::max0(a)));
  }
  return A::add(A::sqrt(t2), A::min0(largest));
}

// Axial coordinate y = w·u and radial distance x = ‖w − y·u‖ of w = p − c about the unit axis u.
template <class A, class T = typename A::T>
void axial_radial(const Vec<3, T>& p, const T* c, const T* u, T& y, T& x) noexcept {
  T w[3], r[3];
  for (int k = 0; k < 3; ++k) w[k] = A::sub(p[k], c[k]);
  y = dot<A>(w, u, 3);
  for (int k = 0; k < 3; ++k) r[k] = A::sub(w[k], A::mul(u[k], y));
  x = norm<A>(r, 3);
}

template <class U, std::size_t N>
struct Uninitialised {
  union {
    U data[N];
  };
  Uninitialised() noexcept {}
  ~Uninitialised() {}
};

// Slots for one run: inline storage for short tapes, the heap for long ones.
template <int n, class T>
class Slots {
 public:
  explicit Slots(std::size_t size) {
    if (size <= kInline) {
      points_ = inline_points_.data;
      values_ = inline_values_.data;
    } else {
      heap_points_.resize(size);
      heap_values_.resize(size);
      points_ = heap_points_.data();
      values_ = heap_values_.data();
    }
  }
  Vec<n, T>* points() noexcept { return points_; }
  T* values() noexcept { return values_; }

 private:
  static constexpr std::size_t kInline = 48;
  Uninitialised<Vec<n, T>, kInline> inline_points_;
  Uninitialised<T, kInline> inline_values_;
  std::vector<Vec<n, T>> heap_points_;
  std::vector<T> heap_values_;
  Vec<n, T>* points_ = nullptr;
  T* values_ = nullptr;
};

template <int n, class A, class T = typename A::T>
T run(std::span<const Instruction> code, const T* params, const Vec<n, T>& in, Vec<n, T>* pts,
      T* vals) noexcept {
  const std::size_t size = code.size();
  for (std::size_t i = 0; i < size; ++i) {
    const Instruction& ins = code[i];
    const T* q = params + ins.param;
    switch (ins.op) {
      case Op::input:
        pts[i] = in;
        break;
      case Op::translate: {
        const Vec<n, T>& p = pts[ins.a];
        for (int k = 0; k < n; ++k) pts[i][k] = A::sub(p[k], q[k]);
        break;
      }
      case Op::rotate: {
        const Vec<n, T>& p = pts[ins.a];
        for (int r = 0; r < n; ++r) pts[i][r] = dot<A>(q + r * n, p.c.data(), n);
        break;
      }
      case Op::scale: {
        const Vec<n, T>& p = pts[ins.a];
        for (int k = 0; k < n; ++k) pts[i][k] = A::div(p[k], q[k]);
        break;
      }
      case Op::ball: {
        const Vec<n, T>& p = pts[ins.a];
        T s = A::sqr(A::sub(p[0], q[0]));
        for (int k = 1; k < n; ++k) s = A::add(s, A::sqr(A::sub(p[k], q[k])));
        vals[i] = A::sub(A::sqrt(s), q[n]);
        break;
      }
      case Op::box:
        vals[i] = box_distance<A, n>(pts[ins.a], q, q + n);
        break;
      case Op::rounded_box:
        vals[i] = A::sub(box_distance<A, n>(pts[ins.a], q, q + n), q[2 * n]);
        break;
      case Op::half_space:
        vals[i] = A::sub(dot<A>(q, pts[ins.a].c.data(), n), q[n]);
        break;
      case Op::capsule: {
        // h = clamp((p−a)·(b−a) / ‖b−a‖², 0, 1); d = ‖p − a − h(b−a)‖ − r.
        const Vec<n, T>& p = pts[ins.a];
        const T* a = q;
        const T* ba = q + n;
        T pa[n];
        for (int k = 0; k < n; ++k) pa[k] = A::sub(p[k], a[k]);
        const T h = A::min(A::max0(A::div(dot<A>(pa, ba, n), q[2 * n])), T(1.0));
        for (int k = 0; k < n; ++k) pa[k] = A::sub(pa[k], A::mul(ba[k], h));
        vals[i] = A::sub(norm<A>(pa, n), q[2 * n + 1]);
        break;
      }
      case Op::cylinder:
        if constexpr (n == 3) {
          T y, x;
          axial_radial<A>(pts[ins.a], q, q + 3, y, x);
          const T dx = A::sub(x, q[6]);
          const T dy = A::sub(A::abs(y), q[7]);
          vals[i] = A::add(A::sqrt(A::add(A::sqr(A::max0(dx)), A::sqr(A::max0(dy)))),
                           A::min0(A::max(dx, dy)));
        }
        break;
      case Op::torus:
        if constexpr (n == 3) {
          T y, x;
          axial_radial<A>(pts[ins.a], q, q + 3, y, x);
          vals[i] = A::sub(A::sqrt(A::add(A::sqr(A::sub(x, q[6])), A::sqr(y))), q[7]);
        }
        break;
      case Op::negate:
        vals[i] = A::neg(vals[ins.a]);
        break;
      case Op::offset:
        vals[i] = A::sub(vals[ins.a], q[0]);
        break;
      case Op::multiply:
        vals[i] = A::mul(vals[ins.a], q[0]);
        break;
      case Op::minimum:
        vals[i] = A::min(vals[ins.a], vals[ins.b]);
        break;
      case Op::maximum:
        vals[i] = A::max(vals[ins.a], vals[ins.b]);
        break;
    }
  }
  return vals[size - 1];
}

// The kernels run in separate, non-inlined functions so no arithmetic can be scheduled across
// the rounding-mode switches of their callers (anchors/interval/RESULTS.md).
template <int n>
[[gnu::noinline]] void run_intervals(std::span<const Instruction> code, const Interval* params,
                                     std::span<const IBox<n>> in, std::span<Interval> out) {
  Slots<n, Interval> slots(code.size());
  for (std::size_t j = 0; j < in.size(); ++j) {
    out[j] = run<n, IntervalArith>(code, params, in[j], slots.points(), slots.values());
  }
}
template <int n>
[[gnu::noinline]] void run_points(std::span<const Instruction> code, const double* params,
                                  std::span<const Vec<n>> in, std::span<double> out) {
  Slots<n, double> slots(code.size());
  for (std::size_t j = 0; j < in.size(); ++j) {
    out[j] = run<n, PointArith>(code, params, in[j], slots.points(), slots.values());
  }
}
template <int n>
[[gnu::noinline]] void run_recording(std::span<const Instruction> code, const Interval* params,
                                     const IBox<n>& in, std::vector<Interval>& values) {
  std::vector<Vec<n, Interval>> points(code.size());
  values.resize(code.size());
  run<n, IntervalArith>(code, params, in, points.data(), values.data());
}

}  // namespace

template <int n>
Tape<n>::Tape(std::vector<Instruction> code, std::vector<Interval> params) : code_(std::move(code)) {
  std::vector<double> mids(params.size());
  for (std::size_t i = 0; i < params.size(); ++i) mids[i] = mid(params[i]);
  iparams_ = std::make_shared<const std::vector<Interval>>(std::move(params));
  dparams_ = std::make_shared<const std::vector<double>>(std::move(mids));
}

template <int n>
Interval Tape<n>::eval(const IBox<n>& box) const {
  Interval r;
  eval(std::span<const IBox<n>>(&box, 1), std::span<Interval>(&r, 1));
  return r;
}

template <int n>
double Tape<n>::eval(const Vec<n>& point) const {
  double r;
  eval(std::span<const Vec<n>>(&point, 1), std::span<double>(&r, 1));
  return r;
}

template <int n>
void Tape<n>::eval(std::span<const IBox<n>> boxes, std::span<Interval> out) const {
  if (code_.empty()) {
    for (Interval& r : out) r = Interval::whole();
    return;
  }
  const RoundingScope scope(RoundingScope::Mode::upward);
  run_intervals<n>(code_, iparams_->data(), boxes, out);
}

template <int n>
void Tape<n>::eval(std::span<const Vec<n>> points, std::span<double> out) const {
  if (code_.empty()) {
    for (double& r : out) r = std::nan("");
    return;
  }
  const RoundingScope scope(RoundingScope::Mode::nearest);
  run_points<n>(code_, dparams_->data(), points, out);
}

template <int n>
Tape<n> Tape<n>::prune(const IBox<n>& box) const {
  if (code_.empty()) return *this;
  std::vector<Interval> values;
  {
    const RoundingScope scope(RoundingScope::Mode::upward);
    run_recording<n>(code_, iparams_->data(), box, values);
  }
  const std::size_t size = code_.size();
  // alias[i]: the instruction whose result instruction i's result equals on every sub-box.
  std::vector<std::uint32_t> alias(size);
  std::vector<char> needed(size, 0);
  needed[size - 1] = 1;
  needed[0] = 1;  // the input stays first
  for (std::size_t k = size; k-- > 0;) {
    alias[k] = static_cast<std::uint32_t>(k);
    if (!needed[k]) continue;
    const Instruction& ins = code_[k];
    if (ins.op == Op::minimum || ins.op == Op::maximum) {
      const Interval& x = values[ins.a];
      const Interval& y = values[ins.b];
      // Strict comparisons: min(x', y') = x' bit for bit on every sub-box (no tie of ±0).
      const bool x_wins = ins.op == Op::minimum ? x.hi < y.lo : x.lo > y.hi;
      const bool y_wins = ins.op == Op::minimum ? y.hi < x.lo : y.lo > x.hi;
      if (x_wins || y_wins) {
        const std::uint32_t keep = x_wins ? ins.a : ins.b;
        needed[keep] = 1;
        needed[k] = 2;  // forwarded
        alias[k] = keep;
        continue;
      }
      needed[ins.a] = needed[ins.b] = 1;
    } else if (ins.op != Op::input) {
      needed[ins.a] = 1;
    }
  }
  // Forward pass: resolve alias chains, emit the kept instructions with renumbered operands.
  std::vector<std::uint32_t> renumber(size, 0);
  std::vector<Instruction> out;
  out.reserve(size);
  for (std::size_t k = 0; k < size; ++k) {
    if (needed[k] == 2) {
      renumber[k] = renumber[alias[k]];
      continue;
    }
    if (!needed[k]) continue;
    Instruction ins = code_[k];
    ins.a = renumber[ins.a];
    ins.b = renumber[ins.b];
    renumber[k] = static_cast<std::uint32_t>(out.size());
    out.push_back(ins);
  }
  Tape r = *this;
  r.code_ = std::move(out);
  // The root may have been forwarded to an earlier instruction: it is the last one kept only if
  // nothing after it was kept, which holds because everything kept is a dependency of the root.
  return r;
}

template class Tape<1>;
template class Tape<2>;
template class Tape<3>;
template class Tape<4>;

}  // namespace cedar
