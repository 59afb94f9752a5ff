#pragma once
// SPEC §7 [seed appendix A]: the Kuhn (Freudenthal) decomposition of the cube, which mesh
// extraction splits cells' faces and dual cubes with.

#include <array>
#include <cstdint>
#include <vector>

namespace cedar {

// Corners of [0,1]ⁿ are bit masks: bit i set ⇔ coordinate i is 1. The simplex of permutation π is
// {x : x_{π(0)} ≥ x_{π(1)} ≥ … ≥ x_{π(n−1)}}, with vertices 0, e_{π(0)}, e_{π(0)} + e_{π(1)}, …, 1.
// The decomposition is the same in every cube, so neighbouring cubes induce the same triangulation
// on their shared face: it is conforming across a grid.

/// The n! simplices of [0,1]ⁿ, each as its n + 1 corners, positively oriented
/// (det[v₁ − v₀, …, v_n − v₀] > 0).
template <int n>
std::vector<std::array<std::uint8_t, n + 1>> kuhn_simplices();

/// The (n−1)! simplices of the facet x_axis = side (side 0 or 1) of [0,1]ⁿ induced by the
/// decomposition, each as its n corners, oriented with the facet's outward normal (pointing away
/// from the cube: −e_axis for side 0, +e_axis for side 1) in the sense of the file comment.
template <int n>
std::vector<std::array<std::uint8_t, n>> kuhn_facet(int axis, int side);

}  // namespace cedar
