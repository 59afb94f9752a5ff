#pragma once
// SPEC §7 [seed §3.5]: boundary mesh representations (BMR) — indexed meshes of oriented
// (n−1)-simplices (segments in 2-D, triangles in 3-D, tetrahedra in 4-D) — and the measures of a
// mesh. Kuhn decomposition: kuhn.hpp; the checks a mesh must pass: mesh_check.hpp; extraction
// from images: mesh_extract.hpp.
//
// Orientation: a simplex (v₀, …, v_{n−1}) is oriented outward when det[N, v₁ − v₀, …, v_{n−1} − v₀]
// > 0 for its normal N pointing from the interior to the exterior: in 3-D (v₁ − v₀) × (v₂ − v₀)
// points out (the STL convention), in 2-D the boundary runs counterclockwise around the interior.
// The enclosed volume (1/n!) Σ det[v₀, …, v_{n−1}] is then positive for a bounded shape.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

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

/// A chain of a 2-D mesh's segments, head to tail: vertex indices in order; a closed chain does
/// not repeat its first vertex at the end.
struct Polyline {
  std::vector<std::uint32_t> vertices;
  bool closed = false;
};

/// The segments of a 2-D mesh chained into polylines: open chains first (each starting where a
/// vertex has more segments leaving than entering), then closed loops, each walk taking the
/// first unused segment leaving its vertex in mesh order (deterministic). A closed oriented mesh
/// gives closed loops only, in the orientation of the mesh (counterclockwise around interiors).
std::vector<Polyline> polylines(const Mesh<2>& mesh);

}  // namespace cedar
