#pragma once
// src/verify (issue 18): the property checks' own evaluation path. A shape's node tree is
// evaluated here directly — node by node, with the safe Interval operations of
// include/cedar/interval.hpp (each sets and restores its own rounding mode) — never through the
// tape, the tape interpreter, the rasteriser (src/core/rasterize.hpp) or src/convert/. Cell
// centres are enclosed here too, and the surround is certified from a bounding box computed here.
// So a defect in the builders' evaluation cannot hide itself from check_correct / check_tight.
// Sharing code with the builders is not allowed in this directory (docs/layout.md).

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "cedar/frame.hpp"
#include "cedar/interval.hpp"
#include "cedar/shape.hpp"
#include "cedar/vec.hpp"

namespace cedar::verify {

/// The IDR of a node tree, evaluated by walking the tree. Derived constants (unit normals,
/// rotation matrices, min |sᵢ|) are computed once, outward rounded, when it is built.
template <int n>
class TreeShape {
 public:
  explicit TreeShape(const Node& root);
  ~TreeShape();
  TreeShape(TreeShape&&) noexcept;
  TreeShape& operator=(TreeShape&&) noexcept;

  /// An enclosure of h̃ on the box (SPEC §2: the weak contract, or the signed distance when the
  /// tree is exact).
  Interval operator()(const IBox<n>& box) const;

  struct Compiled;

 private:
  std::unique_ptr<Compiled> root_;
};

/// An enclosure of the centre o + σ(p + ½) of cell p, computed with the safe Interval operations.
template <int n>
IBox<n> centre_of(const Frame<n>& frame, const Index<n>& p);

/// The box hull of the centres of the cells lo ≤ p < hi (lo < hi on every axis).
template <int n>
IBox<n> centres_between(const Frame<n>& frame, const Index<n>& lo, const Index<n>& hi);

/// A certified box enclosing the set of the tree (complemented: of its complement), or nullopt
/// when none is known (a half-space, a complement, …). An empty set gives an empty box.
template <int n>
std::optional<IBox<n>> enclosing_box(const Node& root, bool complemented);

/// Whether the claim of every cell outside the domain — its centre exterior (surround > 0) or
/// interior (< 0) at distance ≥ `claim` — is certified by enclosing_box (false: not certified).
template <int n>
bool surround_certified(const Node& root, const Frame<n>& frame, std::int32_t surround,
                        const Interval& claim);

}  // namespace cedar::verify
