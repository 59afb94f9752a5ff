#pragma once
// Issue 14 (speed): the coarse start of the adaptive mesher — a CDR-like image on a k times
// coarser lattice whose plain mesh is where the collapses begin, instead of the fine plain mesh
// (src/mesh/coarse_start.cpp; docs/adaptive_mesh.md "The coarse start").

#include <vector>

#include "cedar/cdr.hpp"
#include "cedar/exec.hpp"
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

}  // namespace cedar::mesh_detail
