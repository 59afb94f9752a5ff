#pragma once
// SPEC §2, seed §3.1 and Alg 5–7: procedural shapes as interval distance representations (IDR).
//
// A Shape<n> is an immutable tree of primitives and operators (kept for printing and bounds)
// together with its compiled Tape<n> (for evaluation). Signed distance is negative inside.
//
// Distance certification. Each node records which one-sided bounds its interval h̃ gives:
//  * upper: h̃(p̃).hi ≥ d⁺(p, A) for every p ∈ p̃;
//  * lower: h̃(p̃).lo ≤ d⁺(p, A) for every p ∈ p̃;
//  * exact = upper and lower (h̃ contains the signed distance, the seed's IDR).
// Every node, exact or not, satisfies SPEC §2's weak contract: lo > 0 ⇒ exterior at distance
// ≥ lo; hi < 0 ⇒ interior at distance ≥ −hi. Weak nodes may under-report |d⁺|.
//
//  node              | certification
//  ------------------|-----------------------------------------------------------------------
//  ball, box, rounded_box, half_space, capsule, cylinder, torus | exact
//  complement        | swaps upper and lower (exact stays exact)
//  union             | upper if every child is upper (exact outside the union)
//  intersection      | lower if every child is lower (exact inside the intersection)
//  difference A∖B…   | lower if A is lower and every B is upper
//  offset r ≥ 0      | needs an upper child; upper; exact for a convex exact child [Theorem 1]
//  offset r < 0      | needs a lower child; lower
//  translate, rotate | keeps the child's (rigid motions are exact)
//  scale, uniform    | keeps the child's: |s|·h̃(p/s)
//  scale, per axis   | weak: min|sᵢ|·h̃(S⁻¹p)
//
// Dilating a shape whose interval is not an upper bound would claim interior points that are
// not (a far point under-reported as near), so offset() refuses it; see docs/decisions.md.
//
// Every scalar parameter may be an interval (a tolerance): the shape then stands for every
// member, and every claim holds for all of them.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cedar/interval.hpp"
#include "cedar/tape.hpp"
#include "cedar/vec.hpp"

namespace cedar {

enum class NodeKind : std::uint8_t {
  ball,
  box,
  rounded_box,
  half_space,
  capsule,
  cylinder,
  torus,
  union_of,
  intersection,
  difference,
  complement,
  offset,
  translate,
  rotate,
  scale,
};

/// The scene-file name of a node kind ("ball", "union", ...).
const char* node_name(NodeKind kind) noexcept;

/// One node of a shape tree. Parameters, in order, as given by the user (intervals):
///   ball: center[n], radius            box: center[n], half[n]
///   rounded_box: center[n], half[n], radius (outer half-extent half + radius, seed Alg 7)
///   half_space: normal[n], offset      capsule: a[n], b[n], radius
///   cylinder: center[3], axis[3], radius, half_length
///   torus: center[3], axis[3], major, minor
///   offset: by     translate: by[n]     rotate: degrees (2-D) | axis[3], degrees (3-D)
///   scale: by[n] (uniform when all entries are the same point)
struct Node {
  NodeKind kind;
  int dimension;
  std::vector<Interval> params;
  std::vector<std::shared_ptr<const Node>> children;
  bool upper = false;   ///< h̃.hi ≥ d⁺ everywhere
  bool lower = false;   ///< h̃.lo ≤ d⁺ everywhere
  bool convex = false;  ///< the set is convex (for the exactness of dilation)
  bool exact() const noexcept { return upper && lower; }
};

/// What is known about where a shape lies.
template <int n>
struct Bounds {
  enum class Kind : std::uint8_t { empty, bounded, unbounded };
  Kind kind = Kind::unbounded;
  Box<n> box{};  ///< when bounded: a certified enclosure of the closed set
};

template <int n>
class Shape {
 public:
  /// Wraps a node tree (validated by the builders below) and compiles its tape.
  explicit Shape(std::shared_ptr<const Node> root);

