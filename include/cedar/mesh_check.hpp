#pragma once
// SPEC §7: the checks a boundary mesh must pass — closed, manifold, oriented, no degenerate
// simplices, no self-intersections — with counts and sentences naming the offending simplices.

#include <cstdint>
#include <string>
#include <vector>

#include "cedar/exec.hpp"
#include "cedar/mesh.hpp"

namespace cedar {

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
  /// An empty mesh (no simplices: the empty shape, or no boundary in the domain) is oriented,
  /// closed and manifold: it bounds nothing (issue 11, bug 5).
  bool oriented() const noexcept {
    return misoriented_faces == 0 && (volume > 0 || simplices == 0);
  }
  bool manifold() const noexcept { return nonmanifold_vertices == 0 && open_faces == 0; }
  bool ok() const noexcept {
    return closed() && oriented() && manifold() && degenerate == 0 && self_intersections <= 0;
  }
};

struct MeshCheckOptions {
  Exec exec;                        ///< threads, progress, cancellation
  bool self_intersections = false;  ///< also search for self-intersections (3-D only; slow)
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
MeshReport check_mesh(const Mesh<n>& mesh, const MeshCheckOptions& options = {});

}  // namespace cedar
