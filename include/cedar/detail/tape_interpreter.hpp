#pragma once
// DESIGN "Core types", SPEC §2: the tape interpreter, one template over an arithmetic policy
// (PointArith: doubles, round to nearest; IntervalArith: the upward kernels, valid inside
// RoundingScope(upward)). Internal: included by src/tape.cpp and by bench/, which instantiates it
// with Boost.Interval to compare arithmetic on the very same interpreter.
//
// Primitive formulas: ball [seed Alg 5], box [Alg 6, eq 2.25–2.28], rounded box [Alg 7,
// Theorem 1]; half-space, capsule, capped cylinder and torus are the usual exact distance
// formulas written with interval operations, which enclose them (every real input in the box
// yields a real result inside the interval).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "cedar/detail/interval_upward.hpp"
#include "cedar/tape.hpp"

namespace cedar::detail {

// Point arithmetic, round to nearest.
struct PointArith {
  using T = double;
  CEDAR_KERNEL static double add(double a, double b) noexcept { return a + b; }
  CEDAR_KERNEL static double sub(double a, double b) noexcept { return a - b; }
  CEDAR_KERNEL static double mul(double a, double b) noexcept { return a * b; }
  CEDAR_KERNEL static double div(double a, double b) noexcept { return a / b; }
  CEDAR_KERNEL static double neg(double a) noexcept { return -a; }
  CEDAR_KERNEL static double sqr(double a) noexcept { return a * a; }
  CEDAR_KERNEL static double sqr_nonnegative(double a) noexcept { return a * a; }
  CEDAR_KERNEL static double sqrt(double a) noexcept {
    return upward::sqrt_up(a);
  }  // sqrtsd, current mode
  CEDAR_KERNEL static double abs(double a) noexcept { return std::fabs(a); }
  CEDAR_KERNEL static double max(double a, double b) noexcept { return upward::fmax2(a, b); }
  CEDAR_KERNEL static double min(double a, double b) noexcept { return upward::fmin2(a, b); }
  CEDAR_KERNEL static double max0(double a) noexcept { return upward::fmax2(a, 0.0); }
  CEDAR_KERNEL static double min0(double a) noexcept { return upward::fmin2(a, 0.0); }
};

// Interval arithmetic; valid inside RoundingScope(upward) and for non-empty operands (the
// callers reject empty input boxes; no operation of a valid tape makes an empty intermediate).
struct IntervalArith {
  using T = Interval;
  CEDAR_KERNEL static Interval add(Interval a, Interval b) noexcept {
    return upward::unchecked::add(a, b);
  }
  CEDAR_KERNEL static Interval sub(Interval a, Interval b) noexcept {
    return upward::unchecked::sub(a, b);
  }
  CEDAR_KERNEL static Interval mul(Interval a, Interval b) noexcept {
    return upward::unchecked::mul(a, b);
  }
  CEDAR_KERNEL static Interval div(Interval a, Interval b) noexcept {
    return upward::unchecked::div(a, b);
  }
  CEDAR_KERNEL static Interval neg(Interval a) noexcept { return -a; }
  CEDAR_KERNEL static Interval sqr(Interval a) noexcept { return upward::unchecked::sqr(a); }
  CEDAR_KERNEL static Interval sqr_nonnegative(Interval a) noexcept {
    return upward::unchecked::sqr_nonnegative(a);
  }
  CEDAR_KERNEL static Interval sqrt(Interval a) noexcept { return upward::unchecked::sqrt(a); }
  CEDAR_KERNEL static Interval abs(Interval a) noexcept { return upward::unchecked::abs(a); }
  CEDAR_KERNEL static Interval max(Interval a, Interval b) noexcept {
    return upward::unchecked::max(a, b);
  }
  CEDAR_KERNEL static Interval min(Interval a, Interval b) noexcept {
    return upward::unchecked::min(a, b);
  }
  CEDAR_KERNEL static Interval max0(Interval a) noexcept { return max(a, Interval::raw(0.0, 0.0)); }
  CEDAR_KERNEL static Interval min0(Interval a) noexcept { return min(a, Interval::raw(0.0, 0.0)); }
};

template <class A, class T = typename A::T>
CEDAR_KERNEL T dot(const T* u, const T* v, int n) noexcept {
  T s = A::mul(u[0], v[0]);
  for (int i = 1; i < n; ++i) s = A::add(s, A::mul(u[i], v[i]));
  return s;
}
template <class A, class T = typename A::T>
CEDAR_KERNEL T norm(const T* v, int n) noexcept {
  T s = A::sqr(v[0]);
  for (int i = 1; i < n; ++i) s = A::add(s, A::sqr(v[i]));
  return A::sqrt(s);
}

// seed Alg 6: ‖max(a, 0)‖ + min(maxᵢ aᵢ, 0), aᵢ = |pᵢ − cᵢ| − hᵢ.
template <class A, int n, class T = typename A::T>
CEDAR_KERNEL T box_distance(const Vec<n, T>& p, const T* c, const T* h) noexcept {
  T a = A::sub(A::abs(A::sub(p[0], c[0])), h[0]);
  T largest = a;
  T t2 = A::sqr_nonnegative(A::max0(a));
  for (int i = 1; i < n; ++i) {
    a = A::sub(A::abs(A::sub(p[i], c[i])), h[i]);
    largest = A::max(largest, a);
    t2 = A::add(t2, A::sqr_nonnegative(A::max0(a)));
  }
  return A::add(A::sqrt(t2), A::min0(largest));
}

// Axial coordinate y = w·u and radial distance x = ‖w − y·u‖ of w = p − c about the unit axis u.
template <class A, class T = typename A::T>
CEDAR_KERNEL void axial_radial(const Vec<3, T>& p, const T* c, const T* u, T& y, T& x) noexcept {
  T w[3], r[3];
  for (int k = 0; k < 3; ++k) w[k] = A::sub(p[k], c[k]);
  y = dot<A>(w, u, 3);
  for (int k = 0; k < 3; ++k) r[k] = A::sub(w[k], A::mul(u[k], y));
  x = norm<A>(r, 3);
}

// One instruction of the tape: writes slot i (pts[i] for the point operations, vals[i] for the
// others) from the operand slots, `in` (Op::input) and its parameters q.
template <Op op, int n, class A, class T = typename A::T>
CEDAR_KERNEL void step(const Instruction& ins, const T* q, const Vec<n, T>& in, Vec<n, T>* pts,
                       T* vals, std::size_t i) noexcept {
  if constexpr (op == Op::input) {
    pts[i] = in;
  } else if constexpr (op == Op::translate) {
    const Vec<n, T>& p = pts[ins.a];
    for (int k = 0; k < n; ++k) pts[i][k] = A::sub(p[k], q[k]);
  } else if constexpr (op == Op::rotate) {
    const Vec<n, T>& p = pts[ins.a];
    for (int r = 0; r < n; ++r) pts[i][r] = dot<A>(q + r * n, p.c.data(), n);
  } else if constexpr (op == Op::scale) {
    const Vec<n, T>& p = pts[ins.a];
    for (int k = 0; k < n; ++k) pts[i][k] = A::div(p[k], q[k]);
  } else if constexpr (op == Op::ball) {
    const Vec<n, T>& p = pts[ins.a];
    T s = A::sqr(A::sub(p[0], q[0]));
    for (int k = 1; k < n; ++k) s = A::add(s, A::sqr(A::sub(p[k], q[k])));
    vals[i] = A::sub(A::sqrt(s), q[n]);
  } else if constexpr (op == Op::box) {
    vals[i] = box_distance<A, n>(pts[ins.a], q, q + n);
  } else if constexpr (op == Op::rounded_box) {
    vals[i] = A::sub(box_distance<A, n>(pts[ins.a], q, q + n), q[2 * n]);
  } else if constexpr (op == Op::half_space) {
    vals[i] = A::sub(dot<A>(q, pts[ins.a].c.data(), n), q[n]);
  } else if constexpr (op == Op::capsule) {
    // h = clamp((p−a)·(b−a) / ‖b−a‖², 0, 1); d = ‖p − a − h(b−a)‖ − r.
    const Vec<n, T>& p = pts[ins.a];
    const T* a = q;
    const T* ba = q + n;
    T pa[n];
    for (int k = 0; k < n; ++k) pa[k] = A::sub(p[k], a[k]);
    const T h = A::min(A::max0(A::div(dot<A>(pa, ba, n), q[2 * n])), T(1.0));
    for (int k = 0; k < n; ++k) pa[k] = A::sub(pa[k], A::mul(ba[k], h));
    vals[i] = A::sub(norm<A>(pa, n), q[2 * n + 1]);
  } else if constexpr (op == Op::cylinder) {
    if constexpr (n == 3) {
      T y, x;
      axial_radial<A>(pts[ins.a], q, q + 3, y, x);
      const T dx = A::sub(x, q[6]);
      const T dy = A::sub(A::abs(y), q[7]);
      vals[i] =
          A::add(A::sqrt(A::add(A::sqr_nonnegative(A::max0(dx)), A::sqr_nonnegative(A::max0(dy)))),
                 A::min0(A::max(dx, dy)));
    }
  } else if constexpr (op == Op::torus) {
    if constexpr (n == 3) {
      T y, x;
      axial_radial<A>(pts[ins.a], q, q + 3, y, x);
      vals[i] = A::sub(A::sqrt(A::add(A::sqr(A::sub(x, q[6])), A::sqr(y))), q[7]);
    }
  } else if constexpr (op == Op::negate) {
    vals[i] = A::neg(vals[ins.a]);
  } else if constexpr (op == Op::offset) {
    vals[i] = A::sub(vals[ins.a], q[0]);
  } else if constexpr (op == Op::multiply) {
    vals[i] = A::mul(vals[ins.a], q[0]);
  } else if constexpr (op == Op::minimum) {
    vals[i] = A::min(vals[ins.a], vals[ins.b]);
  } else if constexpr (op == Op::maximum) {
    vals[i] = A::max(vals[ins.a], vals[ins.b]);
  }
}

// clang-format 14 does not settle on one layout of this list (each run moves the backslashes).
// clang-format off
#define CEDAR_TAPE_OPS(X) \
  X(input) X(translate) X(rotate) X(scale) X(ball) X(box) X(rounded_box) X(half_space) \
  X(capsule) X(cylinder) X(torus) X(negate) X(offset) X(multiply) X(minimum) X(maximum)
// clang-format on

template <int n, class A, class T = typename A::T>
T run(std::span<const Instruction> code, const T* params, const Vec<n, T>& in, Vec<n, T>* pts,
      T* vals) noexcept {
  const std::size_t size = code.size();
  for (std::size_t i = 0; i < size; ++i) {
    const Instruction& ins = code[i];
    const T* q = params + ins.param;
    switch (ins.op) {
#define CEDAR_STEP(o)                            \
  case Op::o:                                    \
    step<Op::o, n, A>(ins, q, in, pts, vals, i); \
    break;
      CEDAR_TAPE_OPS(CEDAR_STEP)
#undef CEDAR_STEP
    }
  }
  return vals[size - 1];
}

/// run<n, IntervalArith> on K boxes at once: the dispatch on each instruction is done once for
/// the K boxes, then the instruction runs on each box in turn, each box with its own slots (box
/// l's are pts[l·stride …], vals[l·stride …]). Box l therefore goes through exactly the kernel
/// calls, in exactly the order, of run on box l alone — the same bits — while the K independent
/// dependency chains (sqrt, division) overlap in the pipeline. in[l] is box l's input;
/// out[l] receives its value. PRECONDITION: as run<n, IntervalArith>.
template <int n, int K>
void run_lanes(std::span<const Instruction> code, const Interval* params, const IBox<n>* const* in,
               Vec<n, Interval>* pts, Interval* vals, std::size_t stride, Interval* out) noexcept {
  const std::size_t size = code.size();
  for (std::size_t i = 0; i < size; ++i) {
    const Instruction& ins = code[i];
    const Interval* q = params + ins.param;
    switch (ins.op) {
#define CEDAR_STEP(o)                                                        \
  case Op::o:                                                                \
    for (int l = 0; l < K; ++l) {                                            \
      const std::size_t at = static_cast<std::size_t>(l) * stride;           \
      step<Op::o, n, IntervalArith>(ins, q, *in[l], pts + at, vals + at, i); \
    }                                                                        \
    break;
      CEDAR_TAPE_OPS(CEDAR_STEP)
#undef CEDAR_STEP
    }
  }
  for (int l = 0; l < K; ++l) out[l] = vals[static_cast<std::size_t>(l) * stride + size - 1];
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

/// Evaluates tapes on interval boxes inside an existing RoundingScope(upward), reusing its slot
/// storage: for conversion kernels that evaluate many boxes between two mode switches.
template <int n>
class IntervalKernel {
 public:
  /// Boxes per run_lanes: 8, the cells of a 2³ block.
  static constexpr int kLanes = 8;
  /// A tail shorter than this runs box by box; a longer one is padded to kLanes boxes.
  static constexpr std::size_t kMinPadded = 3;

  explicit IntervalKernel(std::size_t max_tape_size)
      : slots_(max_tape_size),
        stride_(std::max<std::size_t>(max_tape_size, 1)),
        lane_points_(stride_ * kLanes),
        lane_values_(stride_ * kLanes) {}
  /// PRECONDITION: inside RoundingScope(upward); tape.size() ≤ the size given at construction;
  /// no coordinate of the box is empty.
  Interval operator()(const Tape<n>& tape, const IBox<n>& box) noexcept {
    return run<n, IntervalArith>(tape.instructions(), tape.interval_params().data(), box,
                                 slots_.points(), slots_.values());
  }
  /// The same for a batch of boxes, kLanes at a time (run_lanes): bit for bit the single-box
  /// results.
  void operator()(const Tape<n>& tape, std::span<const IBox<n>> boxes,
                  std::span<Interval> out) noexcept {
    const std::span<const Instruction> code = tape.instructions();
    const Interval* params = tape.interval_params().data();
    constexpr auto K = static_cast<std::size_t>(kLanes);
    const std::size_t count = boxes.size();
    std::size_t j = 0;
    for (; j + K <= count; j += K) {
      const IBox<n>* in[K];
      for (std::size_t l = 0; l < K; ++l) in[l] = &boxes[j + l];
      run_lanes<n, kLanes>(code, params, in, lane_points_.data(), lane_values_.data(), stride_,
                           &out[j]);
    }
    const std::size_t left = count - j;
    if (left >= kMinPadded) {  // padded with copies of the last box; their results are dropped
      const IBox<n>* in[K];
      Interval r[K];
      for (std::size_t l = 0; l < K; ++l) in[l] = &boxes[j + std::min(l, left - 1)];
      run_lanes<n, kLanes>(code, params, in, lane_points_.data(), lane_values_.data(), stride_, r);
      for (std::size_t l = 0; l < left; ++l) out[j + l] = r[l];
      return;
    }
    for (; j < count; ++j) {
      out[j] = run<n, IntervalArith>(code, params, boxes[j], slots_.points(), slots_.values());
    }
  }

 private:
  Slots<n, Interval> slots_;
  std::size_t stride_;
  std::vector<Vec<n, Interval>> lane_points_;
  std::vector<Interval> lane_values_;
};

}  // namespace cedar::detail
