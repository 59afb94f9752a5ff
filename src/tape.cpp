// DESIGN "Core types", SPEC §2: tape evaluation (the interpreter is in
// detail/tape_interpreter.hpp) and tape pruning.

#include <cmath>
#include <cstddef>
#include <utility>

#include "cedar/detail/tape_interpreter.hpp"
#include "cedar/tape.hpp"
#include "core/sabotage.hpp"

namespace cedar {
namespace {

using detail::IntervalArith;
using detail::PointArith;
using detail::run;
using detail::Slots;

// The kernels run in separate, non-inlined functions so no arithmetic can be scheduled across
// the rounding-mode switches of their callers (anchors/interval/RESULTS.md).
template <int n>
[[gnu::noinline]] void run_intervals(std::span<const Instruction> code, const Interval* params,
                                     std::span<const IBox<n>> in, std::span<Interval> out) {
  Slots<n, Interval> slots(code.size());
  for (std::size_t j = 0; j < in.size(); ++j) {
    bool empty = false;
    for (int i = 0; i < n; ++i) empty = empty || in[j][i].is_empty();
    out[j] = empty ? Interval::empty()
                   : run<n, IntervalArith>(code, params, in[j], slots.points(), slots.values());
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
  values.assign(code.size(), Interval::empty());
  for (int i = 0; i < n; ++i) {
    if (in[i].is_empty()) return;  // nothing to learn from an empty box: keep every operand
  }
  run<n, IntervalArith>(code, params, in, points.data(), values.data());
}

}  // namespace

template <int n>
Tape<n>::Tape(std::vector<Instruction> code, std::vector<Interval> params)
    : code_(std::move(code)) {
  std::vector<double> mids(params.size());
  for (std::size_t i = 0; i < params.size(); ++i) mids[i] = mid(params[i]);
  iparams_ = std::make_shared<const std::vector<Interval>>(std::move(params));
  dparams_ = std::make_shared<const std::vector<double>>(std::move(mids));
}

template <int n>
Interval Tape<n>::eval(const IBox<n>& box) const {
  Interval r;
  eval(std::span<const IBox<n>>(&box, 1), std::span<Interval>(&r, 1));
  return detail::sabotage_box_eval(r);  // test-only mutation (core/sabotage.hpp); none in libcedar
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
