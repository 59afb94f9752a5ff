#pragma once
// src/core (issue 18, docs/testing.md "Sabotage"): planted mutations that show the oracles bite.
// They exist only in the test-only library cedar_mutant (tests/CMakeLists.txt), compiled with
// CEDAR_SABOTAGE_HOOKS; there the environment variable CEDAR_SABOTAGE names the one mutation
// that is active (none when unset). In the real libcedar every hook below is an empty inline
// function, so the hooks cost nothing and no mutation can ever be switched on.
//
//   quantiser_up      detail::magnitude returns one step more (capped at m): every quantised
//                     claim over-claims by γ
//   quantiser_down    detail::magnitude returns one step less: correct but loose
//   sign_per_tile     to_cdr(shape): in every tile, the first cell with 0 < |u| < m changes sign
//   dropped_triangle  to_mesh (CDR and BIR): the last simplex of the finished mesh is dropped
//   flipped_face      to_mesh (CDR and BIR): the first simplex of the finished mesh is reversed
//   moved_vertex      to_mesh (CDR and BIR): the first vertex of the finished mesh moves by
//                     1/1024 along axis 0 (off the interpolant's zero)
//   csg_overclaim     to_cdr(shape) of a union / intersection / difference: every claim with
//                     0 < |u| < m in a mixed tile grows by one step (one γ)
//   tape_ball         the compiled tape's ball radii are 2 % larger than the node tree's: every
//                     builder evaluates another shape than the scene's (the property checks of
//                     src/verify walk the tree, so they see it; sharing the tape, they could not)
//   weak_only         Tape::eval(box): the interval shrinks by 1/64 on each side that claims no
//                     sign (hi lowered where hi > 1/32, lo raised where lo < −1/32): the weak
//                     contract still holds, the one-sided bounds of the nodes do not
//   rounding_nearest  RoundingScope(upward) stays in round-to-nearest: every inline interval
//                     kernel (cedar/detail/interval_upward.hpp) and every safe operation rounds
//                     to nearest instead of outward
//   rounding_down     RoundingScope(upward) rounds downward: upper bounds come out low
//   bound_vertices_only  mesh_bound / BoundField::triangle (issue 14): a triangle's bound is the
//                     largest of its vertices' ε, without the term for its interior
//   quantiser_tie     detail::magnitude at an exact tie (ℓ/γ + ½ an integer u < m, the distance
//                     on a threshold γ(u − ½)) returns u + 1: an over-claim by γ that only
//                     boundaries on the grid produce (random shapes almost never tie)
//   zero_outside      to_bir / to_tir, per cell: an end of the cell's interval that is exactly 0
//                     becomes +2⁻¹⁰²² (a point on the boundary counts as outside): a BIR centre on
//                     ∂A becomes 0, a TIR cell touching ∂A from outside becomes +1
//   ball_closed       cdr_to_tir: a fine box counts as inside a ball when its farthest corner is
//                     at most rad away (the closed ball) instead of less (the open ball β)
//   saturated_always  resample: every saturated closed cell counts as inside its own open ball
//                     (the union ℓ₂ is used) even when rad(m) ≤ σ√n/2, where cell corners stick
//                     out of the balls
// The two rounding mutations live in an inline public header (RoundingScope, cedar/interval.hpp),
// which the tests compile too: cedar_mutant exports CEDAR_SABOTAGE_HOOKS and force-includes
// core/sabotage_interval.hpp (the hooks' declarations) into whatever links it (tests only).
//
// An unknown name aborts the program with a message, so a misspelt mutation cannot pass as a
// caught one. Hooks are applied at the output boundary (finished images and meshes), except the
// quantiser's and the tape compiler's and the one-line predicates of the grid-aligned and
// extreme-shape mutations (to_bir / to_tir's cell rule, cdr_to_tir's ball test, resample's
// saturated-cells flag): each is the expression it replaces in the real library.

#include <cstdint>
#include <utility>

#if defined(CEDAR_SABOTAGE_HOOKS)
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "cedar/cdr.hpp"
#include "cedar/mesh.hpp"
#include "cedar/shape.hpp"
#endif

