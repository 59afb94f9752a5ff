#pragma once
// SPEC §7 [seed §3.5, §5, §9, appendix A]: boundary mesh representations (BMR) — indexed meshes
// of oriented (n−1)-simplices (segments in 2-D, triangles in 3-D, tetrahedra in 4-D) — the Kuhn
// decomposition of the cube that extraction splits cells and dual cubes with, and the checks a
// mesh must pass (closed, manifold, oriented, no degenerate simplices, no self-intersections).
//
// Orientation: a simplex (v₀, …, v_{n−1}) is oriented outward when det[N, v₁ − v₀, …, v_{n−1} − v₀]
// > 0 for its normal N pointing from the interior to the exterior: in 3-D (v₁ − v₀) × (v₂ − v₀)
// points out (the STL convention), in 2-D the boundary runs counterclockwise around the interior.
// The enclosed volume (1/n!) Σ det[v₀, …, v_{n−1}] is then positive for a bounded shape.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cedar/bir.hpp"
#include "cedar/cdr.hpp"
#include "cedar/tir.hpp"
#include "cedar/vec.hpp"

namespace cedar {

template <int n>
struct Mesh {
  static_assert(n >= 2, "meshes are defined in 2 to 4 dimensions");
  using Simplex = std::array<std::uint32_t, n>;  ///< vertex indices of an (n−1)-simplex

  std::vector<Vec<n>> vertices;
  std::vector<Simplex> simplices;
  /// Optional, for files: one RGB colour per vertex, one scalar per simplex (empty when unused).
  std::vector<std::array<std::uint8_t, 3>> vertex_colours;
  std::vector<float> simplex_scalars;
};

// ---- Kuhn (Freudenthal) decomposition [seed appendix A]
// ------------------------------------------ Corners of [0,1]ⁿ are bit masks: bit i set ⇔
// coordinate i is 1. The simplex of permutation π is {x : x_{π(0)} ≥ x_{π(1)} ≥ … ≥ x_{π(n−1)}},
// with vertices 0, e_{π(0)}, e_{π(0)} + e_{π(1)}, …, 1. The decomposition is the same in every
// cube, so neighbouring cubes induce the same triangulation on their shared face: it is conforming
// across a grid.

/// The n! simplices of [0,1]ⁿ, each as its n + 1 corners, positively oriented
/// (det[v₁ − v₀, …, v_n − v₀] > 0).
template <int n>
std::vector<std::array<std::uint8_t, n + 1>> kuhn_simplices();

/// The (n−1)! simplices of the facet x_axis = side (side 0 or 1) of [0,1]ⁿ induced by the
/// decomposition, each as its n corners, oriented with the facet's outward normal (pointing away
/// from the cube: −e_axis for side 0, +e_axis for side 1) in the sense of the file comment.
template <int n>
std::vector<std::array<std::uint8_t, n>> kuhn_facet(int axis, int side);

// ---- checks -------------------------------------------------------------------------------------

struct MeshReport {
  std::int64_t vertices = 0;
  std::int64_t simplices = 0;
  /// (n−2)-faces not shared by exactly two simplices (closedness).
  std::int64_t open_faces = 0;
  /// (n−2)-faces shared by two simplices with the same induced orientation (orientability).
  std::int64_t misoriented_faces = 0;
  /// Vertices whose link is not a pair of points (2-D), not a single circle (3-D), not a single
  /// closed connected surface (4-D) — and that surface a sphere (χ = 2), as a vertex of a
  /// 3-manifold needs (see check_mesh.cpp for the rule).
  std::int64_t nonmanifold_vertices = 0;
  /// Simplices with a zero or non-finite (n−1)-volume, or a repeated vertex.
  std::int64_t degenerate = 0;
  /// Pairs of simplices that intersect other than in a shared face (3-D; −1 when not checked).
  std::int64_t self_intersections = -1;
  double area = 0.0;       ///< total (n−1)-volume
  double volume = 0.0;     ///< signed enclosed n-volume, (1/n!) Σ det[v₀, …, v_{n−1}]
  std::int64_t euler = 0;  ///< V − E + F (2-D: V − E; 3-D surfaces; 4-D: V − E + F − T)
  std::vector<std::string> problems;  ///< a few sentences naming offending simplices / vertices

