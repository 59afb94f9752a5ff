#pragma once
// docs/mesh_import.md "Signs": exact winding numbers of points of a line parallel to the x axis.
// The line {(t, y, z)} is perturbed symbolically to (y + ε, z + ε²) (ε → 0⁺), so that it meets
// no edge and no vertex of any triangle: whether it crosses a triangle is then decided by three
// exact 2-D orientations of the yz-projection (a zero orientation is resolved by the perturbation's
// leading term, an exact comparison of coordinates), and the crossing's sign is the sign of the
// x component of the triangle's normal — +1 leaving the solid along +x for an outward mesh. Whether
// a crossing lies ahead of a point q of the line is decided by the exact orient3 of q against the
// triangle's plane. The winding number of q is the sum of the signs of the crossings ahead of it;
// it is exact for every q not on a triangle (where the perturbation changes nothing), which is the
// only case the callers use it for (a centre on a triangle gets 0).
// Call in round-to-nearest, outside any RoundingScope (core/exact_predicates.hpp).

#include <cstdint>
#include <span>
#include <vector>

#include "mesh_import/bvh.hpp"

namespace cedar::mesh_import {

/// The triangles whose boxes meet [ylo, yhi] × [zlo, zhi] in y and z and reach x ≥ x0: every
/// triangle a line of that rectangle can cross ahead of a point with x ≥ x0.
void ray_candidates(const Bvh& bvh, double x0, double ylo, double yhi, double zlo, double zhi,
                    std::vector<std::uint32_t>& out);

/// The winding numbers of the points (xs[k], y, z) (xs non-decreasing) with respect to the
/// candidate triangles (from ray_candidates for a rectangle holding (y, z) and x0 ≤ xs[0]).
void winding_numbers(const Bvh& bvh, std::span<const std::uint32_t> candidates, double y, double z,
                     std::span<const double> xs, std::span<std::int32_t> out);

/// The sign of the crossing of the perturbed line through (·, y, z) with t: the sign of n_x, or 0
/// when it misses t.
int crossing_sign(const Triangle& t, double y, double z);

/// Whether that crossing (of sign o) lies ahead of q (a point of the line) along +x: false when q
/// lies on t's plane or beyond it. Monotone along the line: true for a prefix of its points.
bool crossing_ahead(const Triangle& t, int o, const Vec<3>& q);

/// The winding number of one point.
std::int32_t winding_number(const Bvh& bvh, const Vec<3>& q);

}  // namespace cedar::mesh_import