namespace cedar::detail {

enum class Mutation : std::uint8_t {
  none,
  quantiser_up,
  quantiser_down,
  sign_per_tile,
  dropped_triangle,
  flipped_face,
  csg_overclaim,
  tape_ball,
  rounding_nearest,
  rounding_down,
  weak_only,
  moved_vertex,
  bound_vertices_only,
  quantiser_tie,
  zero_outside,
  ball_closed,
  saturated_always,
};

#if defined(CEDAR_SABOTAGE_HOOKS)

inline Mutation parse_mutation(const char* name) noexcept {
  if (name == nullptr || *name == '\0') return Mutation::none;
  static constexpr std::pair<const char*, Mutation> kNames[] = {
      {"quantiser_up", Mutation::quantiser_up},
      {"quantiser_down", Mutation::quantiser_down},
      {"sign_per_tile", Mutation::sign_per_tile},
      {"dropped_triangle", Mutation::dropped_triangle},
      {"flipped_face", Mutation::flipped_face},
      {"csg_overclaim", Mutation::csg_overclaim},
      {"tape_ball", Mutation::tape_ball},
      {"rounding_nearest", Mutation::rounding_nearest},
      {"rounding_down", Mutation::rounding_down},
      {"weak_only", Mutation::weak_only},
      {"moved_vertex", Mutation::moved_vertex},
      {"bound_vertices_only", Mutation::bound_vertices_only},
      {"quantiser_tie", Mutation::quantiser_tie},
      {"zero_outside", Mutation::zero_outside},
      {"ball_closed", Mutation::ball_closed},
      {"saturated_always", Mutation::saturated_always},
  };
  for (const auto& [text, m] : kNames)
    if (std::strcmp(text, name) == 0) return m;
  std::fprintf(stderr, "CEDAR_SABOTAGE=%s: no such mutation (see src/core/sabotage.hpp)\n", name);
  std::abort();
}

/// The mutation CEDAR_SABOTAGE names (read once).
inline Mutation active_mutation() noexcept {
  static const Mutation m = parse_mutation(std::getenv("CEDAR_SABOTAGE"));
  return m;
}

/// u = the magnitude of t = RD(RD(ℓ/γ) + ½) (t ≥ ½), capped at m.
inline std::int32_t sabotage_magnitude(std::int32_t u, std::int32_t m, double t) noexcept {
  switch (active_mutation()) {
    case Mutation::quantiser_up:
      return u < m ? u + 1 : m;
    case Mutation::quantiser_down:
      return u > 0 ? u - 1 : 0;
    case Mutation::quantiser_tie:
      return u < m && t == static_cast<double>(u) ? u + 1 : u;
    default:
      return u;
  }
}

/// The interval a to_bir / to_tir cell is decided from (zero_outside; see the file comment).
/// The smallest normal double, not a subnormal: the conversions may run with denormals-are-zero.
inline Interval sabotage_zero_outside(Interval x) noexcept {
  if (active_mutation() != Mutation::zero_outside) return x;
  constexpr double kTiny = 2.2250738585072014e-308;  // 2⁻¹⁰²²
  if (x.lo == 0.0) x.lo = kTiny;
  if (x.hi == 0.0) x.hi = kTiny;
  return x;
}

/// cdr_to_tir: does a ball of squared radius `radius_squared` (rounded down) hold a box whose
/// farthest corner is `sum` (rounded up) away, squared? The open ball: strictly less.
inline bool sabotage_ball_holds(double sum, double radius_squared) noexcept {
  if (active_mutation() == Mutation::ball_closed) return sum <= radius_squared;
  return sum < radius_squared;
}

/// resample: does every saturated closed cell lie in its own open ball (rad(m) > σ√n/2)?
inline bool sabotage_saturated_cells(bool holds) noexcept {
  return holds || active_mutation() == Mutation::saturated_always;
}

/// The parameters (centre[n], radius) a ball is compiled into the tape with.
template <class Params>
Params sabotage_tape_ball(Params params) {
  if (active_mutation() == Mutation::tape_ball) params.back() = params.back() * 1.02;
  return params;
}

/// The interval Tape::eval(box) returns (weak_only; see the file comment).
inline Interval sabotage_box_eval(Interval x) noexcept {
  if (active_mutation() != Mutation::weak_only) return x;
  constexpr double kBy = 1.0 / 64;
  if (x.lo < -2 * kBy) x.lo = x.lo + kBy < x.hi ? x.lo + kBy : x.hi;
  if (x.hi > 2 * kBy) x.hi = x.hi - kBy > x.lo ? x.hi - kBy : x.lo;
  return x;
}

/// `converted` is a Converted<Cdr<n>> of to_cdr(shape).
template <int n, class Converted>
Converted sabotage_cdr(Converted converted, const Node& root) {
  const Mutation mutation = active_mutation();
  if (mutation != Mutation::sign_per_tile && mutation != Mutation::csg_overclaim) return converted;
  const bool csg = root.kind == NodeKind::union_of || root.kind == NodeKind::intersection ||
                   root.kind == NodeKind::difference;
  if (mutation == Mutation::csg_overclaim && !csg) return converted;
  Cdr<n>& cdr = converted.image;
  const std::int32_t m = cdr.quant.m;
  const Index<n> tiles = cdr.grid.tile_counts();
  for (std::int64_t k = 0; k < cdr.grid.tile_count(); ++k) {
    Index<n> t;
    std::int64_t rest = k;
    for (int i = 0; i < n; ++i) {
      t[i] = rest % tiles[i];
      rest /= tiles[i];
    }
    if (cdr.grid.tile_uniform(t)) continue;
    Index<n> lo, p;
    std::int64_t cells = 1;
    for (int i = 0; i < n; ++i) {
      lo[i] = t[i] * Grid<n>::kTileSide;
      cells *= Grid<n>::kTileSide;
    }
    for (std::int64_t c = 0; c < cells; ++c) {
      bool inside = true;
      for (int i = 0; i < n; ++i) {
        p[i] = lo[i] + ((c >> (3 * i)) & 7);
        inside = inside && p[i] < cdr.frame.size[i];
      }
      if (!inside) continue;
      const std::int32_t u = cdr.grid.get(p);
      if (u == 0 || u == m || u == -m) continue;
      if (mutation == Mutation::sign_per_tile) {
        cdr.grid.set(p, -u);
        break;  // one cell per tile
      }
      cdr.grid.set(p, u > 0 ? u + 1 : u - 1);
    }
  }
  return converted;
}

template <int n>
Mesh<n> sabotage_mesh(Mesh<n> mesh) {
  if (mesh.simplices.empty()) return mesh;
  switch (active_mutation()) {
    case Mutation::dropped_triangle:
      mesh.simplices.pop_back();
      if (!mesh.simplex_scalars.empty()) mesh.simplex_scalars.pop_back();
      break;
    case Mutation::flipped_face:
      std::swap(mesh.simplices[0][0], mesh.simplices[0][1]);
      break;
    case Mutation::moved_vertex:
      mesh.vertices[0][0] += 1.0 / 1024;
      break;
    default:
      break;
  }
  return mesh;
}

/// True when a triangle's certified bound should drop its interior term (issue 14).
inline bool sabotage_bound_vertices_only() noexcept {
  return active_mutation() == Mutation::bound_vertices_only;
}

#else  // the real library: no mutation, no cost

inline constexpr std::int32_t sabotage_magnitude(std::int32_t u, std::int32_t, double) noexcept {
  return u;
}
template <class I>
constexpr I sabotage_zero_outside(I x) noexcept {
  return x;
}
/// The open ball β: the farthest corner strictly inside (the mutant may make it closed).
inline constexpr bool sabotage_ball_holds(double sum, double radius_squared) noexcept {
  return sum < radius_squared;
}
inline constexpr bool sabotage_saturated_cells(bool holds) noexcept {
  return holds;
}
template <class I>
constexpr I sabotage_box_eval(I x) noexcept {
  return x;
}
template <class Params>
const Params& sabotage_tape_ball(const Params& params) noexcept {
  return params;
}
template <int n, class Converted, class Root>
Converted sabotage_cdr(Converted converted, const Root&) noexcept {
  return converted;
}
template <int n, class M>
M sabotage_mesh(M mesh) noexcept {
  return mesh;
}
inline constexpr bool sabotage_bound_vertices_only() noexcept {
  return false;
}

#endif

}  // namespace cedar::detail