  bool closed() const noexcept { return open_faces == 0; }
  bool oriented() const noexcept { return misoriented_faces == 0 && volume > 0; }
  bool manifold() const noexcept { return nonmanifold_vertices == 0 && open_faces == 0; }
  bool ok() const noexcept {
    return closed() && oriented() && manifold() && degenerate == 0 && self_intersections <= 0;
  }
};

/// All the checks of the file comment. The self-intersection test (3-D only) compares every
/// pair of triangles whose bounding boxes overlap: usable on test sizes, quadratic at worst.
///
/// Details (src/mesh/check_mesh.cpp): simplices with a repeated or out-of-range vertex index are
/// degenerate and take no part in the topological checks; a simplex is also degenerate when its
/// (n−1)-volume is not finite or not above 64·ε·ℓ^(n−1) (ℓ its longest edge, ε = 2⁻⁵²), i.e. zero
/// up to rounding. Vertices no simplex uses are not counted (not in V, not non-manifold) but
/// noted in `problems`. Triangles whose vertices share coordinates (the BIR extraction's
/// duplicated vertices) count as sharing those vertices in the self-intersection test, so that
/// touching there is not an intersection; crossing beyond the shared vertex or edge still is.
/// The triangle–triangle test uses exact orientation predicates (a floating-point filter, then
/// exact expansion arithmetic), exact for coordinates whose differences and their products
/// neither overflow nor underflow (|x| in about [1e-75, 1e75]).
template <int n>
MeshReport check_mesh(const Mesh<n>& mesh, bool self_intersections = false);

/// The (n−1)-volume of simplex `s` (length, area, 3-volume): √det(GᵀG) / (n−1)! for G = [v₁ − v₀,
/// …, v_{n−1} − v₀]. NaN when `s` has a vertex index out of range.
template <int n>
double simplex_area(const Mesh<n>& mesh, std::size_t s);

/// The outward normal of simplex `s` with length (n−1)! · simplex_area: the vector N with
/// det[X, v₁ − v₀, …, v_{n−1} − v₀] = X · N for every X (3-D: (v₁ − v₀) × (v₂ − v₀); 2-D: the
/// edge turned clockwise). Zero when `s` has a vertex index out of range.
template <int n>
Vec<n> simplex_normal(const Mesh<n>& mesh, std::size_t s);

/// Σ simplex_area over the simplices with their indices in range (the report's `area`).
template <int n>
double mesh_area(const Mesh<n>& mesh);

/// (1/n!) Σ det[v₀ − c, …, v_{n−1} − c] over the simplices with their indices in range, c the
/// centre of the vertices' bounding box: the signed enclosed volume (the report's `volume`). For a
/// closed mesh it equals (1/n!) Σ det[v₀, …, v_{n−1}], with less rounding error far from 0.
template <int n>
double mesh_volume(const Mesh<n>& mesh);

// ---- extraction (src/mesh/) ---------------------------------------------------------------------

struct MeshOptions {
  int threads = 0;  ///< worker threads; 0 = all the machine has
};

/// seed Alg 10 [SPEC §7]: the faces between 1-cells and 0-cells (surround cells included), each
/// split into (n−1)! simplices by the Kuhn decomposition of the face, oriented from the 1-cells
/// out. Where the 1-cells touch only along an edge or at a vertex the shared vertices are
/// duplicated, so the result is a manifold (the rule is documented in bir_to_mesh.cpp).
template <int n>
Mesh<n> to_mesh(const Bir<n>& bir, const MeshOptions& options = {});

/// SPEC §7 [seed §5.2]: to_bir(tir) (dilation, SPEC §6.6), then Alg 10.
template <int n>
Mesh<n> to_mesh(const Tir<n>& tir, const MeshOptions& options = {}, std::uint64_t seed = 0);

/// SPEC §7 [seed §9]: marching simplices on the lattice of cell centres, surround cells included
/// so that surfaces close at the domain border; each dual cube split by Kuhn; the zero set of the
/// affine interpolant of f = γ·u in each simplex, with a cell of value 0 sampled as +γ/4 (the zero
/// rule); vertices keyed by lattice edge so neighbours share them; no zero-area simplices.
/// Closed, manifold, oriented outward. Identical output for any thread count.
template <int n>
Mesh<n> to_mesh(const Cdr<n>& cdr, const MeshOptions& options = {});

}  // namespace cedar