  const Node& root() const noexcept { return *root_; }
  std::shared_ptr<const Node> root_ptr() const noexcept { return root_; }
  const Tape<n>& tape() const noexcept { return *tape_; }

  bool exact() const noexcept { return root_->exact(); }
  /// A certified enclosure of the shape (interval arithmetic on the tree), or unbounded.
  Bounds<n> bounds() const;

  Interval eval(const IBox<n>& box) const { return tape_->eval(box); }
  double eval(const Vec<n>& point) const { return tape_->eval(point); }

  /// The tree, one node per line, indented, each with its parameters and certification.
  std::string describe() const;

 private:
  std::shared_ptr<const Node> root_;
  std::shared_ptr<const Tape<n>> tape_;
};

// ---- Builders. Each validates its arguments and throws cedar::Error("<field>: <problem>"). ----

template <int n>
Shape<n> ball(const IBox<n>& center, Interval radius);
template <int n>
Shape<n> box(const IBox<n>& center, const IBox<n>& half);
template <int n>
Shape<n> rounded_box(const IBox<n>& center, const IBox<n>& half, Interval radius);
/// Inside where normal·p ≤ offset; the normal need not be unit but must not be 0.
template <int n>
Shape<n> half_space(const IBox<n>& normal, Interval offset);
template <int n>
Shape<n> capsule(const IBox<n>& a, const IBox<n>& b, Interval radius);
Shape<3> cylinder(const IBox<3>& center, const IBox<3>& axis, Interval radius,
                  Interval half_length);
Shape<3> torus(const IBox<3>& center, const IBox<3>& axis, Interval major, Interval minor);

template <int n>
Shape<n> unite(const std::vector<Shape<n>>& shapes);
template <int n>
Shape<n> intersection(const std::vector<Shape<n>>& shapes);
/// first ∖ (others[0] ∪ others[1] ∪ …).
template <int n>
Shape<n> difference(const Shape<n>& first, const std::vector<Shape<n>>& others);
template <int n>
Shape<n> complement(const Shape<n>& shape);
/// Dilation by r ≥ 0, erosion for r < 0 (seed §2.3).
template <int n>
Shape<n> offset(const Shape<n>& shape, Interval r);
template <int n>
Shape<n> translate(const Shape<n>& shape, const IBox<n>& by);
/// 2-D: counterclockwise by `degrees` about the origin.
Shape<2> rotate(const Shape<2>& shape, Interval degrees);
/// 3-D: right-hand rule about `axis` (any nonzero length) through the origin.
Shape<3> rotate(const Shape<3>& shape, const IBox<3>& axis, Interval degrees);
/// Uniform scale about the origin, s ≠ 0 (a negative s also mirrors through the origin).
template <int n>
Shape<n> scale(const Shape<n>& shape, Interval s);
/// Per-axis scale about the origin, every sᵢ ≠ 0.
template <int n>
Shape<n> scale(const Shape<n>& shape, const IBox<n>& s);

// One vocabulary for shapes and images (include/cedar/operations.hpp, issue 15): unite,
// intersect, subtract, complement, offset. The older builder names above stay as they are.
template <int n>
Shape<n> intersect(const std::vector<Shape<n>>& shapes) {
  return intersection<n>(shapes);
}
/// first ∖ (others[0] ∪ others[1] ∪ …), the same as difference.
template <int n>
Shape<n> subtract(const Shape<n>& first, const std::vector<Shape<n>>& others) {
  return difference<n>(first, others);
}

template <int n>
Shape<n> operator|(const Shape<n>& a, const Shape<n>& b) {
  return unite<n>({a, b});
}
template <int n>
Shape<n> operator&(const Shape<n>& a, const Shape<n>& b) {
  return intersection<n>({a, b});
}
template <int n>
Shape<n> operator-(const Shape<n>& a, const Shape<n>& b) {
  return difference<n>(a, {b});
}
template <int n>
Shape<n> operator~(const Shape<n>& a) {
  return complement<n>(a);
}

}  // namespace cedar
