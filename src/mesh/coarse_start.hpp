#pragma once
// Issue 14 (speed): the coarse start of the adaptive mesher — a CDR-like image on a k times
// coarser lattice whose plain mesh is where the collapses begin, instead of the fine plain mesh
// (src/mesh/coarse_start.cpp; docs/adaptive_mesh.md "The coarse start").

#include <cstdint>
#include <functional>
#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
#include "cedar/mesh.hpp"
#include "cedar/vec.hpp"

namespace cedar::mesh_detail {

/// An image on the lattice of cells k·σ (same origin) whose values estimate the signed distance
/// at the coarse centres, unclipped to about 4kσ: the fine image's own interpolation where the
/// eight fine cells around the centre are unclipped, else the sign of those cells with the
/// distance to the nearest of the `surface` points (the fine plain mesh's vertices) within two
/// coarse cells, or where none is, BoundField::point (an upper bound of the distance to ∂A);
/// computed only where a neighbour's sign differs. Not a CDR of anything: its plain mesh is only
/// a candidate, which the adaptive mesher accepts only after checking and certifying every
/// triangle against the fine CDR. k even, ≥ 2.
Cdr<3> coarse_estimate(const Cdr<3>& fine, const std::vector<Vec<3>>& surface, int k,
                       const Exec& exec);

/// The repair of a coarse start (docs/adaptive_mesh.md "The coarse start"): splits one edge of
/// each triangle of `bad` (indices, increasing) at place(its midpoint) — the edge whose midpoint
/// place() moves farthest (the chord cutting across a crease the most), ties to the longer, then
/// the first — so the triangle and its neighbour across that edge each become two, with their
/// orientation; a triangle is skipped when it or that neighbour was already split in this call
/// (a later call takes it). An edge split keeps a closed, oriented 2-manifold one (V + 1,
/// E + 3, F + 2: the same Euler characteristic); nothing else is promised (the new triangles
/// may be degenerate or intersect: the caller checks). `fresh` (resized to the new triangle
/// count) marks every triangle replaced or added. Returns how many edges were split;
/// deterministic.
std::int64_t split_sagging_edges(Mesh<3>& mesh, const std::vector<std::uint32_t>& bad,
                                 const std::function<Vec<3>(const Vec<3>&)>& place,
                                 std::vector<char>& fresh);

}  // namespace cedar::mesh_detail
