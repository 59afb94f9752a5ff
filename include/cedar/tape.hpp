#pragma once
// DESIGN "Core types": a procedural shape compiled into a flat tape of operations in topological
// order, run by one interpreter templated on double and Interval (no virtual call per node).
// SPEC §2: the interval run is an interval distance representation (IDR) of the shape.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "cedar/interval.hpp"
#include "cedar/vec.hpp"

namespace cedar {

/// One tape operation. Operands name earlier instructions by index; every instruction writes its
/// own slot (a point for the point operations, a scalar for the others).
enum class Op : std::uint8_t {
  // point operations: produce the point at which a subtree is evaluated
  input,      ///< the evaluation point
  translate,  ///< p − v                     params: v[n]
  rotate,     ///< Rᵀ p                      params: the n×n matrix Rᵀ, row-major
  scale,      ///< p ⊘ s (componentwise)     params: s[n]
  // primitives: a scalar from a point (operand a)
  ball,         ///< params: c[n], r
  box,          ///< params: c[n], h[n]
  rounded_box,  ///< params: c[n], h[n], r
  half_space,   ///< params: unit normal u[n], offset/‖normal‖
  capsule,      ///< params: a[n], b−a [n], ‖b−a‖², r
  cylinder,     ///< params: c[3], unit axis u[3], r, half_length
  torus,        ///< params: c[3], unit axis u[3], major, minor
  // scalar operations
  negate,    ///< −x
  offset,    ///< x − r       params: r
  multiply,  ///< x · k       params: k (k ≥ 0)
  minimum,   ///< min(x, y)   operands a, b
  maximum,   ///< max(x, y)   operands a, b
};

/// True for the operations whose slot holds a point.
constexpr bool is_point_op(Op op) noexcept {
  return op <= Op::scale;
}

struct Instruction {
  Op op;
  std::uint32_t a = 0;      ///< first operand (instruction index)
  std::uint32_t b = 0;      ///< second operand (minimum, maximum)
  std::uint32_t param = 0;  ///< offset of the parameters in the pool
};

/// A compiled shape: the instructions and their parameters, as intervals (tolerances and the
/// outward-rounded values of derived constants such as unit normals and rotation matrices) and
/// as doubles (the interval midpoints, for point evaluation). Immutable; cheap to copy (the
/// parameter pools are shared).
template <int n>
class Tape {
 public:
  Tape() = default;
  Tape(std::vector<Instruction> code, std::vector<Interval> params);

  /// Interval evaluation on a box: an IDR (SPEC §2). Sets and restores the rounding mode.
  Interval eval(const IBox<n>& box) const;
  /// Point evaluation in round-to-nearest with the parameters' midpoints.
  double eval(const Vec<n>& point) const;
  /// Batch forms: one rounding-mode switch for the whole span. Precondition: equal sizes.
  void eval(std::span<const IBox<n>> boxes, std::span<Interval> out) const;
  void eval(std::span<const Vec<n>> points, std::span<double> out) const;

  /// A shorter tape that gives bit-for-bit the same interval result on every sub-box of `box`,
  /// and the same point result at every point of it: wherever one side of a minimum or maximum
  /// is strictly dominated on `box`, the other side is dropped (libfive's tape shortening).
  Tape prune(const IBox<n>& box) const;

  std::size_t size() const noexcept { return code_.size(); }
  std::span<const Instruction> instructions() const noexcept { return code_; }
  std::span<const Interval> interval_params() const noexcept { return *iparams_; }
  std::span<const double> point_params() const noexcept { return *dparams_; }

 private:
  std::vector<Instruction> code_;
  std::shared_ptr<const std::vector<Interval>> iparams_;
  std::shared_ptr<const std::vector<double>> dparams_;
};

extern template class Tape<1>;
extern template class Tape<2>;
extern template class Tape<3>;
extern template class Tape<4>;

}  // namespace cedar
